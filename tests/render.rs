//! Headless rendering (EGL on Mesa's llvmpipe), the named cameras of the generated scenes, video
//! and PNG output: pixels are checked against a pinhole projection of the forward kinematics,
//! frame counts against ffprobe, and every failure against its typed error.

mod common;

use std::path::{Path, PathBuf};

use common::{repo_path, PENDULUM_AND_BOX};
use simple_bimanual::io::video::{self, VideoError, VideoSettings, VideoWriter};
use simple_bimanual::mujoco::render::{
    Camera, Corner, EglContext, Font, Frame, FreeCamera, GeomMask, Quality, Rect, RenderError,
    Renderer,
};
use simple_bimanual::mujoco::{CameraId, Data, MjError, Model, ObjKind};
use simple_bimanual::robot::Side;
use simple_bimanual::scene::{cameras, PLATE_FOAM_THICKNESS};

const W: u32 = 640;
const H: u32 = 480;

fn dual_panda() -> Model {
    Model::from_xml_file(repo_path("models/dual_panda.xml")).expect("committed scene loads")
}

fn at_ready(model: &Model) -> Data<'_> {
    let mut data = Data::new(model).unwrap();
    data.reset_to_key(model.key("ready").unwrap()).unwrap();
    data.forward().unwrap();
    data
}

