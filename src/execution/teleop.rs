//! Teleoperation as an input: the two 6-D mice of the paper's §V-D as a rate device that
//! integrates an operator's rate commands ([`Operator`]) into each arm's attractor, and
//! [`teleoperate`], a session in which the operator drives both arms while the session records
//! them at the recording rate, like a kinesthetic demonstration. The attractor stays within the
//! controller's saturation of the hand (paper §V: 0.05 m and 0.15 rad), as an interface that
//! moves the attractor relative to the robot: pressing a hand onto an object squeezes it with
//! at most the saturated force, and letting go of the mouse leaves the arm where it is.
//!
//! The run ends when the operator has reached every sub-goal (and a moment more), when the
//! robot's safety reflex stops it ([`Session::watch_safety`]), when `watch` (what the person
//! sees, e.g. the box falling) asks to stop, or at the time limit.

use nalgebra::{UnitQuaternion, Vector3};

use super::params::{Flow, SessionResult};
use super::session::Session;
use crate::mujoco::MjError;
use crate::teacher::teleop::{Operator, Rate};
use crate::teacher::{HandView, Observation, Reflex};

/// The rate device: two mice, each moving one arm's attractor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateDevice {
    /// Per arm: the attractor, world frame.
    attractors: [(Vector3<f64>, UnitQuaternion<f64>); 2],
    /// The attractor stays within this of the hand, m.
    pub leash_m: f64,
    /// ... and within this angle of the hand's orientation, rad.
    pub leash_rad: f64,
}

/// The controller's saturation of the attractor distance (paper §V), m.
pub const LEASH_M: f64 = 0.05;
/// The controller's saturation of the rotation error (paper §V), rad.
pub const LEASH_RAD: f64 = 0.15;

impl RateDevice {
    /// A device whose attractors start at the hands.
    pub fn at(hands: &[HandView]) -> RateDevice {
        let at = |i: usize| {
            let h = hands.get(i).copied().unwrap_or_default();
            (h.pos, h.rot)
        };
        RateDevice {
            attractors: [at(0), at(1)],
            leash_m: LEASH_M,
            leash_rad: LEASH_RAD,
        }
    }

    /// The attractors now.
    pub fn attractors(&self) -> &[(Vector3<f64>, UnitQuaternion<f64>); 2] {
        &self.attractors
    }

    /// Moves each attractor by its rate for `dt` s, then keeps it within the leash of the hand.
    pub fn integrate(&mut self, rates: &[Rate; 2], hands: &[HandView], dt: f64) {
        for (i, (p, r)) in self.attractors.iter_mut().enumerate() {
            let Some(h) = hands.get(i) else { continue };
            *p += rates[i].lin * dt;
            let d = *p - h.pos;
            if d.norm() > self.leash_m {
                *p = h.pos + d * (self.leash_m / d.norm());
            }
            let w = rates[i].ang * dt;
            if w.norm() > 0.0 {
                *r = UnitQuaternion::from_scaled_axis(w) * *r;
            }
            let e = (*r * h.rot.inverse()).scaled_axis();
            if e.norm() > self.leash_rad {
                *r = UnitQuaternion::from_scaled_axis(e * (self.leash_rad / e.norm())) * h.rot;
            }
        }
    }
}

/// How a teleoperated run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TeleopEnd {
    /// The operator reached every sub-goal at this session time, s.
    Finished(f64),
    /// The robot's safety reflex stopped it at this time, s.
    Reflex(Reflex, f64),
    /// What the person saw made them stop at this time, s.
    Stopped(f64),
    /// The time limit was reached.
    TimedOut,
}

/// How long the run goes on after the operator's last sub-goal, s (the recording's tail).
pub const SETTLE_S: f64 = 0.5;

/// Runs `session` (arms without policies) with `operator` on the mice for at most `limit_s`;
/// `watch` sees every observation and returns true to stop (a failure the person sees).
pub fn teleoperate(
    session: &mut Session,
    operator: &mut Operator,
    limit_s: f64,
    mut watch: impl FnMut(&Observation) -> bool,
) -> Result<(SessionResult, TeleopEnd), MjError> {
    // The device starts where the hands are when the run starts (set at its first step).
    let mut device: Option<RateDevice> = None;
    let mut end = TeleopEnd::TimedOut;
    let mut finished_at: Option<f64> = None;
    let mut last_t = 0.0;
    let result = session.run_with(|obs, _, world| {
        let t = obs.t_s;
        if let Some(r) = obs.reflex {
            end = TeleopEnd::Reflex(r, t);
            return Flow::Stop;
        }
        if watch(obs) {
            end = TeleopEnd::Stopped(t);
            return Flow::Stop;
        }
        let rates = operator.rates(obs);
        let device = device.get_or_insert_with(|| RateDevice::at(&obs.hands));
        device.integrate(&rates, &obs.hands, t - last_t);
        last_t = t;
        for (i, (p, r)) in device.attractors().iter().enumerate() {
            world.set_attractor(i, *p, *r);
        }
        if operator.finished() {
            let f = *finished_at.get_or_insert(t);
            if t - f >= SETTLE_S {
                end = TeleopEnd::Finished(f);
                return Flow::Stop;
            }
        }
        if t >= limit_s {
            Flow::Stop
        } else {
            Flow::Continue
        }
    })?;
    Ok((result, end))
}
