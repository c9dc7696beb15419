//! A simulated teleoperator: a person driving both arms' attractors with rate commands, as with
//! the paper's two 6-D mice (§V-D). The operator has an intent (per arm, a list of sub-goals:
//! reach a pose, or press the hand onto the object until they see it touch for a while) and
//! abilities ([`Ability`]): bounded translational and rotational rates, a gain (how hard they
//! push the mouse for a given error), a reaction delay (they act on what they saw `delay_s`
//! ago), input noise (a slowly varying error on the mouse, while their hand is on it), and
//! their attention: both arms at once, or one arm at a time (switching when the current arm's
//! sub-goal is reached or after a dwell).
//!
//! Like every teacher, the operator acts only on an [`Observation`]: the hands' poses, whether
//! they touch the object, the time. It never sees the attractors it moves (an input device
//! integrates its rates, on the execution floor) nor anything of a policy. With one arm at a
//! time both arms advance through the same sub-goal before the next one starts (a person does
//! the same step with each hand); with both, each arm moves to the sub-goal on its own and the
//! next one starts when both have reached it. Whether the box survives that is the physics'.

use std::collections::VecDeque;

use nalgebra::{UnitQuaternion, Vector3};

use super::observation::{HandView, Observation};
use crate::rng::Rng;

/// Which arms the operator moves at once.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Attention {
    /// Both mice at once.
    Both,
    /// One mouse at a time (the paper observed users doing this, §V-D).
    OneAtATime,
}

impl Attention {
    /// Its name in the CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Attention::Both => "both",
            Attention::OneAtATime => "one_at_a_time",
        }
    }
}

/// What a teleoperator can do.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ability {
    /// The largest translational rate they command, m/s (the mouse at full deflection).
    pub speed_m_s: f64,
    /// The largest rotational rate, rad/s.
    pub rate_rad_s: f64,
    /// How hard they push for an error they see: rate = gain × error, bounded, 1/s.
    pub gain_per_s: f64,
    /// Reaction delay: they act on what they saw this long ago, s.
    pub delay_s: f64,
    /// Input noise: standard deviation of a slowly varying error on each axis of the command,
    /// as a fraction of the rate bound (only while their hand is on that mouse).
    pub noise: f64,
    /// Correlation time of that noise, s.
    pub noise_tau_s: f64,
    /// Both arms at once, or one at a time.
    pub attention: Attention,
    /// One at a time: they switch arm after at most this long on one, s.
    pub dwell_s: f64,
    /// A sub-goal counts as reached when they see the hand within this distance of it, m.
    pub tolerance_m: f64,
    /// ... and within this angle of its orientation, rad.
    pub tolerance_rad: f64,
    /// A carried object counts as there when they see its centre within this of where they
    /// want it, m.
    pub object_tolerance_m: f64,
}

impl Default for Ability {
    /// A careful operator: 0.1 m/s, 0.4 rad/s, gain 3 /s, no delay or noise, both arms.
    fn default() -> Ability {
        Ability {
            speed_m_s: 0.1,
            rate_rad_s: 0.4,
            gain_per_s: 3.0,
            delay_s: 0.0,
            noise: 0.0,
            noise_tau_s: 0.3,
            attention: Attention::Both,
            dwell_s: 2.0,
            tolerance_m: 0.01,
            tolerance_rad: 0.1,
            object_tolerance_m: 0.03,
        }
    }
}

/// One step of the operator's intent for one arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SubGoal {
    /// Bring the hand to this pose (world, m).
    Reach {
        /// Position, m.
        pos: Vector3<f64>,
        /// Orientation.
        rot: UnitQuaternion<f64>,
    },
    /// Move the held object: both hands move the object's centre towards `object` (world,
    /// m) while they keep pressing along `axis` (unit, world: into the object) as deep as
    /// `press_m`; the hand keeps orientation `rot`. Reached when they see the object's centre
    /// within tolerance of `object`.
    Carry {
        /// Where the object's centre should go, m.
        object: Vector3<f64>,
        /// The hand's orientation.
        rot: UnitQuaternion<f64>,
        /// Unit press direction, world frame.
        axis: Vector3<f64>,
        /// How deep they keep pressing, m.
        press_m: f64,
    },
    /// Push the hand towards this pose (inside the object) until they have seen it touch the
    /// object for `hold_s`.
    Press {
        /// Position aimed at, m.
        pos: Vector3<f64>,
        /// Orientation.
        rot: UnitQuaternion<f64>,
        /// How long they want to see it touching, s.
        hold_s: f64,
    },
}