/// A fresh folder under the system's temporary folder, removed when dropped.
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("simple-render-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    fn entries(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Where a world point appears in a `w × h` image of a model camera, by the pinhole model:
/// the camera sits at `cam_xpos`, the columns of `cam_xmat` are its right, up and backward
/// axes, and `cam_fovy` is the vertical field of view, so the focal length is
/// f = (h / 2) / tan(fovy / 2) pixels. Returns the continuous pixel coordinates (x right, y
/// down, from the top-left corner) and the pixels per metre at the point's depth (f / depth).
fn project(data: &Data, cam: CameraId, p: [f64; 3], w: u32, h: u32) -> Option<(f64, f64, f64)> {
    let c = data.camera_pos(cam);
    let m = data.camera_mat(cam);
    let v = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
    let axis = |i: usize| m[i] * v[0] + m[3 + i] * v[1] + m[6 + i] * v[2];
    let (xc, yc, zc) = (axis(0), axis(1), axis(2));
    let depth = -zc;
    if depth <= 0.0 {
        return None;
    }
    let fovy = data.model().camera_fovy(cam).to_radians();
    let f = f64::from(h) / 2.0 / (fovy / 2.0).tan();
    Some((
        f64::from(w) / 2.0 + f * xc / depth,
        f64::from(h) / 2.0 - f * yc / depth,
        f / depth,
    ))
}

/// Pixels where two frames differ clearly (sum of absolute channel differences above 24, far
/// above the ±1 rounding of the same colour, far below arm against table or floor).
fn changed(a: &Frame, b: &Frame) -> Vec<bool> {
    a.rgb
        .chunks(3)
        .zip(b.rgb.chunks(3))
        .map(|(p, q)| {
            p.iter()
                .zip(q)
                .map(|(x, y)| (i32::from(*x) - i32::from(*y)).abs())
                .sum::<i32>()
                > 24
        })
        .collect()
}

fn ee_site(model: &Model, side: Side) -> simple_bimanual::mujoco::SiteId {
    model.site(&format!("{}ee", side.prefix())).unwrap()
}

/// The arm (by name prefix) and body name of the geom drawn at a pixel, if any.
fn owner(model: &Model, mask: &GeomMask, x: i64, y: i64) -> Option<(Side, String)> {
    let g = mask.geom_at(u32::try_from(x).ok()?, u32::try_from(y).ok()?)?;
    let body = model.name(ObjKind::Body, model.geom_body(g).index())?;
    let side = Side::BOTH
        .into_iter()
        .find(|s| body.starts_with(s.prefix()))?;
    Some((side, body.to_owned()))
}

/// Pixels within `r` (a square) of continuous pixel coordinates (x, y).
fn window(x: f64, y: f64, r: i64) -> impl Iterator<Item = (i64, i64)> {
    let (cx, cy) = (x.floor() as i64, y.floor() as i64);
    (-r..=r).flat_map(move |dy| (-r..=r).map(move |dx| (cx + dx, cy + dy)))
}

#[test]
fn a_named_camera_shows_each_arm_where_forward_kinematics_puts_it() {
    let ctx = EglContext::new().unwrap();
    let model = dual_panda();
    let data = at_ready(&model);
    let mut r = Renderer::with_quality(&ctx, &model, W, H, Quality::FAST).unwrap();
    let cam = model.camera("front").unwrap();
    let view = Camera::Fixed(cam);
    let full = r.render(&data, &view).unwrap();
    assert_eq!(
        (full.width, full.height, full.rgb.len()),
        (W, H, (3 * W * H) as usize)
    );

    // Not blank: the floor, table and arms cover most of the frame, in many colours.
    let non_black = full
        .rgb
        .chunks(3)
        .filter(|p| p.iter().any(|&c| c > 8))
        .count();
    assert!(
        non_black > (W * H / 2) as usize,
        "{non_black} non-black pixels"
    );
    let mut colours: Vec<[u8; 3]> = full.rgb.chunks(3).map(|p| [p[0], p[1], p[2]]).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 200, "only {} colours", colours.len());

    // The same view without the arms (their geoms are in group 1, sites in group 0).
    r.set_geom_group(1, false).unwrap();
    r.set_site_group(0, false).unwrap();
    let background = r.render(&data, &view).unwrap();
    r.set_geom_group(1, true).unwrap();
    r.set_site_group(0, true).unwrap();
    let mask = r.render_geoms(&data, &view).unwrap();

    // The end-effector site is the centre of the pad's outer face. The pad is
    // PLATE_FOAM_THICKNESS thick and 14 cm wide, so every pixel within half its thickness of the
    // projected site shows that arm, whatever the view, and the pixel itself shows the plate.
    for side in Side::BOTH {
        let p = data.site_pos(ee_site(&model, side));
        let (x, y, px_per_m) = project(&data, cam, p, W, H).expect("in front of the camera");
        assert!((0.0..f64::from(W)).contains(&x) && (0.0..f64::from(H)).contains(&y));
        let r_px = (0.5 * PLATE_FOAM_THICKNESS * px_per_m).floor() as i64;
        assert!(r_px >= 2, "the test needs a resolvable pad ({r_px} px)");
        let plate = format!("{}plate", side.prefix());
        assert_eq!(
            owner(&model, &mask, x as i64, y as i64),
            Some((side, plate.clone())),
            "{side:?} end-effector projects to ({x:.1}, {y:.1})"
        );
        for (px, py) in window(x, y, r_px) {
            assert_eq!(
                owner(&model, &mask, px, py).map(|o| o.0),
                Some(side),
                "({px}, {py})"
            );
        }
        // And the colour there is the arm's, not the background's.
        let (cx, cy) = (x as u32, y as u32);
        assert_ne!(full.pixel(cx, cy), background.pixel(cx, cy));
    }

    // Swing the left arm about joint 1 by 0.8 rad: its end-effector moves by about 0.25 m, some
    // 50 pixels at this distance, onto what was floor. The right arm stays.
    let mut moved = at_ready(&model);
    let j1 = model
        .joint(&format!("{}joint1", Side::Left.prefix()))
        .unwrap();
    moved.qpos_mut()[model.joint_qpos_adr(j1)] += 0.8;
    moved.forward().unwrap();
    let after = r.render(&moved, &view).unwrap();
    let mask_after = r.render_geoms(&moved, &view).unwrap();
    let p_new = moved.site_pos(ee_site(&model, Side::Left));
    let (x, y, k) = project(&moved, cam, p_new, W, H).unwrap();
    let r_px = (0.5 * PLATE_FOAM_THICKNESS * k).floor() as i64;
    for (px, py) in window(x, y, r_px) {
        assert_eq!(
            owner(&model, &mask_after, px, py).map(|o| o.0),
            Some(Side::Left),
            "the moved end-effector is not drawn at ({px}, {py})"
        );
        assert_eq!(
            owner(&model, &mask, px, py),
            None,
            "({px}, {py}) already showed an arm before the move"
        );
    }
    assert!(
        window(x, y, r_px).any(|(px, py)| {
            let (px, py) = (px as u32, py as u32);
            after.pixel(px, py) != full.pixel(px, py)
        }),
        "the frame did not change where the end-effector went"
    );
    // MuJoCo reported no OpenGL error and no overfull scene along the way.
    assert_eq!(r.take_warnings(), Vec::<String>::new());
    // The right arm's pixels did not change at all.
    let p_right = data.site_pos(ee_site(&model, Side::Right));
    let (x, y, k) = project(&data, cam, p_right, W, H).unwrap();
    let r_px = (0.5 * PLATE_FOAM_THICKNESS * k).floor() as i64;
    for (px, py) in window(x, y, r_px) {
        let (px, py) = (px as u32, py as u32);
        assert_eq!(after.pixel(px, py), full.pixel(px, py));
    }
}

