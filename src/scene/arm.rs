//! One Panda arm in MJCF: links 0–7 placed by the modified-DH table, their published
//! inertias, collision capsules, the end-effector (plate or hand), the torque motors and the
//! gripper's finger coupling. Left and right differ only by the name prefix and base pose.

use super::mjcf::Element;
use super::params::{EndEffector, SceneParams};
use crate::robot::panda::{self, LinkInertial};
use crate::robot::Side;

/// Thickness of the plates' foam layer, m (its softness is set in the scene defaults).
pub const PLATE_FOAM_THICKNESS: f64 = 0.04;

/// Collision filtering: the environment (table, floor, objects) collides with everything; arm
/// geoms collide with the environment only, never with each other. The real robot guards
/// against self-collision in firmware, so the model does not spend contacts on it.
pub(super) const ENV_CONTYPE: u32 = 1;
pub(super) const ARM_CONTYPE: u32 = 2;

/// Unit quaternion (w, x, y, z) of a rotation by `angle` about a principal axis.
fn axis_quat(axis: usize, angle: f64) -> [f64; 4] {
    let mut q = [(angle / 2.0).cos(), 0.0, 0.0, 0.0];
    q[1 + axis] = (angle / 2.0).sin();
    q
}

fn inertial(link: &LinkInertial) -> Element {
    Element::new("inertial")
        .nums("pos", &link.com)
        .num("mass", link.mass)
        .nums("fullinertia", &link.inertia)
}

fn capsule(from: [f64; 3], to: [f64; 3], radius: f64) -> Element {
    let mut ft = from.to_vec();
    ft.extend_from_slice(&to);
    Element::new("geom")
        .attr("type", "capsule")
        .nums("fromto", &ft)
        .num("size", radius)
}

/// Collision capsules per link, in the link's MDH frame: a coarse hull of the Panda's shape
/// (radii 4.5–6 cm), enough for contact with the table and the objects.
fn link_geoms(link: usize) -> Vec<Element> {
    match link {
        0 => vec![capsule([-0.04, 0.0, 0.05], [-0.04, 0.0, 0.14], 0.07)],
        1 => vec![capsule([0.0, 0.0, -0.19], [0.0, 0.0, -0.03], 0.06)],
        2 => vec![capsule([0.0, 0.0, 0.0], [0.0, -0.15, 0.0], 0.06)],
        3 => vec![
            capsule([0.0, 0.0, -0.14], [0.0, 0.0, -0.02], 0.06),
            capsule([0.0, 0.0, 0.0], [0.0825, 0.0, 0.0], 0.055),
        ],
        4 => vec![capsule([0.0, 0.0, 0.0], [-0.0825, 0.08, 0.0], 0.055)],
        5 => vec![capsule([0.0, 0.0, -0.28], [0.0, 0.0, -0.03], 0.05)],
        6 => vec![capsule([0.0, 0.0, 0.0], [0.088, 0.0, 0.0], 0.045)],
        _ => vec![capsule([0.0, 0.0, 0.0], [0.0, 0.0, 0.07], 0.045)],
    }
}

/// The body of link `i` (1–7) placed by MDH row i−1, with its joint (its friction scaled by
/// `drag`).
fn link_body(prefix: &str, i: usize, drag: f64) -> Element {
    let row = panda::MDH[i - 1];
    // Rx(α)·Tx(a)·Tz(d): the origin is at (a, −sin α·d, cos α·d) in the parent frame.
    let pos = [row.a, -row.alpha.sin() * row.d, row.alpha.cos() * row.d];
    let range = panda::JOINT_RANGE[i - 1];
    let mut body = Element::new("body")
        .attr("name", format!("{prefix}link{i}"))
        .nums("pos", &pos);
    if row.alpha != 0.0 {
        body = body.nums("quat", &axis_quat(0, row.alpha));
    }
    body.child(inertial(&panda::LINKS[i]))
        .child(
            Element::new("joint")
                .attr("name", format!("{prefix}joint{i}"))
                .nums("range", &range)
                .num("frictionloss", panda::JOINT_FRICTION_LOSS[i - 1] * drag),
        )
        .children(link_geoms(i))
}

