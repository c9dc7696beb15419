//! Starting the studio: the flags of `simple studio`, the scene, the demonstrations and the
//! first view, then the window's loop.

use std::path::PathBuf;

use clap::Args;
use nalgebra::Vector3;

use super::app::App;
use super::error_screen::error_screen;
use super::input::Mouse;
use super::sim::Sim;
use super::TITLE;
use crate::app::session_args::{load_model, DemoArg};
use crate::app::{validate, ArgError, CliError};
use crate::execution::SessionParams;
use crate::mujoco::render::{FreeCamera, Quality, Renderer};
use crate::mujoco::window::Window;
use crate::mujoco::{Data, ObjKind};
use crate::policy::{ArmDemo, Recording};

/// The flags of `simple studio`, as parsed.
#[derive(Args, Debug)]
pub struct StudioArgs {
    /// The scene, e.g. models/dual_panda.xml (a scene with both arms, as `simple execute`).
    pub scene: PathBuf,
    /// ARM=FILE: a demonstration to start with (our CSV or an authors' .npz), as in `simple
    /// execute`; more can be dropped onto the window.
    #[arg(long = "demo")]
    pub demos: Vec<DemoArg>,
    /// Recording rate, policy rate and sample rate of .npz files, Hz.
    #[arg(long, default_value_t = 30.0, value_parser = validate::rate_hz)]
    pub rate: f64,
    /// Couple the two arms during executions (eq. 16-17); C toggles it.
    #[arg(long)]
    pub coupled: bool,
    /// Where S saves the recording: .csv (ours) or .npz (the authors').
    #[arg(long, default_value = "demonstration.csv")]
    pub save: PathBuf,
    /// Window size WIDTHxHEIGHT, pixels.
    #[arg(long, default_value = "1280x720", value_parser = window_size)]
    pub size: (u32, u32),
    /// Anti-aliasing samples of the window (0: none, the fastest on a software renderer).
    #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=16))]
    pub samples: u32,
    /// The view to start from: a camera of the scene (front, top, side, left, right in the
    /// generated scenes), taken over by a free camera that the mouse moves.
    #[arg(long, default_value = "front")]
    pub camera: String,
}

fn window_size(s: &str) -> Result<(u32, u32), ArgError> {
    let bad = || ArgError::Number {
        value: s.to_owned(),
        expected: "WIDTHxHEIGHT in pixels, each 64 to 8192, e.g. 1280x720",
    };
    let (w, h) = s.trim().split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if !(64..=8192).contains(&w) || !(64..=8192).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

/// `simple studio`: opens the window and runs until it is closed. A scene that does not load
/// is shown as an error in the window (and on stderr) until it is closed, then exits 2.
pub fn studio(args: StudioArgs) -> Result<String, CliError> {
    let (w, h) = args.size;
    let window = Window::open(TITLE, w, h, args.samples).map_err(CliError::failure)?;
    eprintln!("studio: window {w}x{h}, GLFW {}", Window::glfw_version());
    let model = match load_model(&args.scene) {
        Ok(m) => m,
        Err(e) => return error_screen(&window, format!("cannot load the scene: {e}")),
    };
    let mut params = SessionParams {
        rate_hz: args.rate,
        ..SessionParams::default()
    };
    params.coupling = Some(crate::control::CouplingParams::default());
    let mut messages = Vec::new();
    let mut demos: [Option<ArmDemo>; 2] = [None, None];
    for d in &args.demos {
        match load_demo(d, args.rate) {
            Ok(demo) => {
                messages.push(format!(
                    "{} demonstration from {}",
                    d.side,
                    d.path.display()
                ));
                demos[d.side.index()] = Some(demo);
            }
            Err(e) => messages.push(format!("error: {e}")),
        }
    }
    let sim = match Sim::new(&model, demos, params, args.coupled) {
        Ok(s) => s,
        Err(e) => {
            return error_screen(
                &window,
                format!("cannot simulate {}: {e}", args.scene.display()),
            )
        }
    };
    let camera = match start_camera(sim.data(), &args.camera) {
        Ok(c) => c,
        Err(e) => return error_screen(&window, e),
    };
    let renderer =
        Renderer::with_quality(&window, &model, w, h, Quality::FAST).map_err(CliError::failure)?;
    eprintln!("studio: OpenGL {}", renderer.gl_info());
    let mut app = App {
        window: &window,
        renderer,
        sim,
        camera,
        mouse: Mouse::new(),
        selection: None,
        both_hands: false,
        help: false,
        paused: false,
        save: args.save,
        rate_hz: args.rate,
        messages: Vec::new(),
        rtf: 0.0,
        fps: 0.0,
    };
    for m in messages {
        app.say(m);
    }
    let report = app.run().map_err(CliError::failure)?;
    Ok(report)
}

/// Reads one `--demo` (or a dropped file) for its arm.
fn load_demo(d: &DemoArg, rate: f64) -> Result<ArmDemo, String> {
    let rec = Recording::read(&d.path, rate, d.side).map_err(|e| e.to_string())?;
    rec.arm(d.side)
        .cloned()
        .ok_or_else(|| format!("{}: no {} arm in it", d.path.display(), d.side))
}

/// A free camera showing what the scene's camera `name` shows (same position and direction;
/// the named cameras have no roll), or the model's default free camera for "free".
fn start_camera(data: &Data, name: &str) -> Result<FreeCamera, String> {
    let model = data.model();
    if name == "free" {
        return Ok(FreeCamera::of_model(model));
    }
    let id = model.camera(name).map_err(|_| {
        let names: Vec<&str> = model
            .names(ObjKind::Camera)
            .into_iter()
            .map(|(_, n)| n)
            .collect();
        format!(
            "the scene has no camera {name:?}; it has {} and free",
            names.join(", ")
        )
    })?;
    let pos = data.camera_pos(id);
    let m = data.camera_mat(id);
    // The camera looks along its −z axis (the third column of cam_xmat).
    let f = Vector3::new(-m[2], -m[5], -m[8]).normalize();
    // Look at where the view axis meets the table plane (z = 0), or 2 m ahead.
    let distance = if f.z < -0.05 { -pos[2] / f.z } else { 2.0 };
    let lookat = Vector3::from(pos) + f * distance;
    Ok(FreeCamera {
        lookat: lookat.into(),
        distance,
        azimuth_deg: f.y.atan2(f.x).to_degrees(),
        elevation_deg: f.z.clamp(-1.0, 1.0).asin().to_degrees(),
    })
}
