//! The named cameras of the generated scenes (`front`, `top`, `side`, `left`, `right`), each
//! placed so that both arms and the table top between and in front of them fill the picture.
//!
//! A camera looks at the centre of the workspace box (see [`workspace_box`]) from a fixed
//! direction; its distance is the smallest at which all eight corners of the box project inside
//! a 4:3 frame with a margin. 4:3 is the narrower of the usual video shapes, so a 16:9 frame
//! shows the same height and more to the sides. Cameras are visual only: they add nothing to
//! the dynamics, and they come last in the world body so that no body, geom or site id moves.

use super::mjcf::Element;
use super::SceneParams;

/// Vertical field of view of every named camera, degrees (MuJoCo's default).
pub const FOVY_DEG: f64 = 45.0;

/// Aspect ratio (width / height) the framing is computed for.
pub const FRAMING_ASPECT: f64 = 4.0 / 3.0;

/// Share of the half-width and half-height of the frame the workspace box may fill: the rest is
/// a margin (5 % of the frame on each side).
pub const FRAMING_FILL: f64 = 0.9;

/// How far the workspace extends to each side beyond an arm's base, m: the base capsule
/// (7 cm radius) and the links, which at the ready pose stay within 0.2 m of the base in y.
const ARM_SIDE_MARGIN: f64 = 0.3;

/// Height of the workspace above the table top, m: above the elbow at the ready pose (about
/// 0.6 m, tests/render.rs checks it) with room for an arm lifting a crate.
const WORKSPACE_HEIGHT: f64 = 0.8;

/// The name of each camera, where it stands as seen from the workspace centre (azimuth about
/// the world z axis from +x, and elevation above the table, degrees: x points forward, towards
/// the person facing the robots, y to that person's right, z up), and the world direction that
/// should point upwards in its image.
const VIEWS: [(&str, f64, f64, [f64; 3]); 5] = [
    // The operator's view: from the front, 35° above the table.
    ("front", 0.0, 35.0, [0.0, 0.0, 1.0]),
    // Straight down, with the arm bases at the top of the image and the right arm on the right,
    // as in `front`.
    ("top", 0.0, 90.0, [-1.0, 0.0, 0.0]),
    // A three-quarter view from the front right, 35° above the table.
    ("side", 45.0, 35.0, [0.0, 0.0, 1.0]),
    // From the operator's left (−y) and right (+y), 20° above the table.
    ("left", -90.0, 20.0, [0.0, 0.0, 1.0]),
    ("right", 90.0, 20.0, [0.0, 0.0, 1.0]),
];

/// The names of the cameras, in the order they appear in the model.
pub fn names() -> [&'static str; 5] {
    VIEWS.map(|v| v.0)
}

