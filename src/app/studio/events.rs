//! What the person's input does in the studio: mouse gestures (select, pull or turn a hand,
//! move the camera), keys (modes, recording, saving, coupling, grippers, teleoperation's
//! selection) and files dropped on the window.

use std::path::PathBuf;

use super::app::App;
use super::input::{Button, Drag, Gesture, Mods};
use super::sim::Mode;
use crate::mujoco::render::{MouseMove, RenderError, Selection};
use crate::mujoco::window::{Action, Key, Modifiers, MouseButton, WindowEvent};
use crate::mujoco::ObjKind;
use crate::policy::Recording;
use crate::robot::Side;

impl<'w, 'm> App<'w, 'm>
where
    'm: 'w,
{
    pub(super) fn handle(&mut self, t: f64, event: WindowEvent) -> Result<(), RenderError> {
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