#[test]
fn every_named_camera_frames_both_arms_and_the_table() {
    for scene in ["dual_panda", "crate", "crate_high", "handover"] {
        let model = Model::from_xml_file(repo_path(&format!("models/{scene}.xml"))).unwrap();
        let data = at_ready(&model);
        assert_eq!(model.ncam(), cameras::names().len());
        // Points that must be in view: every body of both arms, their end-effectors, and the
        // table top's centre line from its back edge to its front edge.
        let mut points: Vec<[f64; 3]> = model
            .names(ObjKind::Body)
            .iter()
            .filter(|(_, n)| n.starts_with("left_") || n.starts_with("right_"))
            .map(|&(id, _)| data.body_pos(model.body_at(id).unwrap()))
            .collect();
        assert!(points.len() >= 16, "{scene}: {} arm bodies", points.len());
        for side in Side::BOTH {
            points.push(data.site_pos(ee_site(&model, side)));
        }
        for x in [-0.3, 0.0, 0.5, 1.0] {
            points.push([x, 0.0, 0.0]);
        }
        for name in cameras::names() {
            let cam = model.camera(name).unwrap();
            for (w, h) in [(640, 480), (1280, 720)] {
                for p in &points {
                    let (x, y, _) = project(&data, cam, *p, w, h)
                        .unwrap_or_else(|| panic!("{scene}/{name}: {p:?} is behind"));
                    // Inside, with a 2 % margin (the framing leaves 5 %).
                    let (mx, my) = (0.02 * f64::from(w), 0.02 * f64::from(h));
                    assert!(
                        x > mx && x < f64::from(w) - mx && y > my && y < f64::from(h) - my,
                        "{scene}/{name} at {w}×{h}: {p:?} projects to ({x:.0}, {y:.0})"
                    );
                }
            }
        }
    }
}

