//! The simulated teacher: a human hand that grasps an end-effector and applies a bounded
//! spring–damper force (and a small torque that keeps the orientation it holds), following an
//! intended path with human-like minimum-jerk timing and a slight tremor.
//!
//! What the hand does is a script of [`Action`]s at given times; [`Teacher::wrench`] turns the
//! script and the arm's state into the wrench to apply at that instant.

use nalgebra::{UnitQuaternion, Vector3};

use crate::control::orientation_error;
use crate::rng::Rng;

/// How a person's hand holds an end-effector (the `teacher` section of a study's
/// configuration; the keys carry their units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandParams {
    /// Grip stiffness, N/m: a firm grasp (our choice).
    #[serde(rename = "hand_stiffness_n_per_m")]
    pub stiffness: f64,
    /// Grip damping, N·s/m (our choice).
    #[serde(rename = "hand_damping_ns_per_m")]
    pub damping: f64,
    /// The largest force a person applies comfortably when guiding a robot, N (about 50 N).
    #[serde(rename = "force_max_n")]
    pub force_max: f64,
    /// Rotational grip stiffness, Nm/rad.
    #[serde(rename = "hand_rot_stiffness_nm_per_rad")]
    pub rot_stiffness: f64,
    /// Rotational grip damping, Nm·s/rad.
    #[serde(rename = "hand_rot_damping_nms_per_rad")]
    pub rot_damping: f64,
    /// Bound on the torque the hand applies, Nm.
    #[serde(rename = "torque_max_nm")]
    pub torque_max: f64,
    /// Tremor amplitude per axis, m (physiological tremor is well under a millimetre at the
    /// hand).
    #[serde(rename = "tremor_m")]
    pub tremor_m: f64,
    /// Tremor frequency, Hz (physiological tremor is 8–12 Hz).
    #[serde(rename = "tremor_hz")]
    pub tremor_hz: f64,
    /// Speed along a demonstrated path, m/s.
    #[serde(rename = "speed_m_per_s")]
    pub speed: f64,
    /// Spread of the speed between trials: each trial's teacher moves at a factor drawn
    /// uniformly from [1 − spread, 1 + spread] (people are never equally fast twice; ±10 %,
    /// our choice).
    #[serde(rename = "speed_spread")]
    pub speed_spread: f64,
}

impl Default for HandParams {
    fn default() -> HandParams {
        HandParams {
            stiffness: 3000.0,
            damping: 100.0,
            force_max: 50.0,
            rot_stiffness: 20.0,
            rot_damping: 1.0,
            torque_max: 5.0,
            tremor_m: 0.0005,
            tremor_hz: 9.0,
            speed: 0.15,
            speed_spread: 0.1,
        }
    }
}

/// A point of an intended path, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Waypoint {
    /// Position, m.
    pub pos: Vector3<f64>,
    /// The orientation the hand holds there (None: keep the current one).
    pub rot: Option<UnitQuaternion<f64>>,
}

/// What the hand does during an action.
#[derive(Debug, Clone, PartialEq)]
pub enum ActionKind {
    /// Drag the end-effector along waypoints (the arm is in teaching mode meanwhile).
    Demonstrate {
        /// Where the hand goes, in order, from wherever it grasped.
        waypoints: Vec<Waypoint>,
    },
    /// Hold the end-effector where it is when the action starts.
    Hold,
    /// Push it by `offset` (world frame) relative to where the policy wants it, ramping in and
    /// out over `ramp_s` (forward or aside).
    Push {
        /// Displacement from the attractor at full strength, m.
        offset: Vector3<f64>,
        /// Duration of the ramp in and of the ramp out, s.
        ramp_s: f64,
    },
    /// Press with an extra constant force, N (world frame).
    Press {
        /// The force, N, world frame.
        force: Vector3<f64>,
    },
    /// Drag it to `to` along a minimum-jerk path over the action's first `travel_s`, then hold.
    DragTo {
        /// Destination, m.
        to: Vector3<f64>,
        /// Travel time at the nominal speed, s (divided by the trial's speed factor).
        travel_s: f64,
    },
    /// Press the gripper button: command this opening width, m (no force on the arm).
    Gripper {
        /// Commanded opening between the fingers, m.
        width: f64,
    },
    /// Reshape the motion relative to where the policy pulls it: keep the end-effector at
    /// least at height `floor_z` (world, m) until `floor_until_s` (session time), and press
    /// it by `press` (world, m, relative to the attractor) from `press_from_s` on; both ramp
    /// in and out over `ramp_s`.
    Reshape {
        /// Lowest height the hand allows, m.
        floor_z: f64,
        /// Session time at which the floor is released, s.
        floor_until_s: f64,
        /// Displacement from the attractor at full strength, m.
        press: Vector3<f64>,
        /// Session time at which the press starts, s.
        press_from_s: f64,
        /// Duration of each ramp in and out, s.
        ramp_s: f64,
    },
    /// Guide the end-effector along a timed path: (session time, s; world position, m),
    /// linearly interpolated and held at its ends, keeping the orientation it was grasped in.
    Guide {
        /// (session time, s; position, m), in increasing time.
        path: Vec<(f64, Vector3<f64>)>,
    },
}

