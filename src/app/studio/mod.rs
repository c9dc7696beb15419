//! `simple studio SCENE`: a live viewer (a GLFW window) in which a person teaches, corrects
//! and executes as in Algorithm 1: kinesthetic teaching with the mouse (the arms in teaching
//! mode; double-click a hand, Ctrl + right drag pulls it with MuJoCo's perturbation spring,
//! optionally both hands together), recording at 30 Hz while toggled and saving to our CSV or
//! the authors' `.npz`; executing the learned policies, where dragging an arm is an
//! interactive correction that becomes the new demonstration when the run ends; keyboard
//! teleoperation of the selected arm's attractor. The simulation is paced to real time
//! (1 kHz control), and the real-time factor reached is shown and printed.
//!
//! Everything the studio does is also printed on stderr as `studio: ...` lines (selection,
//! pulls with the spring's reference, recordings, saves, the real-time factor), so that a
//! script driving the window (tests/studio.rs, with xdotool) can follow it. A file that does
//! not load is a message in the window and on stderr, never a crash.

mod input;
mod overlay;
mod sim;

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use nalgebra::Vector3;

use self::input::{Button, Drag, Gesture, Mods, Mouse};
use self::sim::{Mode, Sim, Teleop};
use super::session_args::{load_model, DemoArg};
use super::{validate, CliError};
use crate::execution::SessionParams;
use crate::mujoco::render::{
    Camera, FreeCamera, MouseMove, Quality, RenderError, Renderer, Selection,
};
use crate::mujoco::window::{Action, Key, Modifiers, MouseButton, Window, WindowEvent};
use crate::mujoco::{Data, Model, ObjKind};
use crate::policy::{ArmDemo, Recording};
use crate::robot::Side;

/// The window's title (what a script looks the window up by).
pub const TITLE: &str = "simple studio";

/// The most simulated time one frame may catch up, s: after a longer stall (a suspended
/// process) the simulation falls behind instead of racing to catch up. A simulated second
/// costs about 50 ms of one core (the studio prints the share), so catching up one is cheap,
/// and frames of a loaded software renderer (100–300 ms) lose nothing.
const MAX_CATCH_UP_S: f64 = 1.0;

/// How often the real-time factor is printed and refreshed on the overlay, s.
const RTF_INTERVAL_S: f64 = 2.0;

/// How long a message stays on the overlay, s.
const MESSAGE_S: f64 = 10.0;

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

