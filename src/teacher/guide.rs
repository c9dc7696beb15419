//! Steering both hands onto an object a person saw the plates miss: [`AlignWithObject`], a
//! correction of where a bimanual grasp closes. Its trigger and its target are what a person
//! sees: the object where it stands, and (from the failed execution) that the plates met it
//! off its centre.

use nalgebra::Vector3;

use super::observation::Observation;
use super::{Action, ActionKind, Correction, Teacher, UNTIL_RELEASED};

/// Grips every hand from the start of the execution and pulls it, along the horizontal unit
/// `axis` only, onto the plane through the object's centre (where the person wants the plates
/// to meet it), letting the arm move freely otherwise; lets go of all once the object has come
/// `off_m` off what it stood on (the plates carry it now), or after `max_hold_s`.
#[derive(Debug, Clone)]
pub struct AlignWithObject {
    /// The direction in which the plates met the object off its centre, world (unit).
    pub axis: Vector3<f64>,
    /// Ramp in and out, s.
    pub ramp_s: f64,
    /// Lets go when the object is this far above its start, m.
    pub off_m: f64,
    /// A person gives up after this long, s.
    pub max_hold_s: f64,
    start: Option<(f64, f64)>,
    done: bool,
}

impl AlignWithObject {
    /// Aligns the hands with the object's centre along the horizontal direction of
    /// `offset` (the object's centre from the middle of the plates in the failed execution,
    /// world x, y); None if that offset is zero.
    pub fn along(offset: [f64; 2]) -> Option<AlignWithObject> {
        let axis = Vector3::new(offset[0], offset[1], 0.0).try_normalize(1e-9)?;
        Some(AlignWithObject {
            axis,
            ramp_s: 0.5,
            off_m: 0.03,
            max_hold_s: 30.0,
            start: None,
            done: false,
        })
    }
}

impl Correction for AlignWithObject {
    fn name(&self) -> &'static str {
        "align_with_object"
    }

    fn step(&mut self, obs: &Observation, teacher: &mut Teacher) {
        let (Some(o), false) = (obs.object, self.done) else {
            return;
        };
        let t = obs.t_s;
        match self.start {
            None => {
                self.start = Some((t, o.pos.z));
                let value = self.axis.dot(&o.pos);
                for arm in 0..obs.hands.len() {
                    teacher.push(Action {
                        arm,
                        start_s: t,
                        end_s: UNTIL_RELEASED,
                        kind: ActionKind::Align {
                            axis: self.axis,
                            value,
                            ramp_s: self.ramp_s,
                        },
                    });
                }
            }
            Some((t0, z0)) if o.pos.z - z0 > self.off_m || t - t0 > self.max_hold_s => {
                for arm in 0..obs.hands.len() {
                    teacher.release_over(arm, t, self.ramp_s);
                }
                self.done = true;
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::teacher::{HandView, ObjectView};

    #[test]
    fn the_hands_are_pulled_along_the_axis_only_and_let_go_once_the_object_is_up() {
        let mut seen = Observation::for_arms(2);
        seen.object = Some(ObjectView {
            pos: Vector3::new(0.6, 0.0, 0.1),
            half: [0.1, 0.2, 0.1],
            ..ObjectView::default()
        });
        seen.hands[0] = HandView {
            pos: Vector3::new(0.5, 0.3, 0.2),
            ..HandView::default()
        };
        seen.hands[1].pos = Vector3::new(0.5, -0.3, 0.2);
        let mut t = Teacher::idle();
        let mut c = AlignWithObject::along([0.1, 0.0]).expect("an offset");
        c.step(&seen, &mut t);
        seen.t_s = 1.0;
        let (f, _) = t.wrench(0, &seen);
        // 10 cm short along x at the default 3000 N/m: 300 N, bounded by the 50 N limit.
        assert!((f.x - 50.0).abs() < 1e-9 && f.y == 0.0 && f.z == 0.0);
        seen.object.as_mut().expect("set").pos.z = 0.14;
        c.step(&seen, &mut t);
        assert!(t.touching(0, 1.4) && !t.touching(0, 1.51) && !t.touching(1, 1.51));
        assert!(AlignWithObject::along([0.0, 0.0]).is_none());
    }
}
