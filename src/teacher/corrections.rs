//! What a person does to correct an execution they saw fail, as behaviours that watch each
//! [`Observation`] and act through their hand on the [`Teacher`]'s script: hold the arm that
//! arrives early until the other one catches up ([`HoldEarlyArm`]), press the plates onto the
//! object while it is carried ([`PressInward`](super::PressInward)), keep the hands up at the object's height while
//! they approach it ([`KeepAbove`]), hold an arm back until the other has put the object down
//! ([`HoldUntilPlaced`]). Every trigger is something a person sees: where the hands and the
//! object are, whether they touch, how fast they move.

use nalgebra::Vector3;

use super::judge::{pair_drift, surface_distance};
use super::observation::Observation;
use super::person::Person;
use super::{Action, ActionKind, Teacher, UNTIL_RELEASED};

/// A hand is at the object (as a person sees it) within this distance of its surface, m.
pub const AT_OBJECT_M: f64 = 0.015;

/// A person's corrective behaviour during one execution.
pub trait Correction {
    /// Its name in the CSV files.
    fn name(&self) -> &'static str;
    /// Looks at the scene and acts (or lets go) through the teacher's hand.
    fn step(&mut self, obs: &Observation, teacher: &mut Teacher);
    /// Takes its thresholds from what `person` can tell apart (each threshold the task sets
    /// stays the least) and how often they look; called once, before the session, by
    /// whoever steps it with that person's percepts ([`Perception`](super::Perception)).
    /// Without it (the default) it decides as an ideal observer would.
    fn fit(&mut self, person: &Person) {
        let _ = person;
    }
}

/// Keeps two arms in step, as a person does with the arm that runs ahead: before they reach the
/// object, grips the arm whose hand comes within `near_m` of it while the other is still
/// further away, and lets go when the other hand is as close (paper §V-A: the held arm
/// "virtually stops" until the other catches up); once both hold the object, grips whichever
/// hand moves `drift_m` ahead of the other (from where the two were when both had the object)
/// and lets go when the other has caught up to within `drift_m / 4`.
#[derive(Debug, Clone)]
pub struct HoldEarlyArm {
    /// The early hand is gripped this close to the object's surface, m.
    pub near_m: f64,
    /// ... if the other hand is at least this much further from it, m.
    pub margin_m: f64,
    /// While carrying, a hand this far ahead is held, m.
    pub drift_m: f64,
    /// On the way, the other hand is "as close" within this, m.
    pub close_m: f64,
    /// A person gives up holding after this long, s.
    pub max_hold_s: f64,
    held: Option<(usize, f64)>,
    arrived: bool,
    pair: Option<Vector3<f64>>,
}

impl Default for HoldEarlyArm {
    fn default() -> HoldEarlyArm {
        HoldEarlyArm {
            near_m: 0.03,
            margin_m: 0.02,
            drift_m: 0.02,
            close_m: 0.005,
            max_hold_s: 15.0,
            held: None,
            arrived: false,
            pair: None,
        }
    }
}

impl Correction for HoldEarlyArm {
    fn name(&self) -> &'static str {
        "hold_early_arm"
    }

    fn fit(&mut self, person: &Person) {
        // Caught up is a quarter of the drift: the drift must be four times what they see.
        self.drift_m = 4.0 * person.tells_apart_m(0.25 * self.drift_m);
        self.close_m = person.tells_apart_m(self.close_m);
    }

    fn step(&mut self, obs: &Observation, teacher: &mut Teacher) {
        let (Some(o), 2) = (obs.object, obs.hands.len()) else {
            return;
        };
        let t = obs.t_s;
        let hold = |teacher: &mut Teacher, arm: usize| {
            teacher.push(Action {
                arm,
                start_s: t,
                end_s: UNTIL_RELEASED,
                kind: ActionKind::Hold,
            });
        };
        let d = [0, 1].map(|i| surface_distance(&o, &obs.hands[i].pos));
        let both = d.iter().all(|&x| x < AT_OBJECT_M);
        let r = obs.hands[0].pos - obs.hands[1].pos;
        if both {
            self.pair.get_or_insert(r);
        }
        match self.held {
            None if !self.arrived => {
                if let Some(i) =
                    (0..2).find(|&i| d[i] < self.near_m && d[1 - i] > d[i] + self.margin_m)
                {
                    hold(teacher, i);
                    self.held = Some((i, t));
                } else if d.iter().all(|&x| x < self.near_m) {
                    self.arrived = true;
                }
            }
            None => {
                let (Some(r0), true) = (self.pair, both) else {
                    return;
                };
                let e = r - r0;
                if pair_drift(&r, &r0) > self.drift_m {
                    // Ahead: the hand whose offset points along the pair's motion.
                    let v = 0.5 * (obs.hands[0].vel + obs.hands[1].vel);
                    let i = if e.dot(&v) > 0.0 { 0 } else { 1 };
                    hold(teacher, i);
                    self.held = Some((i, t));
                }
            }
            Some((i, since)) => {
                let caught_up = if self.arrived {
                    self.pair
                        .is_some_and(|r0| pair_drift(&r, &r0) < 0.25 * self.drift_m)
                } else {
                    // As close, give or take what a person can tell apart.
                    d[1 - i] <= d[i] + self.close_m
                };
                if caught_up || !both && self.arrived || t - since > self.max_hold_s {
                    teacher.release(i, t);
                    self.held = None;
                    self.arrived = true;
                }
            }
        }
    }
}