#[test]
fn overlays_draw_where_asked_in_top_down_pixel_coordinates() {
    let ctx = EglContext::new().unwrap();
    let model = dual_panda();
    let data = at_ready(&model);
    let mut r = Renderer::with_quality(&ctx, &model, W, H, Quality::FAST).unwrap();
    let view = Camera::Fixed(model.camera("top").unwrap());
    let plain = r.render(&data, &view).unwrap();

    // An opaque rectangle: exactly its pixels take its colour (0.2, 0.4, 1.0 → 51, 102, 255,
    // within 1 for rounding), and nothing outside changes.
    let bar = Rect {
        x: 100,
        y: 50,
        width: 120,
        height: 16,
    };
    let mut pass = r.draw(&data, &view).unwrap();
    pass.rect(bar, [0.2, 0.4, 1.0, 1.0]).unwrap();
    let with_bar = pass.finish().unwrap();
    for y in 0..H {
        for x in 0..W {
            let inside = (100..220).contains(&x) && (50..66).contains(&y);
            let p = with_bar.pixel(x, y).unwrap();
            if inside {
                let want = [51, 102, 255];
                assert!(
                    p.iter()
                        .zip(want)
                        .all(|(a, b)| (i32::from(*a) - b).abs() <= 1),
                    "({x}, {y}) is {p:?}"
                );
            } else {
                assert_eq!(
                    p,
                    plain.pixel(x, y).unwrap(),
                    "({x}, {y}) outside the bar changed"
                );
            }
        }
    }

    // Text: the changed pixels lie inside the box MuJoCo's font metrics give for it.
    let (tx, ty) = (300, 400);
    let text = "t = 1.25 s";
    let (tw, th) = (
        r.text_width(Font::Normal, text),
        r.text_height(Font::Normal),
    );
    assert!(tw > 20 && th > 8, "text box {tw}×{th}");
    let mut pass = r.draw(&data, &view).unwrap();
    pass.text(Font::Normal, text, tx, ty, [1.0, 1.0, 0.0])
        .unwrap();
    let with_text = pass.finish().unwrap();
    let diff = changed(&plain, &with_text);
    let mut n = 0;
    for (i, _) in diff.iter().enumerate().filter(|(_, d)| **d) {
        let (x, y) = ((i as u32 % W) as i32, (i as u32 / W) as i32);
        assert!(
            x >= tx - 1 && x <= tx + tw as i32 + 1 && y >= ty - 1 && y <= ty + th as i32 + 1,
            "text pixel at ({x}, {y}) outside its box"
        );
        n += 1;
    }
    assert!(n > 30, "only {n} text pixels");

    // A corner panel and a label draw something, and too long a panel text is refused.
    let mut pass = r.draw(&data, &view).unwrap();
    pass.overlay(
        Corner::TopRight,
        Font::Normal,
        "time\nlift",
        "1.0 s\n0.20 m",
    )
    .unwrap();
    pass.label(
        bar,
        Font::Normal,
        "force",
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
    )
    .unwrap();
    let long = "x".repeat(simple_bimanual::mujoco::render::MAX_OVERLAY_BYTES + 1);
    assert_eq!(
        pass.overlay(Corner::BottomLeft, Font::Normal, &long, ""),
        Err(RenderError::TextTooLong {
            len: long.len(),
            max: simple_bimanual::mujoco::render::MAX_OVERLAY_BYTES
        })
    );
    let panels = pass.finish().unwrap();
    let top_right = changed(&plain, &panels)
        .iter()
        .enumerate()
        .filter(|(i, d)| **d && (*i as u32 % W) > W / 2 && (*i as u32 / W) < H / 4)
        .count();
    assert!(top_right > 100, "{top_right} pixels of the top-right panel");
}

#[test]
fn a_free_camera_and_a_resized_renderer_see_the_same_scene() {
    let ctx = EglContext::new().unwrap();
    let model = dual_panda();
    let data = at_ready(&model);
    let free = FreeCamera::of_model(&model);
    // MuJoCo's default free camera takes its angles from <visual><global>.
    assert_eq!((free.azimuth_deg, free.elevation_deg), (180.0, -25.0));
    let mut small = Renderer::with_quality(&ctx, &model, 320, 240, Quality::FAST).unwrap();
    let mut large = Renderer::with_quality(&ctx, &model, 1280, 720, Quality::FAST).unwrap();
    let a = small.render(&data, &Camera::Free(free)).unwrap();
    let b = large.render(&data, &Camera::Free(free)).unwrap();
    assert_eq!(
        (a.width, a.height, b.width, b.height),
        (320, 240, 1280, 720)
    );
    // The whole 1280×720 buffer is drawn: a too small offscreen buffer (the model's default is
    // 640×480) would leave all but its bottom-left 640×480 black, and the bottom-right quarter
    // of this view shows the lit floor.
    let far_corner_lit = (640..1280)
        .flat_map(|x| (360..720).map(move |y| (x, y)))
        .filter(|&(x, y)| b.pixel(x, y).unwrap() != [0, 0, 0])
        .count();
    assert!(far_corner_lit > 640 * 360 / 2, "{far_corner_lit}");
    // The model's own quality (4x MSAA, shadows) renders too, and differs from the fast one.
    let mut fine = Renderer::new(&ctx, &model, 320, 240).unwrap();
    assert_eq!(fine.quality(), Quality::of_model(&model));
    let c = fine.render(&data, &Camera::Free(free)).unwrap();
    assert_ne!(a.rgb, c.rgb);
}

