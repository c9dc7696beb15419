//! [`PressInward`]: a person squeezing the object between the plates while the arms carry it,
//! and letting go only when what they see and feel says it is safe.

use super::corrections::{Correction, AT_OBJECT_M};
use super::judge::surface_distance;
use super::observation::Observation;
use super::person::Person;
use super::{Action, ActionKind, Teacher, UNTIL_RELEASED};

/// Squeezes the object between the hands: once every hand is within `near_m` of the object's
/// surface (and, with `level`, at the height of its centre ± a quarter of its height), presses
/// each towards the object's centre (horizontally, with `force_n`), and lets go of all at once
/// when the object has been lifted and set down again. While the object is in the air (more
/// than [`IN_AIR_M`] above where it stood) the person never lets go, whatever they see: that
/// would drop it. On the ground they also let go when a plate has lost the object for a moment
/// (the person feels the resistance go: pressing on alone would push the object away), when
/// no plate ever touched it, or when the robot has stopped moving for `STOPPED_S` (a person
/// does not keep pressing an arm at rest).
#[derive(Debug, Clone)]
pub struct PressInward {
    /// The press, N.
    pub force_n: f64,
    /// Ramp in and out, s.
    pub ramp_s: f64,
    /// The press starts when every hand is this close to the object's surface, m.
    pub near_m: f64,
    /// ... and level with the object's centre.
    pub level: bool,
    /// A plate away from the object for this long has lost it, s.
    pub lost_s: f64,
    /// How far ahead a person times the start of the press, s: they start when the plates
    /// will be within `near_m` by the time their hands act, from their seen speed (0: at
    /// once; a person's: their reaction time and half a look, as
    /// [`KeepInStep::anticipate_s`](super::KeepInStep::anticipate_s)).
    pub anticipate_s: f64,
    pressing: Option<f64>,
    /// Whether every hand has touched the object since the press started.
    touched: bool,
    done: bool,
    start_z: Option<f64>,
    lifted: bool,
    /// Since when every hand has been at rest, s.
    rest_since: Option<f64>,
    /// Since when some hand has not touched the object while pressing, s.
    lost_since: Option<f64>,
}

/// The person stops pressing an arm that has not moved for this long, s.
const STOPPED_S: f64 = 3.0;

/// A plate that has been away from the object for this long has lost it, s (an ideal
/// observer's; a person's is at least the time between two of their looks: they call it lost
/// when they have seen it away twice).
const LOST_S: f64 = 0.05;

/// The object is in the air this far above where it stood, m: a person pressing it then
/// does not let go.
pub const IN_AIR_M: f64 = 0.01;

impl PressInward {
    /// Squeezes with `force_n` per hand once both are within `near_m` of the object and level
    /// with its centre (a person sees the plates beside it).
    pub fn beside(force_n: f64, near_m: f64) -> PressInward {
        PressInward {
            near_m,
            level: true,
            ..PressInward::new(force_n)
        }
    }

    /// Squeezes with `force_n` per hand.
    pub fn new(force_n: f64) -> PressInward {
        PressInward {
            force_n,
            ramp_s: 0.3,
            near_m: 0.01,
            level: false,
            lost_s: LOST_S,
            anticipate_s: 0.0,
            pressing: None,
            touched: false,
            done: false,
            start_z: None,
            lifted: false,
            rest_since: None,
            lost_since: None,
        }
    }
}