/// Lifts each hand that is lower than the object's centre while it approaches the object, and
/// lets go once the object has come off what it stood on (the hands now carry it).
#[derive(Debug, Clone)]
pub struct KeepAbove {
    /// Ramp in and out, s.
    pub ramp_s: f64,
    /// Lets go when the object is this far above its start, m.
    pub off_m: f64,
    start_z: Option<f64>,
    done: bool,
}

impl Default for KeepAbove {
    fn default() -> KeepAbove {
        KeepAbove {
            ramp_s: 0.5,
            off_m: 0.03,
            start_z: None,
            done: false,
        }
    }
}

impl Correction for KeepAbove {
    fn name(&self) -> &'static str {
        "keep_above"
    }

    fn step(&mut self, obs: &Observation, teacher: &mut Teacher) {
        let (Some(o), false) = (obs.object, self.done) else {
            return;
        };
        match self.start_z {
            None => {
                self.start_z = Some(o.pos.z);
                for arm in 0..obs.hands.len() {
                    teacher.push(Action {
                        arm,
                        start_s: obs.t_s,
                        end_s: UNTIL_RELEASED,
                        kind: ActionKind::KeepAbove {
                            z: o.pos.z,
                            ramp_s: self.ramp_s,
                        },
                    });
                }
            }
            Some(z0) if o.pos.z - z0 > self.off_m => {
                for arm in 0..obs.hands.len() {
                    teacher.release_over(arm, obs.t_s, self.ramp_s);
                }
                self.done = true;
            }
            _ => {}
        }
    }
}

/// Holds arm `arm` where it is from the start until the object rests, untouched, within
/// `within_m` of `spot` (where the other arm should put it) and every other hand is at least
/// `clear_m` away from it.
#[derive(Debug, Clone)]
pub struct HoldUntilPlaced {
    /// The arm held back.
    pub arm: usize,
    /// Where the object should be put for it, world frame, m (the person's intent).
    pub spot: Vector3<f64>,
    /// "Put there": within this horizontal distance of the spot, m.
    pub within_m: f64,
    /// The other hands are at least this far from the object, m.
    pub clear_m: f64,
    /// A person gives up holding after this long, s.
    pub max_hold_s: f64,
    started: Option<f64>,
    done: bool,
}

impl HoldUntilPlaced {
    /// Holds `arm` until the object is put at `spot`.
    pub fn new(arm: usize, spot: Vector3<f64>) -> HoldUntilPlaced {
        HoldUntilPlaced {
            arm,
            spot,
            within_m: 0.03,
            clear_m: 0.10,
            max_hold_s: 60.0,
            started: None,
            done: false,
        }
    }
}

impl Correction for HoldUntilPlaced {
    fn name(&self) -> &'static str {
        "hold_until_placed"
    }

    fn step(&mut self, obs: &Observation, teacher: &mut Teacher) {
        let (Some(o), false) = (obs.object, self.done) else {
            return;
        };
        let Some(since) = self.started else {
            teacher.push(Action {
                arm: self.arm,
                start_s: obs.t_s,
                end_s: UNTIL_RELEASED,
                kind: ActionKind::Hold,
            });
            self.started = Some(obs.t_s);
            return;
        };
        let d = o.pos - self.spot;
        let placed = d.x.hypot(d.y) < self.within_m
            && o.vel.norm() < 0.01
            && !obs.touching.iter().any(|&t| t)
            && obs
                .hands
                .iter()
                .enumerate()
                .all(|(i, h)| i == self.arm || (h.pos - o.pos).norm() >= self.clear_m);
        if placed || obs.t_s - since > self.max_hold_s {
            teacher.release(self.arm, obs.t_s);
            self.done = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::teacher::observation::two_hands_beside;

    #[test]
    fn the_early_hand_is_held_until_the_other_is_as_close() {
        let mut t = Teacher::idle();
        let mut c = HoldEarlyArm::default();
        c.step(&two_hands_beside(1.0, -0.15, 0.25), &mut t);
        assert!(!t.touching(0, 1.0), "both far: nobody is held");
        c.step(&two_hands_beside(2.0, -0.12, 0.2), &mut t);
        assert!(
            t.touching(0, 2.0) && !t.touching(1, 2.0),
            "left 2 cm away, right 10 cm"
        );
        c.step(&two_hands_beside(3.0, -0.12, 0.13), &mut t);
        assert!(t.touching(0, 3.0), "right 3 cm away, left 2 cm: still held");
        c.step(&two_hands_beside(4.0, -0.12, 0.12), &mut t);
        assert!(!t.touching(0, 4.0), "as close: let go");
    }
}
