//! [`KeepInStep`]: how a person keeps two arms in step through a whole two-handed motion
//! (paper §V-A, the synchronisation round): on the way to the object they hold the hand that
//! arrives first until the other is as close (the held arm "virtually stops"); from then on,
//! through the lift, the carry and the set-down, they watch the pair of hands against how they
//! stood when both had arrived, and hold whichever hand runs ahead until the other has caught
//! up; they stop watching when the hands open apart (the object let go). Everything it decides
//! from is in the [`Observation`]: where the hands and the object are and how fast the hands
//! move.

use nalgebra::Vector3;

use super::corrections::{Correction, AT_OBJECT_M};
use super::judge::{pair_drift, surface_distance};
use super::observation::Observation;
use super::person::Person;
use super::{Action, ActionKind, Teacher, UNTIL_RELEASED};

/// Keeps the two hands in step from the approach to the release (see the module's text).
#[derive(Debug, Clone)]
pub struct KeepInStep {
    /// The early hand is gripped this close to the object's surface, m.
    pub near_m: f64,
    /// ... if the other hand is at least this much further from it, m.
    pub margin_m: f64,
    /// After the arrival, a hand this far ahead of the other is held, m (the pair's offset
    /// from its arrival configuration, across the line between the hands).
    pub drift_m: f64,
    /// ... and let go when the drift is back under this, m.
    pub caught_up_m: f64,
    /// On the way, the other hand is "as close" as the held one within this, m.
    pub close_m: f64,
    /// How far ahead a person times their letting go, s: they let the held hand go when the
    /// other will be as close by the time their hand acts, from its seen speed (0: an ideal
    /// observer, who acts at once; a person's is their reaction time and half a look,
    /// [`Correction::fit`]: anticipating a moving hand's arrival is how people time an
    /// action to it, as in coincidence-anticipation tasks, Lee 1976's time to contact).
    pub anticipate_s: f64,
    /// The pair must move at least this fast for a person to tell which hand leads, m/s.
    pub moving_m_per_s: f64,
    /// The hands have opened apart (the object let go) when their distance has grown this
    /// much since the arrival, m.
    pub opened_m: f64,
    /// A person gives up holding one arm after this long, s.
    pub max_hold_s: f64,
    /// The held arm, since when (s), and the direction the pair was moving then.
    held: Option<(usize, f64, Vector3<f64>)>,
    /// Left minus right hand position when both had arrived at the object.
    arrival: Option<Vector3<f64>>,
    done: bool,
}

impl Default for KeepInStep {
    fn default() -> KeepInStep {
        KeepInStep {
            near_m: 0.03,
            margin_m: 0.02,
            drift_m: 0.015,
            caught_up_m: 0.004,
            close_m: 0.005,
            anticipate_s: 0.0,
            moving_m_per_s: 0.01,
            opened_m: 0.05,
            max_hold_s: 15.0,
            held: None,
            arrival: None,
            done: false,
        }
    }
}

impl KeepInStep {
    /// Holds the early hand from `near_m` of the object's surface on (then the pair, through
    /// the whole motion).
    pub fn new(near_m: f64) -> KeepInStep {
        KeepInStep {
            near_m,
            ..KeepInStep::default()
        }
    }

    fn hold(&mut self, teacher: &mut Teacher, arm: usize, t: f64, moving: Vector3<f64>) {
        teacher.push(Action {
            arm,
            start_s: t,
            end_s: UNTIL_RELEASED,
            kind: ActionKind::Hold,
        });
        self.held = Some((arm, t, moving));
    }

    fn let_go(&mut self, teacher: &mut Teacher, t: f64) {
        if let Some((arm, _, _)) = self.held.take() {
            teacher.release(arm, t);
        }
    }
}

