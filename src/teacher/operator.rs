//! A person working through a bimanual task with both hands on an input: their intent (per
//! arm, a list of [`SubGoal`]s: reach a pose, press the hand onto the object until they see it
//! touch for a while, carry the object) executed as aimed movements, whatever the input is.
//! The input is the interface's (on the execution floor): two rate-controlled 6-D mice, whose
//! deflection moves each arm's attractor, or the person's two hands on the plates, whose
//! motion drags the arms in teaching mode. [`Operator`] gives, at every step, the velocity the
//! person imparts to each input; the interface integrates it within its own limits.
//!
//! How the person moves is the [`Person`]'s, the same for every interface: each movement is
//! aimed from what they saw [`Person::reaction_s`] ago at the current step, lasts Fitts' time
//! for its distance and tolerance (and no less than the input's speed limit needs, at the
//! minimum-jerk peak speed 1.875 D/T, Flash & Hogan 1985), follows a minimum-jerk velocity
//! profile, and ends off target by their scatter; once they see the hand come to rest (or
//! after a short look) they aim a correction, as in the iterative-corrections account of
//! Fitts' law (Crossman & Goodeve 1963/1983; Meyer et al. 1988). Before each new step they
//! choose what to move (Hick–Hyman). With [`Attention::OneAtATime`] one hand moves while the
//! other keeps its input still, switching when the moving one's step is done or after a
//! dwell; with [`Attention::Both`] both move, and the next step starts when both are done.
//!
//! What the interface lets them feel matters once: with force feedback ([`Feel::Forces`]) a
//! person attending to one hand notices, through the other hand, a change of its force larger
//! than their just-noticeable difference, and moves that hand too (the box dragged by one
//! plate pulls on the other). Without it ([`Feel::Nothing`], the mice) nothing tells them.
//!
//! Like every teacher, the operator acts only on an [`Observation`]: hands, object, contacts,
//! the felt force, the time. It never sees the attractors or anything of a policy.

use std::collections::VecDeque;

use nalgebra::{UnitQuaternion, Vector3};

use super::observation::{HandView, Observation};
pub use super::person::{Attention, Person};
use crate::rng::Rng;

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
    /// Move the held object: each hand moves by what the object's centre still has to go to
    /// `object` (world, m), pushing `press_m` along `axis` (unit, world: into the object) on
    /// top, keeping orientation `rot`. Reached when they see the centre within tolerance.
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

/// The velocity a person imparts to one arm's input, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Rate {
    /// Translational, m/s.
    pub lin: Vector3<f64>,
    /// Rotational, rad/s.
    pub ang: Vector3<f64>,
}

/// What the interface lets the person feel of the arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feel {
    /// No force feedback (the 6-D mice).
    Nothing,
    /// Their hands feel the force they exert on the arms (kinesthetic teaching).
    Forces,
}

/// The input's speed limits as the person knows them: they never aim a movement faster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLimits {
    /// m/s.
    pub lin_m_s: f64,
    /// rad/s.
    pub ang_rad_s: f64,
}

/// They look again after a movement once they see the hand (or carried object) slower than
/// this, m/s (our choice: 2 cm/s looks still).
pub const STILL_M_S: f64 = 0.02;
/// ... or after this long a look, s (our choice).
pub const LOOK_MAX_S: f64 = 1.0;
/// A felt force's change is compared with at least this force, N (our choice: the JND of a
/// nearly unloaded hand is not a fraction of zero).
pub const FELT_FLOOR_N: f64 = 5.0;
/// Shortest movement, s.
const MIN_MOVE_S: f64 = 0.1;

/// What the operator saw at one instant.
#[derive(Debug, Clone, Copy)]
struct Seen {
    t_s: f64,
    hands: [HandView; 2],
    touching: [bool; 2],
    object: Option<(Vector3<f64>, Vector3<f64>)>,
    felt: [Vector3<f64>; 2],
}

/// One aimed movement of one input: a displacement over a duration, minimum jerk.
#[derive(Debug, Clone, Copy)]
struct Move {
    start_s: f64,
    duration_s: f64,
    lin: Vector3<f64>,
    ang: Vector3<f64>,
}

/// The simulated person at two inputs.
#[derive(Debug, Clone)]
pub struct Operator {
    person: Person,
    plans: [Vec<SubGoal>; 2],
    feel: Feel,
    limits: SpeedLimits,
    phase: usize,
    done: [bool; 2],
    active: usize,
    active_since_s: f64,
    touch_since_s: [Option<f64>; 2],
    /// Per arm: the force felt when it was left alone in this step, and whether a change of
    /// it has been noticed.
    felt_ref: [Option<Vector3<f64>>; 2],
    noticed: [bool; 2],
    moves: [Option<Move>; 2],
    /// Per arm: when it last stopped moving, and when it may next move (after a choice).
    idle_since_s: [f64; 2],
    ready_at_s: [f64; 2],
    memory: VecDeque<Seen>,
    rng: Rng,
    planned: usize,
    finished_at_s: Option<f64>,
    /// The time of the last call, s (the pace's step).
    last_t_s: Option<f64>,
}