#[test]
fn each_thread_renders_with_its_own_context_and_gets_the_same_frame() {
    let frame = || {
        let ctx = EglContext::new().unwrap();
        let model = dual_panda();
        let data = at_ready(&model);
        let mut r = Renderer::with_quality(&ctx, &model, 320, 240, Quality::FAST).unwrap();
        r.render(&data, &Camera::Fixed(model.camera("side").unwrap()))
            .unwrap()
    };
    let threads: Vec<_> = (0..2).map(|_| std::thread::spawn(frame)).collect();
    let frames: Vec<Frame> = threads.into_iter().map(|t| t.join().unwrap()).collect();
    assert_eq!(frames[0], frames[1]);
    assert_eq!(frames[0], frame());
}

#[test]
fn impossible_requests_are_typed_errors() {
    let ctx = EglContext::new().unwrap();
    let model = dual_panda();
    let data = at_ready(&model);
    let size_error = |w, h| match Renderer::with_quality(&ctx, &model, w, h, Quality::FAST) {
        Err(RenderError::BadSize { width, height, .. }) => (width, height),
        other => panic!("{w}×{h}: expected BadSize, got {other:?}"),
    };
    // Empty, wider than OpenGL's largest buffer (llvmpipe: 16384), more pixels than 8K.
    assert_eq!(size_error(0, 480), (0, 480));
    assert_eq!(size_error(100_000, 64), (100_000, 64));
    assert_eq!(size_error(8192, 8192), (8192, 8192));

    assert_eq!(
        model.camera("ceiling"),
        Err(MjError::UnknownName {
            kind: ObjKind::Camera,
            name: "ceiling".to_owned()
        })
    );

    let mut r = Renderer::with_quality(&ctx, &model, 64, 48, Quality::FAST).unwrap();
    // A camera id of another model: the pendulum has no cameras.
    let pendulum = Model::from_xml_str(PENDULUM_AND_BOX).unwrap();
    let pendulum_data = Data::new(&pendulum).unwrap();
    let mut pr = Renderer::with_quality(&ctx, &pendulum, 64, 48, Quality::FAST).unwrap();
    let top = Camera::Fixed(model.camera("top").unwrap());
    assert!(matches!(
        pr.render(&pendulum_data, &top),
        Err(RenderError::Mujoco(MjError::BadId {
            kind: ObjKind::Camera,
            count: 0,
            ..
        }))
    ));
    // A state of another model.
    assert_eq!(
        r.render(&pendulum_data, &top).unwrap_err(),
        RenderError::ModelMismatch
    );
    // A degenerate free camera.
    let bad = FreeCamera {
        distance: 0.0,
        ..FreeCamera::of_model(&model)
    };
    assert!(matches!(
        r.render(&data, &Camera::Free(bad)),
        Err(RenderError::Mujoco(MjError::InvalidInput(_)))
    ));
    assert!(r.set_geom_group(6, false).is_err());
    // The renderer still works after all that.
    assert!(r.render(&data, &top).is_ok());
}

/// ffprobe's count of decoded frames and the stream's size and pixel format.
fn probe(path: &Path) -> (u64, u32, u32, String) {
    let json = common::ffprobe(path, "stream=nb_read_frames,width,height,pix_fmt");
    let s = &json["streams"][0];
    (
        s["nb_read_frames"].as_str().unwrap().parse().unwrap(),
        s["width"].as_u64().unwrap() as u32,
        s["height"].as_u64().unwrap() as u32,
        s["pix_fmt"].as_str().unwrap().to_owned(),
    )
}

