//! The simulated teacher, fourth floor: a person's hand that grasps an end-effector and applies
//! a bounded spring–damper force (and a small torque that keeps the orientation it holds),
//! following an intended path with human-like minimum-jerk timing and a slight tremor.
//!
//! The teacher knows only what a person would: every decision it makes and every force it
//! applies is computed from an [`Observation`] (the hands and the object as seen, contacts,
//! the force its own hand exerts, the time) and from its own intent (its script: where it
//! wants the hand to go). It never sees the policy's goal, time belief, σ or β, nor a
//! recording of a run: nothing else is passed to it.

pub mod corrections;
pub mod guide;
mod hand;
pub mod judge;
mod observation;
pub mod operator;
mod pace;
mod path;
pub mod perception;
pub mod person;
pub mod press;
pub mod sync;

pub use corrections::{Correction, HoldEarlyArm, HoldUntilPlaced, KeepAbove};
pub use guide::AlignWithObject;
pub use hand::HandParams;
pub use judge::{failure_names, Criteria, Failure, TaskJudge, Verdict};
pub use observation::{HandView, ObjectView, Observation, Reflex};
pub use path::{min_jerk, TimedPath, Waypoint};
pub use perception::Perception;
pub use person::Person;
pub use press::PressInward;
pub use sync::KeepInStep;

use nalgebra::{UnitQuaternion, Vector3};

use crate::control::orientation_error;
use crate::rng::Rng;

/// What the hand does during an action.
#[derive(Debug, Clone, PartialEq)]
pub enum ActionKind {
    /// Drag the end-effector along waypoints (the arm is in teaching mode meanwhile).
    Demonstrate {
        /// Where the hand goes, in order, from wherever it grasped.
        waypoints: Vec<Waypoint>,
    },
    /// Hold the end-effector where it is when the action starts (until the action ends or the
    /// teacher lets go, [`Teacher::release`]).
    Hold,
    /// Press it with a force, world frame, N, that ramps in and out over `ramp_s` (a push
    /// aside, or a squeeze of the plates onto an object): the hand moves along with the arm.
    Press {
        /// The force at full strength, N.
        force: Vector3<f64>,
        /// Duration of the ramp in and of the ramp out, s.
        ramp_s: f64,
    },
    /// Keep the end-effector at least at height `z`, m (world): the hand lifts it when it is
    /// lower and lets it be otherwise; ramps in and out over `ramp_s`.
    KeepAbove {
        /// The lowest height the hand allows, m.
        z: f64,
        /// Duration of the ramps, s.
        ramp_s: f64,
    },
    /// Pull the end-effector onto the plane `axis · p = value` (world, m): a spring along the
    /// unit `axis` only, both ways, that lets the arm move freely across it; ramps in and out
    /// over `ramp_s` (a person steering both plates sideways onto an object they see).
    Align {
        /// Unit normal of the plane, world frame.
        axis: Vector3<f64>,
        /// The plane's offset along `axis`, m.
        value: f64,
        /// Duration of the ramps, s.
        ramp_s: f64,
    },
    /// Drag it through `via` to `to` along a minimum-jerk path over the action's first
    /// `travel_s`, then hold.
    DragTo {
        /// Destination, m.
        to: Vector3<f64>,
        /// Points the drag passes on the way, in order, m (the time spread over the segments
        /// by their lengths).
        via: Vec<Vector3<f64>>,
        /// Travel time at the nominal speed, s (divided by the trial's speed factor).
        travel_s: f64,
    },
    /// Hold the end-effector at a pose the person's own hand moves ([`Teacher::guide`] sets
    /// it, e.g. every step of a closed-loop demonstration): the same spring–damper as a
    /// demonstration's, towards wherever the hand is now; the arm is in teaching mode.
    Guide {
        /// Where the hand is, m.
        pos: Vector3<f64>,
        /// Its orientation.
        rot: UnitQuaternion<f64>,
    },
    /// Squeeze: push along the unit `axis` (world) with `force` N, ramped in and out over
    /// `ramp_s`, while the hand gives along that axis (the springs of the other actions on the
    /// arm act across it only, fully once the ramp is in): a person pressing a plate onto an
    /// object feels the force they squeeze with and holds it, wherever the plate ends.
    Squeeze {
        /// Unit direction of the push, world frame.
        axis: Vector3<f64>,
        /// The force at full strength, N.
        force: f64,
        /// Duration of the ramps, s.
        ramp_s: f64,
    },
    /// Press the gripper button: command this opening width, m (no force on the arm).
    Gripper {
        /// Commanded opening between the fingers, m.
        width: f64,
    },
}