fn window_size(s: &str) -> Result<(u32, u32), super::ArgError> {
    let bad = || super::ArgError::Number {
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

/// Shows `message` in the window (and on stderr) until the window is closed; exit code 2.
fn error_screen(window: &Window, message: String) -> Result<String, CliError> {
    eprintln!("studio: error: {message}");
    let empty = Model::from_xml_str("<mujoco/>").map_err(CliError::failure)?;
    let mut data = Data::new(&empty).map_err(CliError::failure)?;
    data.forward().map_err(CliError::failure)?;
    let (w, h) = window.framebuffer_size();
    let mut renderer = Renderer::with_quality(window, &empty, w.max(1), h.max(1), Quality::FAST)
        .map_err(CliError::failure)?;
    let camera = Camera::Free(FreeCamera::of_model(&empty));
    let lines = wrap(&format!("error: {message}"), 100);
    while !window.should_close() {
        for (_, e) in window.events() {
            if let WindowEvent::Key(Key::Q, _, Action::Press, m) = e {
                if m.contains(Modifiers::Control) {
                    window.close();
                }
            }
        }
        let (w, h) = window.framebuffer_size();
        if w > 0 && h > 0 {
            let mut pass = renderer
                .draw_window(&data, &camera, None, w, h)
                .map_err(CliError::failure)?;
            // The pass borrows the renderer until its last use; the buffers are swapped after.
            let line = pass.text_height(crate::mujoco::render::Font::Normal) as i32;
            for (k, l) in lines.iter().enumerate() {
                pass.text(
                    crate::mujoco::render::Font::Normal,
                    l,
                    20,
                    20 + k as i32 * (line + 4),
                    [1.0, 0.4, 0.35],
                )
                .map_err(CliError::failure)?;
            }
            pass.text(
                crate::mujoco::render::Font::Normal,
                "close the window (or Ctrl + Q) to quit",
                20,
                40 + lines.len() as i32 * (line + 4),
                [1.0, 1.0, 1.0],
            )
            .map_err(CliError::failure)?;
            window.swap_buffers();
        }
        std::thread::sleep(std::time::Duration::from_millis(30));
    }
    Err(CliError::bad_input(StudioError { message }))
}

/// Splits `text` into lines of at most `width` characters at spaces.
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for word in text.split_whitespace() {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.len() + 1 + word.len() > width {
            lines.push(word.to_owned());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(word);
        }
    }
    lines
}

/// A studio session that could not start (its message was shown in the window).
#[derive(Debug, thiserror::Error)]
#[error("{message}")]
pub struct StudioError {
    /// What went wrong.
    pub message: String,
}

/// The running studio: the window, renderer, simulation and what the person is doing.
struct App<'w, 'm> {
    window: &'w Window,
    renderer: Renderer<'w>,
    sim: Sim<'m>,
    camera: FreeCamera,
    mouse: Mouse,
    /// The last selection (for the point a pull starts from).
    selection: Option<Selection>,
    both_hands: bool,
    help: bool,
    paused: bool,
    save: PathBuf,
    rate_hz: f64,
    /// Messages with the wall-clock time they appeared.
    messages: Vec<(Instant, String)>,
    rtf: f64,
    fps: f64,
}

impl<'w, 'm> App<'w, 'm>
where
    'm: 'w,
{
    fn say(&mut self, text: String) {
        eprintln!("studio: {text}");
        self.messages.push((Instant::now(), text));
        if self.messages.len() > 20 {
            self.messages.remove(0);
        }
    }

    /// The main loop: input, simulation paced to real time, drawing; returns the summary.
    fn run(&mut self) -> Result<String, RenderError> {
        let started = Instant::now();
        let sim_started = self.sim.time();
        let mut last = Instant::now();
        let mut owed = 0.0f64;
        let mut interval = (Instant::now(), self.sim.time(), 0u64);
        // Wall-clock time spent stepping the simulation, s (in this interval, and in all).
        let (mut stepping, mut stepping_all) = (0.0f64, 0.0f64);
        let mut frames = 0u64;
        let mut announced = false;
        let mut teleop = Teleop::default();
        let k_max = self.sim_stiffness_scale();
        while !self.window.should_close() {
            for (t, event) in self.window.events() {
                self.handle(t, event)?;
            }
            for m in self.sim.take_messages() {
                self.say(m);
            }
            teleop = self.teleop_keys(teleop);
            // Pacing: owe the wall-clock time since the last frame (at most MAX_CATCH_UP_S),
            // and step the 1 kHz cycle until it is paid.
            let now = Instant::now();
            let wall = now.duration_since(last).as_secs_f64();
            last = now;
            if !self.paused {
                owed = (owed + wall).min(MAX_CATCH_UP_S);
            }
            let dt = self.sim.dt();
            let steps_began = Instant::now();
            while owed >= dt {
                if let Err(e) = self.sim.step(&teleop) {
                    self.say(format!(
                        "error: the simulation failed ({e}); paused: the scene must be \
                         reloaded (restart the studio)"
                    ));
                    self.paused = true;
                    owed = 0.0;
                    break;
                }
                owed -= dt;
            }
            let spent = steps_began.elapsed().as_secs_f64();
            stepping += spent;
            stepping_all += spent;
            for m in self.sim.take_messages() {
                self.say(m);
            }
            self.draw(k_max)?;
            frames += 1;
            if !announced {
                announced = true;
                self.announce_hands();
            }
            let span = interval.0.elapsed().as_secs_f64();
            if span >= RTF_INTERVAL_S {
                self.rtf = (self.sim.time() - interval.1) / span;
                self.fps = (frames - interval.2) as f64 / span;
                eprintln!(
                    "studio: t = {:.2} s, real-time factor {:.2}, {:.1} frames/s, simulation \
                     {:.0} % of the wall clock",
                    self.sim.time(),
                    self.rtf,
                    self.fps,
                    100.0 * stepping / span
                );
                interval = (Instant::now(), self.sim.time(), frames);
                stepping = 0.0;
            }
        }
        let wall = started.elapsed().as_secs_f64();
        let simulated = self.sim.time() - sim_started;
        Ok(format!(
            "studio: simulated {simulated:.2} s in {wall:.2} s of wall-clock time (real-time \
             factor {:.2}), {frames} frames ({:.1} frames/s); the 1 kHz simulation took \
             {:.0} % of the wall clock ({:.0} µs per simulated ms)\n",
            simulated / wall.max(1e-9),
            frames as f64 / wall.max(1e-9),
            100.0 * stepping_all / wall.max(1e-9),
            1e6 * stepping_all / (simulated / self.sim.dt()).max(1.0)
        ))
    }

    /// Full scale of the stiffness bars: the nominal translational stiffness.
    fn sim_stiffness_scale(&self) -> f64 {
        crate::control::PAPER_STIFFNESS.0
    }

    /// Prints where each hand appears in the window (the projection of its centre of mass):
    /// where a script clicks to select it.
    fn announce_hands(&mut self) {
        let data = self.sim.data();
        let scale = self.pixel_scale();
        for (i, side) in Side::BOTH.iter().enumerate() {
            let hand = self.sim.hand(i);
            let com = data.body_com(hand);
            if let Some((x, y)) = self.renderer.project(com) {
                let name = data
                    .model()
                    .name(ObjKind::Body, hand.index())
                    .unwrap_or("?");
                eprintln!(
                    "studio: {side} hand ({name}) at pixel {:.0} {:.0}",
                    x / scale.0,
                    y / scale.1
                );
            }
        }
        eprintln!("studio: ready");
    }

    /// Framebuffer pixels per window coordinate (1 without display scaling).
    fn pixel_scale(&self) -> (f64, f64) {
        let (fw, fh) = self.window.framebuffer_size();
        let (ww, wh) = self.window.window_size();
        (
            f64::from(fw.max(1)) / f64::from(ww.max(1)),
            f64::from(fh.max(1)) / f64::from(wh.max(1)),
        )
    }

    fn draw(&mut self, k_max: f64) -> Result<(), RenderError> {
        let (w, h) = self.window.framebuffer_size();
        if w == 0 || h == 0 {
            return Ok(());
        }
        let selected = match (self.sim.perturbation.body(), self.sim.selected_arm()) {
            (_, Some(i)) => format!("{} hand", Side::BOTH[i]),
            (Some(b), None) => self
                .sim
                .data()
                .model()
                .name(ObjKind::Body, b.index())
                .unwrap_or("a body")
                .to_owned(),
            (None, None) => "nothing".to_owned(),
        };
        self.messages
            .retain(|(t, _)| t.elapsed().as_secs_f64() < MESSAGE_S);
        let messages: Vec<String> = self.messages.iter().map(|(_, m)| m.clone()).collect();
        let status = overlay::Status {
            mode: self.sim.mode().name(),
            time_s: self.sim.time(),
            real_time_factor: self.rtf,
            fps: self.fps,
            recording: self.sim.recording_samples(),
            selected,
            both_hands: self.both_hands,
            coupled: self.sim.coupled(),
            paused: self.paused,
            messages: &messages,
            help: self.help,
        };
        let arms = self.sim.arm_views();
        let camera = Camera::Free(self.camera);
        {
            let mut pass = self.renderer.draw_window(
                self.sim.data(),
                &camera,
                Some(&self.sim.perturbation),
                w,
                h,
            )?;
            overlay::draw(&mut pass, &status, &arms, k_max)?;
        }
        self.window.swap_buffers();
        Ok(())
    }

    /// The teleoperation keys held now (arrows and Page Up/Down; with Shift, rotation).
    fn teleop_keys(&self, _previous: Teleop) -> Teleop {
        let down = |k: Key| self.window.key_down(k);
        let axis =
            |neg: Key, pos: Key| f64::from(u8::from(down(pos))) - f64::from(u8::from(down(neg)));
        // In the default front view (looking along −x): screen right is +y, up the screen is
        // away from the viewer (−x), Page Up is +z.
        let v = [
            axis(Key::Up, Key::Down),
            axis(Key::Left, Key::Right),
            axis(Key::PageDown, Key::PageUp),
        ];
        let shift = down(Key::LeftShift) || down(Key::RightShift);
        if shift {
            Teleop {
                translate: [0.0; 3],
                rotate: v,
            }
        } else {
            Teleop {
                translate: v,
                rotate: [0.0; 3],
            }
        }
    }

    fn handle(&mut self, t: f64, event: WindowEvent) -> Result<(), RenderError> {
        let scale = self.pixel_scale();
        let gestures = match event {
            WindowEvent::CursorPos(x, y) => self.mouse.moved(x * scale.0, y * scale.1),
            WindowEvent::MouseButton(b, action, mods) => {
                let button = match b {
                    MouseButton::Button1 => Button::Left,
                    MouseButton::Button2 => Button::Right,
                    MouseButton::Button3 => Button::Middle,
                    _ => return Ok(()),
                };
                let mods = Mods {
                    ctrl: mods.contains(Modifiers::Control),
                    shift: mods.contains(Modifiers::Shift),
                };
                match action {
                    Action::Press => self.mouse.press(t, button, mods),
                    Action::Release => self.mouse.release(button),
                    Action::Repeat => Vec::new(),
                }
            }
            WindowEvent::Scroll(_, dy) => self.mouse.scrolled(dy),
            WindowEvent::Key(key, _, Action::Press, mods) => {
                self.key(key, mods);
                Vec::new()
            }
            WindowEvent::FileDrop(paths) => {
                for p in paths {
                    self.dropped(p);
                }
                Vec::new()
            }
            _ => Vec::new(),
        };
        for g in gestures {
            self.gesture(g)?;
        }
        Ok(())
    }

    fn gesture(&mut self, g: Gesture) -> Result<(), RenderError> {
        match g {
            Gesture::Select { x, y } => {
                let hit = self.renderer.select(self.sim.data(), x, y)?;
                self.select(hit);
            }
            Gesture::Begin { drag, .. } => match drag {
                Drag::Pull { .. } | Drag::Turn => self.start_pull(matches!(drag, Drag::Turn))?,
                _ => {}
            },
            Gesture::Move { drag, dx, dy } => {
                let action = match drag {
                    Drag::Pull { horizontal: false } => MouseMove::MoveV,
                    Drag::Pull { horizontal: true } => MouseMove::MoveH,
                    Drag::Turn => MouseMove::RotateV,
                    Drag::Orbit { horizontal } => {
                        if horizontal {
                            MouseMove::RotateH
                        } else {
                            MouseMove::RotateV
                        }
                    }
                    Drag::Pan { horizontal } => {
                        if horizontal {
                            MouseMove::MoveH
                        } else {
                            MouseMove::MoveV
                        }
                    }
                    Drag::Zoom => MouseMove::Zoom,
                };
                match drag {
                    Drag::Pull { .. } | Drag::Turn => {
                        if self.sim.perturbation.is_active() {
                            let data = self.sim.data();
                            let mut p = self.sim.perturbation.clone();
                            self.renderer
                                .move_perturbation(data, &mut p, action, dx, dy)?;
                            self.sim.perturbation = p;
                        }
                    }
                    _ => self
                        .renderer
                        .move_camera(&mut self.camera, action, dx, dy)?,
                }
            }
            Gesture::End { drag } => {
                if matches!(drag, Drag::Pull { .. } | Drag::Turn)
                    && self.sim.perturbation.is_active()
                {
                    let end = self.sim.perturbation.reference();
                    let arm = self.sim.selected_arm();
                    self.sim.release();
                    let mut text = format!(
                        "released; spring reference at {:.4} {:.4} {:.4} m",
                        end[0], end[1], end[2]
                    );
                    if let Some(i) = arm {
                        let q = self.sim.arm_q(i);
                        let q: Vec<String> = q.iter().map(|v| format!("{v:.4}")).collect();
                        text.push_str(&format!(
                            "; {} arm joints {} rad",
                            Side::BOTH[i],
                            q.join(" ")
                        ));
                    }
                    self.say(text);
                }
            }
            Gesture::Scroll { dy } => {
                let h = f64::from(self.window.framebuffer_size().1);
                self.renderer.move_camera(
                    &mut self.camera,
                    MouseMove::Zoom,
                    0.0,
                    -0.05 * dy * h,
                )?;
            }
        }
        Ok(())
    }

    /// Selects what was hit: a part of an arm selects that arm's hand.
    fn select(&mut self, hit: Option<Selection>) {
        let Some(mut sel) = hit else {
            self.sim.perturbation.select(None);
            self.selection = None;
            self.say("selection cleared".to_owned());
            return;
        };
        let model = self.sim.data().model();
        let text = if let Some(i) = self.sim.arm_of(sel.body) {
            sel.body = self.sim.hand(i);
            let name = model.name(ObjKind::Body, sel.body.index()).unwrap_or("?");
            format!("selected the {} hand ({name})", Side::BOTH[i])
        } else {
            let name = model.name(ObjKind::Body, sel.body.index()).unwrap_or("?");
            format!("selected body {name}")
        };
        self.sim.perturbation.select(Some(sel.body));
        self.selection = Some(sel);
        self.say(text);
    }

    fn start_pull(&mut self, rotate: bool) -> Result<(), RenderError> {
        let Some(body) = self.sim.perturbation.body() else {
            self.say("double-click a hand first, then Ctrl + right drag pulls it".to_owned());
            return Ok(());
        };
        let data = self.sim.data();
        let sel = match self.selection {
            Some(s) if s.body == body => s,
            _ => {
                let Some(geom) = (0..data.model().ngeom())
                    .filter_map(|g| data.model().geom_at(g).ok())
                    .find(|g| data.model().geom_body(*g) == body)
                else {
                    return Ok(());
                };
                Selection {
                    body,
                    geom,
                    point: data.body_com(body),
                }
            }
        };
        let mut p = self.sim.perturbation.clone();
        self.renderer
            .start_perturbation(data, &mut p, &sel, rotate)?;
        self.sim.perturbation = p;
        let r = self.sim.perturbation.reference();
        let what = match self.sim.arm_of(body) {
            Some(i) => format!("the {} hand", Side::BOTH[i]),
            None => "the body".to_owned(),
        };
        let text = format!(
            "{} {what}; spring reference at {:.4} {:.4} {:.4} m",
            if rotate { "turning" } else { "pulling" },
            r[0],
            r[1],
            r[2]
        );
        self.say(text);
        if self.both_hands && !rotate && self.sim.selected_arm().is_some() {
            if let Err(e) = self.sim.follow_with_other_hand() {
                self.say(format!("error: {e}"));
            } else {
                self.say("the other hand follows (both hands)".to_owned());
            }
        }
        Ok(())
    }

    fn key(&mut self, key: Key, mods: Modifiers) {
        let ctrl = mods.contains(Modifiers::Control);
        match key {
            Key::Q if ctrl => self.window.close(),
            Key::F1 => self.help = !self.help,
            Key::T => self.switch(Mode::Teach),
            Key::Y => {
                if self.sim.selected_arm().is_none() {
                    self.say(
                        "teleoperation moves the selected arm: double-click a hand or press Tab"
                            .to_owned(),
                    );
                }
                self.switch(Mode::Teleop)
            }
            Key::E => {
                if self.sim.mode() == Mode::Execute {
                    self.switch(Mode::Hold)
                } else {
                    self.switch(Mode::Execute)
                }
            }
            Key::H => self.switch(Mode::Hold),
            Key::R => self.sim.toggle_recording(),
            Key::S => self.save(),
            Key::B => {
                self.both_hands = !self.both_hands;
                let text = format!(
                    "both hands {}",
                    if self.both_hands {
                        "on: a pull of one hand moves the other with it"
                    } else {
                        "off"
                    }
                );
                self.say(text);
            }
            Key::C => self.sim.toggle_coupling(),
            Key::G => match self.sim.selected_arm() {
                Some(i) => self.sim.toggle_gripper(i),
                None => self.say("select a hand to open or close its gripper".to_owned()),
            },
            Key::P => {
                self.paused = !self.paused;
                let text = if self.paused { "paused" } else { "running" };
                self.say(text.to_owned());
            }
            Key::Tab => {
                let next = self.sim.selected_arm().map_or(1, |i| 1 - i);
                let hand = self.sim.hand(next);
                self.sim.perturbation.select(Some(hand));
                self.selection = None;
                self.say(format!("selected the {} hand", Side::BOTH[next]));
            }
            Key::Escape => {
                self.sim.perturbation.select(None);
                self.selection = None;
                self.say("selection cleared".to_owned());
            }
            _ => {}
        }
    }

    fn switch(&mut self, mode: Mode) {
        self.sim.set_mode(mode);
        if self.sim.mode() == mode {
            self.say(format!("mode: {}", mode.name()));
        }
    }

    fn save(&mut self) {
        let Some(rec) = self.sim.recording_to_save() else {
            self.say("error: nothing recorded yet (R starts and stops a recording)".to_owned());
            return;
        };
        let path = self.save.clone();
        let npz = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("npz"));
        let result = if npz {
            rec.write_npz(&path).map_err(|e| e.to_string())
        } else {
            rec.write_csv(&path).map_err(|e| e.to_string())
        };
        let n = rec.arms.first().map_or(0, |(_, d)| d.len());
        match result {
            Ok(()) => self.say(format!("saved {n} samples to {}", path.display())),
            Err(e) => self.say(format!("error: cannot save: {e}")),
        }
    }

    /// A file dropped on the window: the demonstrations it holds (a single-arm file is for
    /// the selected arm, or the right one).
    fn dropped(&mut self, path: PathBuf) {
        let single = self
            .sim
            .selected_arm()
            .map_or(Side::Right, |i| Side::BOTH[i]);
        match Recording::read(&path, self.rate_hz, single) {
            Ok(rec) => {
                let mut loaded = Vec::new();
                for (side, demo) in rec.arms {
                    self.sim.set_demo(side.index(), demo);
                    loaded.push(side.name());
                }
                self.say(format!(
                    "{} demonstration from {}",
                    loaded.join(" and "),
                    path.display()
                ));
            }
            Err(e) => self.say(format!("error: {e}")),
        }
    }
}