impl Correction for KeepInStep {
    fn name(&self) -> &'static str {
        "keep_in_step"
    }

    fn fit(&mut self, person: &Person) {
        // What they tell apart: a drift smaller than that is not seen, a hand within it has
        // caught up, and two distances within it are as close.
        self.margin_m = person.tells_apart_m(self.margin_m);
        self.drift_m = person.tells_apart_m(self.drift_m);
        self.caught_up_m = person.tells_apart_m(self.caught_up_m);
        self.close_m = person.tells_apart_m(self.close_m);
        self.anticipate_s = person.reaction_s + 0.5 * person.look_s;
    }

    fn step(&mut self, obs: &Observation, teacher: &mut Teacher) {
        let (Some(o), 2, false) = (obs.object, obs.hands.len(), self.done) else {
            return;
        };
        let t = obs.t_s;
        let r = obs.hands[0].pos - obs.hands[1].pos;
        let gave_up = self
            .held
            .is_some_and(|(_, since, _)| t - since > self.max_hold_s);
        let Some(r0) = self.arrival else {
            // The approach: the early hand waits for the other.
            let d = [0, 1].map(|i| surface_distance(&o, &obs.hands[i].pos));
            match self.held {
                None => {
                    if let Some(i) =
                        (0..2).find(|&i| d[i] < self.near_m && d[1 - i] > d[i] + self.margin_m)
                    {
                        self.hold(teacher, i, t, Vector3::zeros());
                    }
                }
                Some((i, _, _)) => {
                    // As close, give or take what a person can tell apart, by the time
                    // their hand lets go (the other hand keeps coming at its seen speed).
                    let coming = obs.hands[1 - i].vel.norm() * self.anticipate_s;
                    if d[1 - i] <= d[i] + self.close_m + coming || gave_up {
                        self.let_go(teacher, t);
                    }
                }
            }
            if d.iter().all(|&x| x < AT_OBJECT_M) {
                self.let_go(teacher, t);
                self.arrival = Some(r);
            }
            return;
        };
        let across = r0.try_normalize(1e-9).unwrap_or_else(Vector3::y);
        if (r - r0).dot(&across) > self.opened_m {
            // The hands have opened apart: the object is let go, and so is the arm.
            self.let_go(teacher, t);
            self.done = true;
            return;
        }
        // How far the left hand is ahead of the right along `dir`, from their arrival.
        // ... as the person expects it to be by the time their hand acts: the drift they see
        // carried on at the hands' seen relative speed for their delay (a person compensates
        // a known delay by predicting, Miall, Weir, Wolpert & Stein 1993, J. Mot. Behav.
        // 25:203; 0 for an ideal observer).
        let rel_vel = obs.hands[0].vel - obs.hands[1].vel;
        let r = r + rel_vel * self.anticipate_s;
        let lead = |dir: &Vector3<f64>| (r - r0).dot(dir);
        match self.held {
            None => {
                let v = 0.5 * (obs.hands[0].vel + obs.hands[1].vel);
                // A person tells which hand leads only while the pair moves; the lead is
                // along the motion (an offset across it is the paths' shape, not timing).
                if let Some(dir) = v.try_normalize(self.moving_m_per_s) {
                    let ahead = lead(&dir);
                    if ahead.abs() > self.drift_m && pair_drift(&r, &r0) > self.drift_m {
                        self.hold(teacher, if ahead > 0.0 { 0 } else { 1 }, t, dir);
                    }
                }
            }
            Some((i, _, dir)) => {
                // The held hand is no longer ahead along the way the pair was moving, or the
                // pair is back in step, or the other hand now runs ahead along the way the
                // pair moves now (holding on would only pull the two further apart).
                let sign = if i == 0 { 1.0 } else { -1.0 };
                let ahead = sign * lead(&dir);
                let v = 0.5 * (obs.hands[0].vel + obs.hands[1].vel);
                let behind_now = v
                    .try_normalize(self.moving_m_per_s)
                    .is_some_and(|now| sign * lead(&now) < -self.caught_up_m);
                let in_step = pair_drift(&r, &r0) < self.caught_up_m;
                if ahead < self.caught_up_m || in_step || behind_now || gave_up {
                    self.let_go(teacher, t);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::teacher::observation::two_hands_at;

    fn seen(t: f64, left: Vector3<f64>, right: Vector3<f64>, vel: Vector3<f64>) -> Observation {
        two_hands_at(t, left, right, vel)
    }

    #[test]
    fn the_leading_hand_is_held_through_the_lift_until_the_other_catches_up() {
        let mut t = Teacher::idle();
        let mut c = KeepInStep::default();
        let up = Vector3::new(0.0, 0.0, 0.1);
        let l = |z: f64| Vector3::new(0.0, -0.1, 0.1 + z);
        let r = |z: f64| Vector3::new(0.0, 0.1, 0.1 + z);
        // Both arrive at the object together: nobody is held.
        c.step(&seen(1.0, l(0.0), r(0.0), Vector3::zeros()), &mut t);
        assert!(!t.touching(0, 1.0) && !t.touching(1, 1.0));
        // Lifting, the left hand 1 cm ahead: within what a person lets pass.
        c.step(&seen(2.0, l(0.06), r(0.05), up), &mut t);
        assert!(!t.touching(0, 2.0));
        // 2 cm ahead: the left hand (the higher one, the pair moving up) is held.
        c.step(&seen(2.5, l(0.08), r(0.06), up), &mut t);
        assert!(t.touching(0, 2.5) && !t.touching(1, 2.5));
        // Still 1 cm ahead: held.
        c.step(&seen(3.0, l(0.08), r(0.07), up * 0.5), &mut t);
        assert!(t.touching(0, 3.0));
        // Caught up: let go.
        c.step(&seen(3.5, l(0.08), r(0.078), up * 0.5), &mut t);
        assert!(!t.touching(0, 3.5));
        // The set-down: moving down, the lower (right) hand leads and is held.
        c.step(&seen(5.0, l(0.03), r(0.01), -up), &mut t);
        assert!(t.touching(1, 5.0) && !t.touching(0, 5.0));
        // The hands open apart: the person lets go for good.
        let open = Vector3::new(0.0, 0.04, 0.0);
        c.step(&seen(6.0, l(0.03) - open, r(0.01) + open, -up), &mut t);
        assert!(!t.touching(1, 6.0));
        c.step(&seen(7.0, l(0.2) - open, r(0.0) + open, up), &mut t);
        assert!(!t.touching(0, 7.0) && !t.touching(1, 7.0));
    }

    #[test]
    fn on_the_way_the_early_hand_waits_for_the_other() {
        let mut t = Teacher::idle();
        let mut c = KeepInStep::default();
        let still = Vector3::zeros();
        let at = |y: f64| Vector3::new(0.0, y, 0.1);
        c.step(&seen(1.0, at(-0.12), at(0.2), still), &mut t);
        assert!(
            t.touching(0, 1.0) && !t.touching(1, 1.0),
            "left 2 cm, right 10 cm away"
        );
        c.step(&seen(2.0, at(-0.12), at(0.13), still), &mut t);
        assert!(t.touching(0, 2.0), "right still 1 cm further");
        c.step(&seen(3.0, at(-0.12), at(0.12), still), &mut t);
        assert!(!t.touching(0, 3.0), "as close: let go");
    }
}