/// How far ahead along its path a person looks for the way it goes on, s (the direction of
/// the resistance the pace answers to; our choice, a tenth of a second).
const PACE_LOOKAHEAD_S: f64 = 0.1;

/// The end time of an action that lasts until the teacher lets go ([`Teacher::release`]), s.
pub const UNTIL_RELEASED: f64 = 1e9;

/// One scripted action on one arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Action {
    /// Index of the arm in the session.
    pub arm: usize,
    /// Start, s of session time.
    pub start_s: f64,
    /// End (exclusive), s of session time.
    pub end_s: f64,
    /// What the hand does meanwhile.
    pub kind: ActionKind,
}

/// Where the hand took hold for an action, and the path it follows from there.
type Grasp = (Vector3<f64>, UnitQuaternion<f64>, Option<TimedPath>);

/// The teacher: a hand, a script, and the per-trial variation drawn from a seed.
#[derive(Debug, Clone)]
pub struct Teacher {
    /// How the hand holds.
    pub hand: HandParams,
    /// What the hand does; overlapping actions on one arm add.
    script: Vec<Action>,
    /// Speed factor of this trial (people are never equally fast twice).
    pub speed_factor: f64,
    tremor_phase: [f64; 3],
    /// Per action: where the hand grasped, and the path it follows (set at the action's start).
    grasp: Vec<Option<Grasp>>,
    /// Per action: how far its path has fallen behind its plan, s (the person slowed down).
    behind_s: Vec<f64>,
    /// The person whose hand this is, if the study has one: their eyes for the corrections
    /// ([`Teacher::take_eyes`]) and their pace ([`Person::pace`]); None: the hand keeps its
    /// plan's pace and the corrections see the scene as it is.
    person: Option<Person>,
    eyes: Option<Perception>,
    /// The pace's clock: the last step's time, and the largest force a path needed on any arm
    /// in the current step and in the last one, N.
    pace_t: Option<f64>,
    path_force_n: [f64; 2],
    /// Per arm: where the plate stood along a squeeze it let go of, from its path, m (kept
    /// for the rest of the demonstration).
    squeezed_off: Vec<Option<Vector3<f64>>>,
}

impl Teacher {
    /// A teacher for `script`, with speed within the hand's spread and tremor phase drawn
    /// from `rng`.
    pub fn new(hand: HandParams, script: Vec<Action>, rng: &mut Rng) -> Teacher {
        let s = hand.speed_spread;
        let speed_factor = rng.uniform_in(1.0 - s, 1.0 + s);
        let tremor_phase = [0.0; 3].map(|_: f64| rng.uniform_in(0.0, std::f64::consts::TAU));
        let grasp = vec![None; script.len()];
        let behind_s = vec![0.0; script.len()];
        Teacher {
            hand,
            script,
            speed_factor,
            tremor_phase,
            grasp,
            behind_s,
            person: None,
            eyes: None,
            pace_t: None,
            path_force_n: [0.0; 2],
            squeezed_off: Vec::new(),
        }
    }

    /// A teacher that does nothing.
    pub fn idle() -> Teacher {
        Teacher {
            hand: HandParams::default(),
            script: Vec::new(),
            speed_factor: 1.0,
            tremor_phase: [0.0; 3],
            grasp: Vec::new(),
            behind_s: Vec::new(),
            person: None,
            eyes: None,
            pace_t: None,
            path_force_n: [0.0; 2],
            squeezed_off: Vec::new(),
        }
    }

    /// Adds an action to the script.
    pub fn push(&mut self, action: Action) {
        self.script.push(action);
        self.grasp.push(None);
        self.behind_s.push(0.0);
    }

    /// The script so far.
    pub fn script(&self) -> &[Action] {
        &self.script
    }

    /// Lets go of arm `arm` at time `t`: every action of the hand on it that is under way
    /// ends now (the gripper button keeps its command).
    pub fn release(&mut self, arm: usize, t: f64) {
        self.release_over(arm, t, 0.0);
    }

    /// Lets go of arm `arm` over `ramp_s` from time `t`: every action of the hand on it that
    /// is under way ends then (a press or a lift ramps out over that time).
    pub fn release_over(&mut self, arm: usize, t: f64, ramp_s: f64) {
        for a in &mut self.script {
            if a.arm == arm
                && a.start_s <= t
                && t < a.end_s
                && !matches!(a.kind, ActionKind::Gripper { .. })
            {
                a.end_s = a.end_s.min(t + ramp_s);
            }
        }
    }