/// The position on a timed path at time `t` (linear, clamped to the ends).
pub fn path_at(path: &[(f64, Vector3<f64>)], t: f64) -> Option<Vector3<f64>> {
    let first = path.first()?;
    let last = path.last()?;
    if t <= first.0 {
        return Some(first.1);
    }
    if t >= last.0 {
        return Some(last.1);
    }
    let k = path.partition_point(|p| p.0 <= t).saturating_sub(1);
    let (a, b) = (path[k], path[(k + 1).min(path.len() - 1)]);
    let u = if b.0 > a.0 {
        (t - a.0) / (b.0 - a.0)
    } else {
        0.0
    };
    Some(a.1 + (b.1 - a.1) * u)
}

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

/// The minimum-jerk profile s(u) = 10u³ − 15u⁴ + 6u⁵ on u ∈ [0, 1] (Flash & Hogan 1985).
pub fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// A waypoint path timed by minimum jerk on every segment at the hand's speed.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedPath {
    points: Vec<Waypoint>,
    /// Cumulative arrival time at each waypoint, s.
    arrival: Vec<f64>,
}

impl TimedPath {
    /// Segment durations are distance / speed, with at least `min_segment_s`.
    pub fn new(points: Vec<Waypoint>, speed: f64, min_segment_s: f64) -> TimedPath {
        let mut arrival = vec![0.0];
        for w in points.windows(2) {
            // A minimum-jerk segment peaks at 1.875× its mean speed; keep the mean at `speed`.
            let d = (w[1].pos - w[0].pos).norm();
            let t = (d / speed.max(1e-6)).max(min_segment_s);
            arrival.push(arrival.last().copied().unwrap_or(0.0) + t);
        }
        TimedPath { points, arrival }
    }

    /// Arrival time at the last waypoint, s.
    pub fn duration(&self) -> f64 {
        self.arrival.last().copied().unwrap_or(0.0)
    }

    /// The hand's target at time `t` since the path started.
    pub fn at(&self, t: f64) -> Waypoint {
        let n = self.points.len();
        if n == 0 {
            return Waypoint {
                pos: Vector3::zeros(),
                rot: None,
            };
        }
        if t >= self.duration() || n == 1 {
            return self.points[n - 1];
        }
        let k = self
            .arrival
            .partition_point(|&a| a <= t)
            .saturating_sub(1)
            .min(n - 2);
        let (a, b) = (self.points[k], self.points[k + 1]);
        let span = (self.arrival[k + 1] - self.arrival[k]).max(1e-9);
        let s = min_jerk((t - self.arrival[k]) / span);
        let rot = match (a.rot, b.rot) {
            (Some(ra), Some(rb)) => Some(ra.slerp(&rb, s)),
            (r, None) | (None, r) => r,
        };
        Waypoint {
            pos: a.pos + (b.pos - a.pos) * s,
            rot,
        }
    }
}

/// The state of an arm that the hand reacts to.
#[derive(Debug, Clone, Copy)]
pub struct Grasped {
    /// End-effector position, m.
    pub pos: Vector3<f64>,
    /// End-effector orientation (w, x, y, z).
    pub rot: UnitQuaternion<f64>,
    /// Linear velocity, m/s.
    pub vel: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub omega: Vector3<f64>,
    /// Where the policy currently pulls it (for pushes relative to the path).
    pub goal: Vector3<f64>,
}

/// Where the hand took hold for an action, and the path it follows from there.
type Grasp = (Vector3<f64>, UnitQuaternion<f64>, Option<TimedPath>);

/// The teacher: a hand, a script, and the per-trial variation drawn from a seed.
#[derive(Debug, Clone)]
pub struct Teacher {
    /// How the hand holds.
    pub hand: HandParams,
    /// What the hand does; overlapping actions on one arm add. Extend it with
    /// [`Teacher::push`], which keeps the per-action grasp state the same length.
    pub script: Vec<Action>,
    /// Speed factor of this trial (people are never equally fast twice).
    pub speed_factor: f64,
    tremor_phase: [f64; 3],
    /// Per action: where the hand grasped, and the path it follows (set at the action's start).
    grasp: Vec<Option<Grasp>>,
}

impl Teacher {
    /// A teacher for `script`, with speed ±10 % and tremor phase drawn from `rng`.
    pub fn new(hand: HandParams, script: Vec<Action>, rng: &mut Rng) -> Teacher {
        let s = hand.speed_spread;
        let speed_factor = rng.uniform_in(1.0 - s, 1.0 + s);
        let tremor_phase = [0.0; 3].map(|_: f64| rng.uniform_in(0.0, std::f64::consts::TAU));
        let grasp = vec![None; script.len()];
        Teacher {
            hand,
            script,
            speed_factor,
            tremor_phase,
            grasp,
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
        }
    }