impl Operator {
    /// `person` with the intent `plans` (left, right: as many steps each) on an input with
    /// `limits`, feeling `feel`; their scatter drawn from `rng`.
    pub fn new(
        person: Person,
        plans: [Vec<SubGoal>; 2],
        (feel, limits): (Feel, SpeedLimits),
        rng: Rng,
    ) -> Operator {
        let hands = match person.attention {
            Attention::Both => 2,
            Attention::OneAtATime => 1,
        };
        let first = person.choice_time(hands);
        Operator {
            person,
            plans,
            feel,
            limits,
            phase: 0,
            done: [false; 2],
            active: 0,
            active_since_s: 0.0,
            touch_since_s: [None; 2],
            felt_ref: [None; 2],
            noticed: [false; 2],
            moves: [None; 2],
            idle_since_s: [0.0; 2],
            ready_at_s: [first; 2],
            memory: VecDeque::new(),
            rng,
            planned: 0,
            finished_at_s: None,
            last_t_s: None,
        }
    }

    /// The person (as practised at this attempt).
    pub fn person(&self) -> &Person {
        &self.person
    }

    /// The step both arms work on now (the plans' length once finished).
    pub fn phase(&self) -> usize {
        self.phase
    }

    /// Whether they have seen every step done.
    pub fn finished(&self) -> bool {
        self.phase >= self.plans[0].len().min(self.plans[1].len())
    }

    /// When they saw the last step done, s of session time.
    pub fn finished_at_s(&self) -> Option<f64> {
        self.finished_at_s
    }

    /// How many aimed movements they made (the first of each step and its corrections).
    pub fn movements(&self) -> usize {
        self.planned
    }

    /// What they see now, `reaction_s` late: the latest remembered instant at least that old.
    fn seen(&mut self, obs: &Observation) -> Seen {
        let hand = |i: usize| obs.hands.get(i).copied().unwrap_or_default();
        let touch = |i: usize| obs.touching.get(i).copied().unwrap_or(false);
        let felt = |i: usize| obs.felt.get(i).copied().unwrap_or_default();
        self.memory.push_back(Seen {
            t_s: obs.t_s,
            hands: [hand(0), hand(1)],
            touching: [touch(0), touch(1)],
            object: obs.object.map(|o| (o.pos, o.vel)),
            felt: [felt(0), felt(1)],
        });
        let horizon = obs.t_s - self.person.reaction_s;
        while self.memory.len() > 1 && self.memory[1].t_s <= horizon + 1e-12 {
            self.memory.pop_front();
        }
        self.memory[0]
    }

    /// The velocities the person imparts to the inputs now (left, right), from what they see.
    pub fn rates(&mut self, obs: &Observation) -> [Rate; 2] {
        let t = obs.t_s;
        let dt = self.last_t_s.map_or(0.0, |l| (t - l).max(0.0));
        self.last_t_s = Some(t);
        let seen = self.seen(obs);
        if self.finished() {
            return [Rate::default(); 2];
        }
        for i in 0..2 {
            let goal = self.plans[i][self.phase];
            self.touch_since_s[i] = match (seen.touching[i], self.touch_since_s[i]) {
                (true, Some(s)) => Some(s),
                (true, None) => Some(seen.t_s),
                (false, _) => None,
            };
            if !self.done[i] && self.reached(&goal, &seen, i) {
                self.done[i] = true;
                self.stop(i, t);
            }
        }
        if self.done == [true, true] {
            self.next_step(t);
            if self.finished() {
                self.finished_at_s = Some(t);
                return [Rate::default(); 2];
            }
        }
        let moving = self.attending(t, &seen);
        let mut out = [Rate::default(); 2];
        for (i, rate) in out.iter_mut().enumerate() {
            if !moving[i] {
                self.stop(i, t);
                continue;
            }
            if let Some(m) = self.moves[i] {
                if t >= m.start_s + m.duration_s {
                    self.stop(i, t);
                }
            }
            if self.moves[i].is_none() && t >= self.ready_at_s[i] && self.looked(i, t, &seen) {
                self.aim(i, t, &seen);
            }
            // Past their comfort force (felt through the hand on this input, at once) they
            // slow down: the movement's profile runs at their pace, and it ends later.
            let felt = obs.felt.get(i).map_or(0.0, |f| f.norm());
            let pace = self.person.pace(felt);
            if let Some(m) = &mut self.moves[i] {
                m.start_s += dt * (1.0 - pace);
            }
            if let Some(m) = self.moves[i] {
                let u = ((t - m.start_s) / m.duration_s).clamp(0.0, 1.0);
                // d/du of 10u³ − 15u⁴ + 6u⁵ (Flash & Hogan 1985), at their pace.
                let speed = pace * 30.0 * u * u * (1.0 - u) * (1.0 - u) / m.duration_s;
                *rate = Rate {
                    lin: m.lin * speed,
                    ang: m.ang * speed,
                };
            }
        }
        out
    }