    /// Whether any action other than the gripper button holds arm `arm` at time `t`.
    pub fn touching(&self, arm: usize, t: f64) -> bool {
        self.script.iter().any(|a| {
            a.arm == arm
                && t >= a.start_s
                && t < a.end_s
                && !matches!(a.kind, ActionKind::Gripper { .. })
        })
    }

    /// How long this teacher takes to drag an end-effector from `from` along `waypoints`.
    pub fn demonstration_time(&self, from: Vector3<f64>, waypoints: &[Waypoint]) -> f64 {
        let mut pts = vec![Waypoint {
            pos: from,
            rot: None,
        }];
        pts.extend(waypoints.iter().copied());
        TimedPath::new(pts, self.hand.speed * self.speed_factor, 0.3).duration()
    }

    /// Whether arm `arm` is being demonstrated (teaching mode) at time `t`.
    pub fn demonstrating(&self, arm: usize, t: f64) -> bool {
        self.script.iter().any(|a| {
            a.arm == arm
                && t >= a.start_s
                && t < a.end_s
                && matches!(
                    a.kind,
                    ActionKind::Demonstrate { .. } | ActionKind::Guide { .. }
                )
        })
    }

    /// Moves the hand of every [`ActionKind::Guide`] under way on arm `arm` at time `t` to
    /// `pos`, `rot` (world).
    pub fn guide(&mut self, arm: usize, t: f64, pos: Vector3<f64>, rot: UnitQuaternion<f64>) {
        for a in &mut self.script {
            if a.arm == arm && a.start_s <= t && t < a.end_s {
                if let ActionKind::Guide { pos: p, rot: r } = &mut a.kind {
                    (*p, *r) = (pos, rot);
                }
            }
        }
    }

    /// The gripper width the teacher commands on arm `arm` at time `t`, if any (the last
    /// gripper action that has started holds until its end).
    pub fn gripper(&self, arm: usize, t: f64) -> Option<f64> {
        self.script
            .iter()
            .filter(|a| a.arm == arm && t >= a.start_s && t < a.end_s)
            .filter_map(|a| match a.kind {
                ActionKind::Gripper { width } => Some((a.start_s, width)),
                _ => None,
            })
            .fold(None, |best: Option<(f64, f64)>, (s, w)| match best {
                Some((bs, _)) if bs > s => best,
                _ => Some((s, w)),
            })
            .map(|(_, w)| w)
    }

    /// The end time of the script, s.
    pub fn end(&self) -> f64 {
        self.script.iter().map(|a| a.end_s).fold(0.0, f64::max)
    }

    fn tremor(&self, t: f64) -> Vector3<f64> {
        let w = std::f64::consts::TAU * self.hand.tremor_hz;
        Vector3::from_fn(|k, _| self.hand.tremor_m * (w * t + self.tremor_phase[k]).sin())
    }