impl SubGoal {
    /// Where it aims: the hand's pose, or for [`SubGoal::Carry`] the object's centre and the
    /// hand's orientation.
    pub fn pose(&self) -> (Vector3<f64>, UnitQuaternion<f64>) {
        match *self {
            SubGoal::Reach { pos, rot } | SubGoal::Press { pos, rot, .. } => (pos, rot),
            SubGoal::Carry { object, rot, .. } => (object, rot),
        }
    }
}

/// A rate command for one arm: the mice's deflection.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rate {
    /// Translational rate, world frame, m/s.
    pub lin: Vector3<f64>,
    /// Rotational rate, world frame, rad/s.
    pub ang: Vector3<f64>,
}

/// What the operator saw at one instant (the two hands and their contacts).
#[derive(Debug, Clone, Copy)]
struct Seen {
    t_s: f64,
    hands: [HandView; 2],
    touching: [bool; 2],
    object: Option<Vector3<f64>>,
}

/// The simulated teleoperator of two arms.
#[derive(Debug, Clone)]
pub struct Operator {
    ability: Ability,
    plans: [Vec<SubGoal>; 2],
    /// The sub-goal both arms work on.
    phase: usize,
    /// Per arm: whether it has reached the current sub-goal.
    done: [bool; 2],
    /// One at a time: the arm on the mouse, and since when.
    active: usize,
    active_since_s: f64,
    /// Per arm: since when they have seen it touching the object.
    touch_since_s: [Option<f64>; 2],
    memory: VecDeque<Seen>,
    noise: [(Vector3<f64>, Vector3<f64>); 2],
    rng: Rng,
    last_t_s: Option<f64>,
}

impl Operator {
    /// An operator with `ability` and the intent `plans` (left, right: the same number of
    /// sub-goals), their noise drawn from `rng`.
    pub fn new(ability: Ability, plans: [Vec<SubGoal>; 2], rng: Rng) -> Operator {
        Operator {
            ability,
            plans,
            phase: 0,
            done: [false; 2],
            active: 0,
            active_since_s: 0.0,
            touch_since_s: [None; 2],
            memory: VecDeque::new(),
            noise: [(Vector3::zeros(), Vector3::zeros()); 2],
            rng,
            last_t_s: None,
        }
    }

    /// The operator's abilities.
    pub fn ability(&self) -> &Ability {
        &self.ability
    }

    /// The sub-goal both arms work on now (the plans' length once finished).
    pub fn phase(&self) -> usize {
        self.phase
    }

    /// Whether every sub-goal has been reached.
    pub fn finished(&self) -> bool {
        self.phase >= self.plans[0].len().min(self.plans[1].len())
    }

    /// What they see now, `delay_s` late: the latest remembered instant at least that old.
    fn seen(&mut self, obs: &Observation) -> Seen {
        let hand = |i: usize| obs.hands.get(i).copied().unwrap_or_default();
        let touch = |i: usize| obs.touching.get(i).copied().unwrap_or(false);
        self.memory.push_back(Seen {
            t_s: obs.t_s,
            hands: [hand(0), hand(1)],
            touching: [touch(0), touch(1)],
            object: obs.object.map(|o| o.pos),
        });
        let horizon = obs.t_s - self.ability.delay_s;
        while self.memory.len() > 1 && self.memory[1].t_s <= horizon + 1e-12 {
            self.memory.pop_front();
        }
        self.memory[0]
    }

