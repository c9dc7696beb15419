//! The running studio ([`App`]): the window, the renderer, the simulation and what the person
//! is doing; its loop paces the 1 kHz simulation to the wall clock, draws each frame with its
//! overlay and reports the real-time factor.

use std::path::PathBuf;
use std::time::Instant;

use super::input::Mouse;
use super::overlay;
use super::sim::{Sim, Teleop};
use crate::mujoco::render::{Camera, FreeCamera, RenderError, Renderer, Selection};
use crate::mujoco::window::{Key, Window};
use crate::mujoco::ObjKind;
use crate::robot::Side;

/// The most simulated time one frame may catch up, s: after a longer stall (a suspended
/// process) the simulation falls behind instead of racing to catch up. A simulated second
/// costs about 50 ms of one core (the studio prints the share), so catching up one is cheap,
/// and frames of a loaded software renderer (100–300 ms) lose nothing.
const MAX_CATCH_UP_S: f64 = 1.0;

/// How often the real-time factor is printed and refreshed on the overlay, s.
const RTF_INTERVAL_S: f64 = 2.0;

/// How long a message stays on the overlay, s.
const MESSAGE_S: f64 = 10.0;

/// The running studio: the window, renderer, simulation and what the person is doing.
pub(super) struct App<'w, 'm> {
    pub(super) window: &'w Window,
    pub(super) renderer: Renderer<'w>,
    pub(super) sim: Sim<'m>,
    pub(super) camera: FreeCamera,
    pub(super) mouse: Mouse,
    /// The last selection (for the point a pull starts from).
    pub(super) selection: Option<Selection>,
    pub(super) both_hands: bool,
    pub(super) help: bool,
    pub(super) paused: bool,
    pub(super) save: PathBuf,
    pub(super) rate_hz: f64,
    /// Messages with the wall-clock time they appeared.
    pub(super) messages: Vec<(Instant, String)>,
    pub(super) rtf: f64,
    pub(super) fps: f64,
}

impl<'w, 'm> App<'w, 'm>
where
    'm: 'w,
{
    pub(super) fn say(&mut self, text: String) {
        eprintln!("studio: {text}");
        self.messages.push((Instant::now(), text));
        if self.messages.len() > 20 {
            self.messages.remove(0);
        }
    }

    /// The main loop: input, simulation paced to real time, drawing; returns the summary.
    pub(super) fn run(&mut self) -> Result<String, RenderError> {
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
    pub(super) fn pixel_scale(&self) -> (f64, f64) {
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
}