    /// The force (N) and torque (Nm) the hand applies on arm `arm` now, world frame, from what
    /// the person sees of that hand.
    pub fn wrench(&mut self, arm: usize, obs: &Observation) -> (Vector3<f64>, Vector3<f64>) {
        let t = obs.t_s;
        self.keep_pace(t);
        let s = obs.hands[arm];
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        // The axis along which the hand gives, if it squeezes, and how much (it gives as the
        // squeeze ramps in, and stiffens again as it ramps out).
        let gives = self.script.iter().find_map(|a| match a.kind {
            ActionKind::Squeeze { axis, ramp_s, .. }
                if a.arm == arm && t >= a.start_s && t < a.end_s =>
            {
                let r = ramp_s.max(1e-9);
                let (w_in, w_out) = (min_jerk((t - a.start_s) / r), min_jerk((a.end_s - t) / r));
                Some((axis, w_in.min(w_out), w_out < w_in))
            }
            _ => None,
        });
        if self.squeezed_off.len() <= arm {
            self.squeezed_off.resize(arm + 1, None);
        }
        if matches!(gives, Some((_, _, false))) {
            // A new squeeze: nothing latched yet.
            self.squeezed_off[arm] = None;
        }
        for i in 0..self.script.len() {
            let a = &self.script[i];
            if a.arm != arm || t < a.start_s || t >= a.end_s {
                continue;
            }
            let local = t - a.start_s - self.behind_s[i];
            if self.grasp[i].is_none() {
                let path = match &a.kind {
                    ActionKind::Demonstrate { waypoints } => {
                        let mut pts = vec![Waypoint {
                            pos: s.pos,
                            rot: Some(s.rot),
                        }];
                        pts.extend(waypoints.iter().copied());
                        Some(TimedPath::new(
                            pts,
                            self.hand.speed * self.speed_factor,
                            0.3,
                        ))
                    }
                    ActionKind::DragTo { to, via, travel_s } => {
                        let pts: Vec<Waypoint> = std::iter::once(s.pos)
                            .chain(via.iter().copied())
                            .chain(std::iter::once(*to))
                            .map(|pos| Waypoint {
                                pos,
                                rot: Some(s.rot),
                            })
                            .collect();
                        let length: f64 =
                            pts.windows(2).map(|w| (w[1].pos - w[0].pos).norm()).sum();
                        let travel = *travel_s / self.speed_factor;
                        Some(if via.is_empty() || length <= 1e-9 {
                            TimedPath::new(pts, 1e6, travel)
                        } else {
                            TimedPath::new(pts, length / travel, 0.0)
                        })
                    }
                    _ => None,
                };
                self.grasp[i] = Some((s.pos, s.rot, path));
            }
            let (grab_pos, grab_rot, path) = self.grasp[i].as_ref().expect("set above");
            let ramp = |ramp_s: f64| {
                let r = ramp_s.max(1e-9);
                min_jerk(local / r).min(min_jerk((a.end_s - t) / r))
            };
            let (target, target_rot) = match &a.kind {
                ActionKind::Demonstrate { .. } | ActionKind::DragTo { .. } => {
                    let w = path.as_ref().expect("paths are set for these").at(local);
                    // Letting go of a squeeze, a person's hand goes on from where the plate
                    // stands along the squeeze (where it gave), not from where its path had
                    // it (the hand of earlier versions, without a person, springs back).
                    let person = self.person.is_some();
                    if let (true, Some((ax, _, true)), None) =
                        (person, gives, self.squeezed_off[arm])
                    {
                        self.squeezed_off[arm] = Some(ax * ax.dot(&(s.pos - w.pos)));
                    }
                    let off = self.squeezed_off[arm].unwrap_or_default();
                    (w.pos + off, w.rot.unwrap_or(*grab_rot))
                }
                ActionKind::Hold => (*grab_pos, *grab_rot),
                ActionKind::Guide { pos, rot } => (*pos, *rot),
                ActionKind::KeepAbove { z, ramp_s } => {
                    // Lift only: the spring acts on the height, when the hand is below z.
                    let below = z - s.pos.z;
                    if below > 0.0 {
                        force += Vector3::new(
                            0.0,
                            0.0,
                            (below * self.hand.stiffness - s.vel.z * self.hand.damping)
                                * ramp(*ramp_s),
                        );
                    }
                    continue;
                }
                ActionKind::Align {
                    axis,
                    value,
                    ramp_s,
                } => {
                    let off = value - axis.dot(&s.pos);
                    let v = axis.dot(&s.vel);
                    force +=
                        axis * (off * self.hand.stiffness - v * self.hand.damping) * ramp(*ramp_s);
                    continue;
                }
                ActionKind::Press { force: f, ramp_s } => {
                    force += f * ramp(*ramp_s);
                    continue;
                }
                ActionKind::Squeeze {
                    axis,
                    force: f,
                    ramp_s,
                } => {
                    force += axis * *f * ramp(*ramp_s);
                    continue;
                }
                ActionKind::Gripper { .. } => continue,
            };
            let mut spring =
                (target + self.tremor(t) - s.pos) * self.hand.stiffness - s.vel * self.hand.damping;
            if let Some((ax, w, _)) = gives {
                spring -= ax * ax.dot(&spring) * w;
            }
            if let Some(path) = path {
                // What the arm resists them with: the spring's pull along the way the path
                // goes on (a squeeze or a push across it is theirs, not resistance). It is
                // what the pace answers to.
                let ahead = path.at(local + PACE_LOOKAHEAD_S).pos - path.at(local).pos;
                if let Some(way) = ahead.try_normalize(1e-9) {
                    let resisted = spring.dot(&way).clamp(0.0, self.hand.force_max);
                    self.path_force_n[1] = self.path_force_n[1].max(resisted);
                }
            }
            force += spring;
            torque += orientation_error(&target_rot, &s.rot) * self.hand.rot_stiffness
                - s.omega * self.hand.rot_damping;
        }
        let clamp = |v: Vector3<f64>, m: f64| if v.norm() > m { v * (m / v.norm()) } else { v };
        (
            clamp(force, self.hand.force_max),
            clamp(torque, self.hand.torque_max),
        )
    }
}

#[cfg(test)]
mod tests;