    /// The rates the operator commands now, from what they see (left, right).
    pub fn rates(&mut self, obs: &Observation) -> [Rate; 2] {
        let dt = self.last_t_s.map_or(0.0, |t| (obs.t_s - t).max(0.0));
        self.last_t_s = Some(obs.t_s);
        let seen = self.seen(obs);
        if self.finished() {
            return [Rate::default(); 2];
        }
        // What they judge of the current sub-goal, on each arm.
        for i in 0..2 {
            let goal = self.plans[i][self.phase];
            self.touch_since_s[i] = match (seen.touching[i], self.touch_since_s[i]) {
                (true, Some(s)) => Some(s),
                (true, None) => Some(seen.t_s),
                (false, _) => None,
            };
            if !self.done[i] {
                self.done[i] = self.reached(&goal, &seen, i);
            }
        }
        if self.done == [true, true] {
            self.phase += 1;
            self.done = [false; 2];
            if self.finished() {
                return [Rate::default(); 2];
            }
        }
        let moving = match self.ability.attention {
            Attention::Both => [!self.done[0], !self.done[1]],
            Attention::OneAtATime => {
                let a = self.active;
                let dwelt = obs.t_s - self.active_since_s > self.ability.dwell_s;
                if (self.done[a] || dwelt) && !self.done[1 - a] {
                    self.active = 1 - a;
                    self.active_since_s = obs.t_s;
                }
                let mut m = [false; 2];
                m[self.active] = !self.done[self.active];
                m
            }
        };
        let mut out = [Rate::default(); 2];
        for (i, rate) in out.iter_mut().enumerate() {
            if !moving[i] {
                continue;
            }
            let goal = self.plans[i][self.phase];
            let (pos, rot) = goal.pose();
            let h = seen.hands[i];
            let a = self.ability;
            let error = match goal {
                SubGoal::Carry { axis, press_m, .. } => {
                    seen.object.map_or(Vector3::zeros(), |o| pos - o) + axis * press_m
                }
                _ => pos - h.pos,
            };
            let lin = bounded(error * a.gain_per_s, a.speed_m_s);
            let ang = bounded(
                (rot * h.rot.inverse()).scaled_axis() * a.gain_per_s,
                a.rate_rad_s,
            );
            let (nl, na) = self.noise_step(i, dt);
            // The mouse cannot deflect further than its stop, noise or not.
            *rate = Rate {
                lin: bounded(lin + nl, a.speed_m_s),
                ang: bounded(ang + na, a.rate_rad_s),
            };
        }
        out
    }

    /// Whether they see arm `i` at `goal`.
    fn reached(&self, goal: &SubGoal, seen: &Seen, i: usize) -> bool {
        let h = &seen.hands[i];
        match *goal {
            SubGoal::Reach { pos, rot } => {
                (pos - h.pos).norm() < self.ability.tolerance_m
                    && rot.angle_to(&h.rot) < self.ability.tolerance_rad
            }
            SubGoal::Carry { object, .. } => seen
                .object
                .is_some_and(|o| (object - o).norm() < self.ability.object_tolerance_m),
            SubGoal::Press { hold_s, .. } => {
                self.touch_since_s[i].is_some_and(|s| seen.t_s - s >= hold_s)
            }
        }
    }

    /// Advances arm `i`'s input noise by `dt` (an Ornstein–Uhlenbeck process per axis with the
    /// ability's standard deviation and correlation time) and returns it, m/s and rad/s.
    fn noise_step(&mut self, i: usize, dt: f64) -> (Vector3<f64>, Vector3<f64>) {
        let a = self.ability;
        if a.noise <= 0.0 {
            return (Vector3::zeros(), Vector3::zeros());
        }
        let decay = (-dt / a.noise_tau_s.max(1e-6)).exp();
        let kick = (1.0 - decay * decay).max(0.0).sqrt() * a.noise;
        let (l, r) = &mut self.noise[i];
        for k in 0..3 {
            l[k] = l[k] * decay + kick * a.speed_m_s * self.rng.normal();
            r[k] = r[k] * decay + kick * a.rate_rad_s * self.rng.normal();
        }
        (*l, *r)
    }
}

/// `v` shortened to at most `max` long.
pub fn bounded(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max && n > 0.0 {
        v * (max / n)
    } else {
        v
    }
}