    /// Adds an action to the script.
    pub fn push(&mut self, action: Action) {
        self.script.push(action);
        self.grasp.push(None);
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
                && matches!(a.kind, ActionKind::Demonstrate { .. })
        })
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

    /// Whether any action touches arm `arm` at time `t`.
    pub fn touching(&self, arm: usize, t: f64) -> bool {
        self.script.iter().any(|a| {
            a.arm == arm
                && t >= a.start_s
                && t < a.end_s
                && !matches!(a.kind, ActionKind::Gripper { .. })
        })
    }

    /// The end time of the script, s.
    pub fn end(&self) -> f64 {
        self.script.iter().map(|a| a.end_s).fold(0.0, f64::max)
    }

    fn tremor(&self, t: f64) -> Vector3<f64> {
        let w = std::f64::consts::TAU * self.hand.tremor_hz;
        Vector3::from_fn(|k, _| self.hand.tremor_m * (w * t + self.tremor_phase[k]).sin())
    }

    /// The force (N) and torque (Nm) the hand applies on arm `arm` at time `t`, world frame.
    pub fn wrench(&mut self, arm: usize, t: f64, s: &Grasped) -> (Vector3<f64>, Vector3<f64>) {
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        for i in 0..self.script.len() {
            let a = &self.script[i];
            if a.arm != arm || t < a.start_s || t >= a.end_s {
                continue;
            }
            let local = t - a.start_s;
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
                    ActionKind::DragTo { to, travel_s } => Some(TimedPath::new(
                        vec![
                            Waypoint {
                                pos: s.pos,
                                rot: Some(s.rot),
                            },
                            Waypoint {
                                pos: *to,
                                rot: Some(s.rot),
                            },
                        ],
                        1e6,
                        *travel_s / self.speed_factor,
                    )),
                    _ => None,
                };
                self.grasp[i] = Some((s.pos, s.rot, path));
            }
            let (grab_pos, grab_rot, path) = self.grasp[i].as_ref().expect("set above");
            let (target, target_rot) = match &a.kind {
                ActionKind::Demonstrate { .. } | ActionKind::DragTo { .. } => {
                    let w = path.as_ref().expect("paths are set for these").at(local);
                    (w.pos, w.rot.unwrap_or(*grab_rot))
                }
                ActionKind::Hold => (*grab_pos, *grab_rot),
                ActionKind::Reshape {
                    floor_z,
                    floor_until_s,
                    press,
                    press_from_s,
                    ramp_s,
                } => {
                    let r = ramp_s.max(1e-9);
                    let ramp =
                        |from: f64, to: f64| min_jerk((t - from) / r).min(min_jerk((to - t) / r));
                    let mut target = s.goal + press * ramp(*press_from_s, a.end_s);
                    let lift = (floor_z - target.z).max(0.0);
                    target.z += lift * ramp(a.start_s, *floor_until_s);
                    (target, s.rot)
                }
                ActionKind::Guide { path } => (path_at(path, t).unwrap_or(*grab_pos), *grab_rot),
                ActionKind::Push { offset, ramp_s } => {
                    let r = *ramp_s;
                    let up = min_jerk(local / r.max(1e-9));
                    let down = min_jerk((a.end_s - t) / r.max(1e-9));
                    (s.goal + offset * up.min(down), s.rot)
                }
                ActionKind::Press { force: f } => {
                    force += f;
                    continue;
                }
                ActionKind::Gripper { .. } => continue,
            };
            let spring =
                (target + self.tremor(t) - s.pos) * self.hand.stiffness - s.vel * self.hand.damping;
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
mod tests {
    use super::*;

    #[test]
    fn min_jerk_starts_and_ends_at_rest() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-12);
        let h = 1e-6;
        assert!((min_jerk(h) - min_jerk(0.0)) / h < 1e-6);
        assert!((min_jerk(1.0) - min_jerk(1.0 - h)) / h < 1e-6);
    }

    #[test]
    fn hand_force_is_bounded_by_what_a_person_applies() {
        let mut rng = Rng::for_unit(0, "t", 0);
        let script = vec![Action {
            arm: 0,
            start_s: 0.0,
            end_s: 10.0,
            kind: ActionKind::DragTo {
                to: Vector3::new(1.0, 0.0, 0.0),
                travel_s: 0.1,
            },
        }];
        let mut t = Teacher::new(HandParams::default(), script, &mut rng);
        let s = Grasped {
            pos: Vector3::zeros(),
            rot: UnitQuaternion::identity(),
            vel: Vector3::zeros(),
            omega: Vector3::zeros(),
            goal: Vector3::zeros(),
        };
        let _ = t.wrench(0, 0.0, &s);
        let (f, _) = t.wrench(0, 5.0, &s);
        assert!((f.norm() - 50.0).abs() < 1e-9);
        assert!(f.x > 49.9);
        assert_eq!(t.wrench(1, 5.0, &s).0, Vector3::zeros());
    }
}