impl Correction for PressInward {
    fn name(&self) -> &'static str {
        "press_inward"
    }

    fn fit(&mut self, person: &Person) {
        self.lost_s = self.lost_s.max(person.look_s);
        self.anticipate_s = person.reaction_s + 0.5 * person.look_s;
    }

    fn step(&mut self, obs: &Observation, teacher: &mut Teacher) {
        let (Some(o), false) = (obs.object, self.done) else {
            return;
        };
        let t = obs.t_s;
        let z0 = *self.start_z.get_or_insert(o.pos.z);
        let lift = o.pos.z - z0;
        self.lifted |= lift > 0.03;
        let set_down = self.lifted && lift < 0.01;
        let all_touch = obs
            .hands
            .iter()
            .all(|h| surface_distance(&o, &h.pos) < AT_OBJECT_M);
        let ready = obs.hands.iter().all(|h| {
            surface_distance(&o, &h.pos) < self.near_m + h.vel.norm() * self.anticipate_s
                && (!self.level || (h.pos.z - o.pos.z).abs() < 0.5 * o.half[2])
        });
        match self.pressing {
            None => {
                if ready && !set_down {
                    for (i, h) in obs.hands.iter().enumerate() {
                        let mut dir = o.pos - h.pos;
                        dir.z = 0.0;
                        let force = dir.try_normalize(1e-6).unwrap_or_default() * self.force_n;
                        teacher.push(Action {
                            arm: i,
                            start_s: t,
                            end_s: UNTIL_RELEASED,
                            kind: ActionKind::Press {
                                force,
                                ramp_s: self.ramp_s,
                            },
                        });
                    }
                    self.pressing = Some(t);
                }
            }
            Some(_) => {
                self.rest_since = if obs.hands_at_rest(0.005) {
                    Some(self.rest_since.unwrap_or(t))
                } else {
                    None
                };
                self.touched |= all_touch;
                self.lost_since = if all_touch || !self.touched {
                    None
                } else {
                    Some(self.lost_since.unwrap_or(t))
                };
                let stopped = self.rest_since.is_some_and(|s| t - s > STOPPED_S);
                let lost = self.lost_since.is_some_and(|s| t - s >= self.lost_s)
                    || (!self.touched && self.pressing.is_some_and(|s| t - s > 3.0));
                let in_air = lift > IN_AIR_M;
                if set_down || (!in_air && (stopped || lost)) {
                    for arm in 0..obs.hands.len() {
                        teacher.release_over(arm, t, self.ramp_s);
                    }
                    self.done = true;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::teacher::observation::two_hands_beside;

    #[test]
    fn the_press_starts_when_both_plates_are_at_the_object_and_ends_when_it_is_set_down() {
        let mut t = Teacher::idle();
        let mut c = PressInward::new(40.0);
        let mut o = two_hands_beside(1.0, -0.1, 0.15);
        c.step(&o, &mut t);
        assert!(
            !t.touching(0, 1.0),
            "one plate 5 cm away: nobody is pressed"
        );
        o.hands[1].pos.y = 0.1;
        c.step(&o, &mut t);
        let (f, _) = t.wrench(0, &o);
        o.t_s = 2.0;
        let (f2, _) = t.wrench(0, &o);
        assert!(f.norm() < 1e-9 && (f2 - Vector3::new(0.0, 40.0, 0.0)).norm() < 1e-9);
        assert!((t.wrench(1, &o).0 - Vector3::new(0.0, -40.0, 0.0)).norm() < 1e-9);
        // Lifted 5 cm, then put down: the press ramps out.
        o.object.as_mut().expect("set").pos.z = 0.15;
        o.hands.iter_mut().for_each(|h| h.pos.z = 0.15);
        c.step(&o, &mut t);
        o.object.as_mut().expect("set").pos.z = 0.1;
        o.hands.iter_mut().for_each(|h| h.pos.z = 0.1);
        o.t_s = 3.0;
        c.step(&o, &mut t);
        assert!(t.touching(0, 3.1) && !t.touching(0, 3.31));
    }

    #[test]
    fn a_plate_that_loses_the_object_in_the_air_does_not_end_the_squeeze() {
        let mut t = Teacher::idle();
        let mut c = PressInward::new(40.0);
        let mut o = two_hands_beside(1.0, -0.1, 0.1);
        c.step(&o, &mut t);
        // Lifted 5 cm, then the right plate is 3 cm off the object: still pressing both.
        o.object.as_mut().expect("set").pos.z = 0.15;
        o.hands.iter_mut().for_each(|h| h.pos.z = 0.15);
        o.hands[1].pos.y = 0.13;
        for k in 0..50 {
            o.t_s = 1.2 + 0.01 * k as f64;
            c.step(&o, &mut t);
        }
        assert!(t.touching(0, 1.7) && t.touching(1, 1.7));
        // Set down on the table: now the person lets go.
        o.object.as_mut().expect("set").pos.z = 0.1;
        o.t_s = 2.0;
        c.step(&o, &mut t);
        assert!(!t.touching(0, 2.31) && !t.touching(1, 2.31));
    }

    #[test]
    fn a_plate_that_loses_the_object_ends_the_squeeze_of_both() {
        let mut t = Teacher::idle();
        let mut c = PressInward::new(40.0);
        let mut o = two_hands_beside(1.0, -0.1, 0.1);
        c.step(&o, &mut t);
        o.t_s = 1.1;
        c.step(&o, &mut t);
        assert!(t.touching(0, 1.1) && t.touching(1, 1.1));
        // The right plate is 3 cm off the object for longer than a moment.
        o.hands[1].pos.y = 0.13;
        for k in 0..10 {
            o.t_s = 1.2 + 0.01 * k as f64;
            c.step(&o, &mut t);
        }
        assert!(!t.touching(0, 1.6) && !t.touching(1, 1.6));
    }
}