/// The box the cameras frame, world frame, m: `[min, max]` corners. It spans the table's depth,
/// both arms with a margin to the side, and the height of the arms above the table top.
pub fn workspace_box(params: &SceneParams) -> [[f64; 3]; 2] {
    let half_y = params.arm_separation / 2.0 + ARM_SIDE_MARGIN;
    let [x0, x1] = params.table_x;
    [[x0, -half_y, 0.0], [x1, half_y, WORKSPACE_HEIGHT]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn normalize(a: [f64; 3]) -> [f64; 3] {
    let n = dot(a, a).sqrt();
    a.map(|v| v / n)
}

/// A camera pose: position and the image's right and up axes, world frame. The camera looks
/// along right × up's opposite (MuJoCo cameras look along their −z axis).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// The camera's name in the model (`front`, `top`, `side`, `left`, `right`).
    pub name: &'static str,
    /// The optical centre, world frame, m.
    pub pos: [f64; 3],
    /// The image's x axis (pointing right in the picture), world frame, unit.
    pub right: [f64; 3],
    /// The image's y axis (pointing up in the picture), world frame, unit; orthogonal to `right`.
    pub up: [f64; 3],
}

/// Whether every corner of `bbox` projects inside the framed part of the image for a camera at
/// `eye` with the given forward, right and up axes (pinhole model).
fn frames_box(eye: [f64; 3], axes: [[f64; 3]; 3], bbox: &[[f64; 3]; 2]) -> bool {
    let [forward, right, up] = axes;
    let tan_v = (FOVY_DEG.to_radians() / 2.0).tan() * FRAMING_FILL;
    let tan_h = tan_v * FRAMING_ASPECT;
    (0..8).all(|corner| {
        let p = [0, 1, 2].map(|k| bbox[(corner >> k) & 1][k]);
        let v = sub(p, eye);
        let depth = dot(v, forward);
        depth > 0.0 && dot(v, right).abs() <= tan_h * depth && dot(v, up).abs() <= tan_v * depth
    })
}

/// Rounds to `decimals` decimal places, so that the model text is short ("1.906", not
/// "1.9060000000000001") and does not depend on the last bits of the trigonometry.
fn round_to(v: f64, decimals: usize) -> f64 {
    let r: f64 = format!("{v:.decimals$}")
        .parse()
        .expect("a formatted number parses");
    // Avoid writing "-0".
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// The poses of the named cameras for a scene.
pub fn poses(params: &SceneParams) -> Vec<CameraPose> {
    let bbox = workspace_box(params);
    let centre = [0, 1, 2].map(|k| (bbox[0][k] + bbox[1][k]) / 2.0);
    VIEWS
        .iter()
        .map(|&(name, azimuth, elevation, up_hint)| {
            let (az, el) = (f64::to_radians(azimuth), f64::to_radians(elevation));
            let dir = normalize([az.cos() * el.cos(), az.sin() * el.cos(), el.sin()]);
            let forward = dir.map(|v| -v);
            let right = normalize(cross(forward, up_hint));
            let up = cross(right, forward);
            // The smallest distance, in 5 mm steps, that frames the box; the first step that
            // fits is taken, so the search needs no assumption of monotonicity.
            let distance = (1..=4000)
                .map(|i| f64::from(i) * 0.005)
                .find(|&d| {
                    let eye = [0, 1, 2].map(|k| centre[k] + d * dir[k]);
                    frames_box(eye, [forward, right, up], &bbox)
                })
                .unwrap_or(20.0);
            CameraPose {
                name,
                pos: [0, 1, 2].map(|k| round_to(centre[k] + distance * dir[k], 3)),
                right: right.map(|v| round_to(v, 6)),
                up: up.map(|v| round_to(v, 6)),
            }
        })
        .collect()
}

/// The `<camera>` elements of a scene, for its world body.
pub fn elements(params: &SceneParams) -> Vec<Element> {
    poses(params)
        .into_iter()
        .map(|pose| {
            let mut xyaxes = pose.right.to_vec();
            xyaxes.extend_from_slice(&pose.up);
            Element::new("camera")
                .attr("name", pose.name)
                .nums("pos", &pose.pos)
                .nums("xyaxes", &xyaxes)
                .num("fovy", FOVY_DEG)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_camera_frames_the_workspace_and_no_closer_camera_would() {
        for params in SceneParams::all() {
            let bbox = workspace_box(&params);
            let centre = [0, 1, 2].map(|k| (bbox[0][k] + bbox[1][k]) / 2.0);
            for pose in poses(&params) {
                let forward = cross(pose.up, pose.right);
                let axes = [forward, pose.right, pose.up];
                assert!(
                    frames_box(pose.pos, axes, &bbox),
                    "{} of {} does not frame the workspace",
                    pose.name,
                    params.name
                );
                // 2 cm closer, the box no longer fits: the framing is tight, not just safe.
                let to_eye = normalize(sub(pose.pos, centre));
                let closer = [0, 1, 2].map(|k| pose.pos[k] - 0.02 * to_eye[k]);
                assert!(
                    !frames_box(closer, axes, &bbox),
                    "{} of {} could be closer",
                    pose.name,
                    params.name
                );
                assert!((dot(pose.right, pose.up)).abs() < 1e-5);
            }
        }
    }
}