#[test]
fn a_rendered_video_has_exactly_the_frames_written() {
    let dir = Scratch::new("video");
    let ctx = EglContext::new().unwrap();
    let model = dual_panda();
    let data = at_ready(&model);
    let (w, h, n) = (320, 240, 17u32);
    let mut r = Renderer::with_quality(&ctx, &model, w, h, Quality::FAST).unwrap();
    let path = dir.0.join("orbit.mp4");
    let mut video = VideoWriter::create(&path, w, h, 30).unwrap();
    let mut camera = FreeCamera::of_model(&model);
    for i in 0..n {
        camera.azimuth_deg = 150.0 + 4.0 * f64::from(i);
        let mut pass = r.draw(&data, &Camera::Free(camera)).unwrap();
        pass.overlay(Corner::TopLeft, Font::Normal, "frame", &i.to_string())
            .unwrap();
        video.write_frame(&pass.finish().unwrap()).unwrap();
    }
    // While encoding, only the hidden temporary file exists.
    assert!(!path.exists());
    assert_eq!(video.finish().unwrap(), u64::from(n));
    assert_eq!(probe(&path), (u64::from(n), w, h, "yuv420p".to_owned()));
    assert_eq!(dir.entries(), ["orbit.mp4"]);

    // A frame of the wrong size is refused; an unfinished video leaves nothing behind.
    let other = dir.0.join("dropped.mp4");
    let mut video = VideoWriter::create(&other, w, h, 30).unwrap();
    let wrong = Frame {
        width: 2,
        height: 2,
        rgb: vec![0; 12],
    };
    assert!(matches!(
        video.write_frame(&wrong),
        Err(VideoError::FrameSize { got_width: 2, .. })
    ));
    video.write_rgb(&vec![128; (3 * w * h) as usize]).unwrap();
    drop(video);
    assert_eq!(dir.entries(), ["orbit.mp4"]);
}

#[test]
fn encoder_failures_are_typed_and_leave_no_file() {
    let dir = Scratch::new("encoder");
    let path = dir.0.join("out.mp4");
    let missing = VideoSettings {
        ffmpeg: "/nonexistent/ffmpeg".into(),
        ..VideoSettings::default()
    };
    let err = VideoWriter::with_settings(&path, 64, 48, &missing).unwrap_err();
    assert!(matches!(err, VideoError::FfmpegMissing { .. }), "{err:?}");
    assert!(err.to_string().contains("Debian's ffmpeg package"), "{err}");

    // An "ffmpeg" that complains and exits: its message is in the error.
    let fake = dir.0.join("fake-ffmpeg");
    std::fs::write(
        &fake,
        "#!/bin/sh\necho 'Unknown encoder libx264' >&2\nexit 1\n",
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let failing = VideoSettings {
        ffmpeg: fake.clone().into(),
        ..VideoSettings::default()
    };
    let mut video = VideoWriter::with_settings(&path, 64, 48, &failing).unwrap();
    let frame = vec![0u8; 3 * 64 * 48];
    // The pipe may take the first frames before the child has exited; writing or finishing
    // reports the failure.
    let err = (0..1000)
        .find_map(|_| video.write_rgb(&frame).err())
        .unwrap_or_else(|| video.finish().unwrap_err());
    match &err {
        VideoError::FfmpegFailed { stderr_tail, .. } => {
            assert!(stderr_tail.contains("Unknown encoder libx264"), "{err}")
        }
        other => panic!("expected FfmpegFailed, got {other:?}"),
    }
    assert_eq!(dir.entries(), ["fake-ffmpeg"]);

    // Sizes libx264 cannot take in yuv420p, a bad rate, a non-MP4 name.
    for (w, h, fps, name) in [
        (63, 48, 30, "a.mp4"),
        (64, 48, 0, "a.mp4"),
        (64, 48, 30, "a.avi"),
    ] {
        let err = VideoWriter::create(&dir.0.join(name), w, h, fps).unwrap_err();
        assert!(matches!(err, VideoError::Settings { .. }), "{err:?}");
    }
    // A missing output folder.
    let err = VideoWriter::create(&dir.0.join("no/such/dir.mp4"), 64, 48, 30).unwrap_err();
    assert!(matches!(err, VideoError::Io { .. }), "{err:?}");
}

#[test]
fn a_png_still_decodes_to_the_same_pixels_top_row_first() {
    let dir = Scratch::new("png");
    // A gradient whose rows differ, so a flip would show.
    let (w, h) = (7u32, 5u32);
    let rgb: Vec<u8> = (0..h)
        .flat_map(|y| (0..w).flat_map(move |x| [(10 * x) as u8, (40 * y) as u8, 200]))
        .collect();
    let frame = Frame {
        width: w,
        height: h,
        rgb,
    };
    let path = dir.0.join("still.png");
    video::write_png(&path, &frame).unwrap();
    let decoder = png::Decoder::new(std::fs::File::open(&path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), (w, h));
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(&buf[..info.buffer_size()], &frame.rgb[..]);
    assert_eq!(dir.entries(), ["still.png"]);
}