    /// Arm `i`'s movement ends (or is abandoned) at `t`.
    fn stop(&mut self, i: usize, t: f64) {
        if self.moves[i].take().is_some() {
            self.idle_since_s[i] = t;
        }
    }

    /// Both arms did this step: the next starts after the choice of what to move.
    fn next_step(&mut self, t: f64) {
        self.phase += 1;
        self.done = [false; 2];
        self.felt_ref = [None; 2];
        self.noticed = [false; 2];
        let hands = match self.person.attention {
            Attention::Both => 2,
            Attention::OneAtATime => 1,
        };
        self.ready_at_s = [t + self.person.choice_time(hands); 2];
    }

    /// Which arms they move now.
    fn attending(&mut self, t: f64, seen: &Seen) -> [bool; 2] {
        match self.person.attention {
            Attention::Both => [!self.done[0], !self.done[1]],
            Attention::OneAtATime => {
                let a = self.active;
                let dwelt = t - self.active_since_s > self.person.dwell_s;
                if (self.done[a] || dwelt) && !self.done[1 - a] {
                    self.active = 1 - a;
                    self.active_since_s = t;
                    self.felt_ref[a] = None;
                    // A new choice: which hand now.
                    self.ready_at_s[1 - a] =
                        self.ready_at_s[1 - a].max(t + self.person.choice_time(1));
                }
                let a = self.active;
                let p = 1 - a;
                if self.feel == Feel::Forces && !self.done[p] && !self.noticed[p] {
                    let r = *self.felt_ref[p].get_or_insert(seen.felt[p]);
                    let jnd = self.person.force_jnd * r.norm().max(FELT_FLOOR_N);
                    if (seen.felt[p] - r).norm() > jnd {
                        self.noticed[p] = true;
                    }
                }
                let mut m = [false; 2];
                m[a] = !self.done[a];
                m[p] = self.noticed[p] && !self.done[p];
                m
            }
        }
    }

    /// Whether they have looked long enough after arm `i`'s last movement to aim again: they
    /// see it (and a carried object) still, or they have looked `LOOK_MAX_S`.
    fn looked(&self, i: usize, t: f64, seen: &Seen) -> bool {
        let still = seen.hands[i].vel.norm() < STILL_M_S
            && seen.object.is_none_or(|(_, v)| v.norm() < STILL_M_S);
        // Nothing moved yet in this step: no need to wait for stillness.
        let fresh = self.idle_since_s[i] <= self.ready_at_s[i];
        fresh || still || t - self.idle_since_s[i] >= LOOK_MAX_S
    }

    /// Aims a movement of arm `i`'s input at its step from what they see.
    fn aim(&mut self, i: usize, t: f64, seen: &Seen) {
        let goal = self.plans[i][self.phase];
        let h = seen.hands[i];
        let p = self.person;
        let (target, tol, extra) = match goal {
            SubGoal::Carry {
                object,
                axis,
                press_m,
                ..
            } => match seen.object {
                Some((o, _)) => (object - o, p.object_tolerance_m, axis * press_m),
                None => (Vector3::zeros(), p.object_tolerance_m, axis * press_m),
            },
            SubGoal::Press { pos, .. } => {
                if seen.touching[i] {
                    // Pressed on it already: keep the input where it is while they watch.
                    return;
                }
                (pos - h.pos, p.tolerance_m, Vector3::zeros())
            }
            SubGoal::Reach { pos, .. } => (pos - h.pos, p.tolerance_m, Vector3::zeros()),
        };
        let (_, rot) = goal.pose();
        let turn = (rot * h.rot.inverse()).scaled_axis();
        let (d, a) = (target.norm(), turn.norm());
        let duration_s = p
            .movement_time(d, tol)
            .max(p.movement_time(a, p.tolerance_rad))
            .max(1.875 * (target + extra).norm() / self.limits.lin_m_s.max(1e-9))
            .max(1.875 * a / self.limits.ang_rad_s.max(1e-9))
            .max(MIN_MOVE_S);
        let (sd, sd_rot) = (p.endpoint_sd(tol), p.endpoint_sd(p.tolerance_rad));
        let mut scatter = |s: f64| Vector3::from_fn(|_, _| s * self.rng.normal());
        let lin = target + extra + scatter(sd);
        let ang = turn + scatter(sd_rot);
        self.moves[i] = Some(Move {
            start_s: t,
            duration_s,
            lin,
            ang,
        });
        self.planned += 1;
    }

    /// Whether they see arm `i` at `goal`.
    fn reached(&self, goal: &SubGoal, seen: &Seen, i: usize) -> bool {
        let h = &seen.hands[i];
        match *goal {
            SubGoal::Reach { pos, rot } => {
                (pos - h.pos).norm() < self.person.tolerance_m
                    && rot.angle_to(&h.rot) < self.person.tolerance_rad
            }
            SubGoal::Carry { object, .. } => seen
                .object
                .is_some_and(|(o, _)| (object - o).norm() < self.person.object_tolerance_m),
            SubGoal::Press { hold_s, .. } => {
                self.touch_since_s[i].is_some_and(|s| seen.t_s - s >= hold_s)
            }
        }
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