/// The end-effector body mounted on the flange, with its `ee` site.
fn end_effector(prefix: &str, ee: EndEffector) -> Option<Element> {
    let flange = [0.0, 0.0, panda::FLANGE_D];
    match ee {
        // The bare flange is the tool centre point; its `ee` site is added by `arm`.
        EndEffector::None => None,
        EndEffector::Plate => {
            let thickness = PLATE_FOAM_THICKNESS;
            Some(
                Element::new("body")
                    .attr("name", format!("{prefix}plate"))
                    .nums("pos", &flange)
                    .child(
                        Element::new("inertial")
                            .nums("pos", &panda::PLATE.com)
                            .num("mass", panda::PLATE.mass)
                            .nums("diaginertia", &panda::PLATE.inertia[..3]),
                    )
                    // The mount between flange and pad: a flat cylinder that ends at the pad's
                    // back face (a capsule's round cap would stick out through the pad).
                    .child(
                        Element::new("geom")
                            .attr("type", "cylinder")
                            .nums(
                                "fromto",
                                &[0.0, 0.0, 0.0, 0.0, 0.0, panda::PLATE_OFFSET - thickness],
                            )
                            .num("size", 0.035),
                    )
                    .child(
                        Element::new("geom")
                            .attr("name", format!("{prefix}plate_pad"))
                            .attr("class", "foam")
                            .attr("type", "box")
                            .nums("size", &[0.07, 0.07, thickness / 2.0])
                            .nums("pos", &[0.0, 0.0, panda::PLATE_OFFSET - thickness / 2.0]),
                    )
                    .child(
                        Element::new("site")
                            .attr("name", format!("{prefix}ee"))
                            .nums("pos", &[0.0, 0.0, panda::PLATE_OFFSET]),
                    ),
            )
        }
        EndEffector::Gripper => {
            let finger = |n: usize, sign: f64| {
                Element::new("body")
                    .attr("name", format!("{prefix}finger{n}"))
                    .nums("pos", &[0.0, 0.0, panda::FINGER_BASE_OFFSET])
                    .child(
                        Element::new("inertial")
                            .nums("pos", &panda::FINGER.com)
                            .num("mass", panda::FINGER.mass)
                            .nums("diaginertia", &panda::FINGER.inertia[..3]),
                    )
                    .child(
                        Element::new("joint")
                            .attr("name", format!("{prefix}finger_joint{n}"))
                            .attr("class", "finger")
                            .nums("axis", &[0.0, sign, 0.0]),
                    )
                    .child(
                        Element::new("geom")
                            .attr("name", format!("{prefix}finger{n}_pad"))
                            .attr("class", "pad")
                            .attr("type", "box")
                            .nums("size", &[0.01, 0.005, 0.022])
                            .nums("pos", &[0.0, sign * 0.005, 0.027]),
                    )
            };
            Some(
                Element::new("body")
                    .attr("name", format!("{prefix}hand"))
                    .nums("pos", &flange)
                    .nums("quat", &axis_quat(2, panda::HAND_YAW))
                    .child(inertial(&panda::HAND))
                    .child(
                        Element::new("geom")
                            .attr("type", "box")
                            .nums("size", &[0.03, 0.1, 0.025])
                            .nums("pos", &[0.0, 0.0, 0.03]),
                    )
                    .child(
                        Element::new("site")
                            .attr("name", format!("{prefix}ee"))
                            .nums("pos", &[0.0, 0.0, panda::HAND_TCP_OFFSET]),
                    )
                    .child(finger(1, 1.0))
                    .child(finger(2, -1.0)),
            )
        }
    }
}

/// One arm: link 0 on the table at the base pose, links 1–7, flange site, end-effector.
pub(super) fn arm(params: &SceneParams, side: Side) -> Element {
    let p = side.prefix();
    // Innermost first: link 7 carries the flange site and the end-effector.
    let drag = params.arm_drag_scale;
    let mut link7 = link_body(p, 7, drag).child(
        Element::new("site")
            .attr("name", format!("{p}flange"))
            .nums("pos", &[0.0, 0.0, panda::FLANGE_D]),
    );
    match end_effector(p, params.end_effector) {
        Some(ee) => link7 = link7.child(ee),
        None => {
            link7 = link7.child(
                Element::new("site")
                    .attr("name", format!("{p}ee"))
                    .nums("pos", &[0.0, 0.0, panda::FLANGE_D]),
            )
        }
    }
    let chain = (1..7)
        .rev()
        .fold(link7, |child, i| link_body(p, i, drag).child(child));
    Element::new("body")
        .attr("name", format!("{p}link0"))
        .attr("childclass", "panda")
        .nums("pos", &params.base_pos(side))
        .child(inertial(&panda::LINKS[0]))
        .child(
            Element::new("site")
                .attr("name", format!("{p}base"))
                .attr("class", "marker"),
        )
        .children(link_geoms(0))
        .child(chain)
}

pub(super) fn actuators(params: &SceneParams, side: Side) -> Vec<Element> {
    let p = side.prefix();
    let mut out: Vec<Element> = (1..=7)
        .map(|i| {
            let t = panda::TORQUE_MAX[i - 1];
            Element::new("motor")
                .attr("name", format!("{p}motor{i}"))
                .attr("joint", format!("{p}joint{i}"))
                .num("gear", 1.0)
                .attr("ctrllimited", "true")
                .nums("ctrlrange", &[-t, t])
        })
        .collect();
    if params.end_effector == EndEffector::Gripper {
        out.push(
            Element::new("general")
                .attr("name", format!("{p}gripper"))
                .attr("tendon", format!("{p}gripper_opening"))
                .attr("class", "gripper"),
        );
    }
    out
}

/// Tendon and equality that couple the two fingers into one opening width.
pub(super) fn gripper_coupling(side: Side) -> (Element, Element) {
    let p = side.prefix();
    let tendon = Element::new("fixed")
        .attr("name", format!("{p}gripper_opening"))
        .child(
            Element::new("joint")
                .attr("joint", format!("{p}finger_joint1"))
                .num("coef", 1.0),
        )
        .child(
            Element::new("joint")
                .attr("joint", format!("{p}finger_joint2"))
                .num("coef", 1.0),
        );
    let equality = Element::new("joint")
        .attr("joint1", format!("{p}finger_joint1"))
        .attr("joint2", format!("{p}finger_joint2"))
        .nums("polycoef", &[0.0, 1.0, 0.0, 0.0, 0.0])
        .nums("solimp", &[0.95, 0.99, 0.001])
        .nums("solref", &[0.005, 1.0]);
    (tendon, equality)
}
