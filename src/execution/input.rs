//! A person's inputs to the two arms, and [`operate`]: a session in which an [`Operator`]
//! drives both arms through one of them while the session records the arms at the recording
//! rate, as in any demonstration.
//!
//! Both inputs integrate the velocity the person imparts ([`RateDevice`]), each within its own
//! [`InputLimits`]; only what they move differs ([`Input`]):
//! - [`Input::Mice`]: two rate-controlled 6-D mice (paper §V-D), one per hand. A deflection
//!   moves the arm's attractor at a rate bounded by the mouse's full deflection; the attractor
//!   stays within the controller's saturation of the hand (paper §V: 0.05 m and 0.15 rad), so
//!   that pressing a hand onto an object squeezes it with at most the saturated force and
//!   letting go leaves the arm where it is. No force feedback.
//! - [`Input::Hands`]: kinesthetic teaching, the person's hands on the plates. The integrated
//!   pose is where their hand is; the hand is the teacher's bounded spring–damper towards it
//!   ([`ActionKind::Guide`]), the arm in teaching mode, so that the plate follows only as its
//!   inertia and its joints' friction let it, and the hand never gets further ahead of the
//!   plate than its grip gives under the force it can apply. They feel that force.
//!
//! The run ends when the operator has seen every step done (and a moment more), when the
//! robot's safety reflex stops it ([`Session::watch_safety`], the same for both inputs), when
//! `watch` (what the person sees, e.g. the box falling) asks to stop, or at the time limit.

use nalgebra::{UnitQuaternion, Vector3};

use super::params::{Flow, SessionResult};
use super::session::Session;
use crate::mujoco::MjError;
use crate::teacher::operator::{bounded, Feel, Operator, Rate, SpeedLimits};
use crate::teacher::{
    Action, ActionKind, HandParams, HandView, Observation, Reflex, UNTIL_RELEASED,
};

/// An input's limits.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputLimits {
    /// The fastest it moves, m/s.
    pub speed_max_m_per_s: f64,
    /// The fastest it turns, rad/s.
    pub rate_max_rad_per_s: f64,
    /// It stays within this of the arm's hand, m.
    pub leash_m: f64,
    /// ... and within this angle of its orientation, rad.
    pub leash_rad: f64,
}

/// The 6-D mice's limits: 0.1 m/s and 1.0 rad/s at full deflection (the authors'
/// `scripts/bimanual_teleoperation.py` adds 0.001 m and 0.01 rad per unit of each spacenav
/// axis to the attractor at 100 Hz), the attractor within the controller's saturation.
pub const MICE: InputLimits = InputLimits {
    speed_max_m_per_s: 0.1,
    rate_max_rad_per_s: 1.0,
    leash_m: LEASH_M,
    leash_rad: LEASH_RAD,
};

/// The controller's saturation of the attractor distance (paper §V), m.
pub const LEASH_M: f64 = 0.05;
/// The controller's saturation of the rotation error (paper §V), rad.
pub const LEASH_RAD: f64 = 0.15;

impl InputLimits {
    /// The limits of a person's hand `hand` on a plate, moving at most `speed_m_s` and
    /// `rate_rad_s`: the hand gets as far ahead of the plate as its grip gives under its force
    /// and torque limits (beyond that the force would not grow).
    pub fn hand(hand: &HandParams, speed_m_s: f64, rate_rad_s: f64) -> InputLimits {
        InputLimits {
            speed_max_m_per_s: speed_m_s,
            rate_max_rad_per_s: rate_rad_s,
            leash_m: hand.force_max / hand.stiffness.max(1e-9),
            leash_rad: hand.torque_max / hand.rot_stiffness.max(1e-9),
        }
    }
}

/// What the person drives.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Input {
    /// Two 6-D mice moving the attractors.
    Mice(InputLimits),
    /// Their hands on the plates, the arms in teaching mode.
    Hands(InputLimits),
}

impl Input {
    /// Its limits.
    pub fn limits(&self) -> InputLimits {
        match *self {
            Input::Mice(l) | Input::Hands(l) => l,
        }
    }

    /// What the person feels through it, and how fast they know it goes.
    pub fn sense(&self) -> (Feel, SpeedLimits) {
        let l = self.limits();
        let feel = match self {
            Input::Mice(_) => Feel::Nothing,
            Input::Hands(_) => Feel::Forces,
        };
        let limits = SpeedLimits {
            lin_m_s: l.speed_max_m_per_s,
            ang_rad_s: l.rate_max_rad_per_s,
        };
        (feel, limits)
    }
}

/// An input per arm integrating the person's velocities within its limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateDevice {
    /// Per arm: the input's pose, world frame.
    poses: [(Vector3<f64>, UnitQuaternion<f64>); 2],
    /// Its limits.
    pub limits: InputLimits,
}

impl RateDevice {
    /// A device whose poses start at the hands.
    pub fn at(hands: &[HandView], limits: InputLimits) -> RateDevice {
        let at = |i: usize| {
            let h = hands.get(i).copied().unwrap_or_default();
            (h.pos, h.rot)
        };
        RateDevice {
            poses: [at(0), at(1)],
            limits,
        }
    }

    /// The inputs' poses now (the attractors, or where the hands are).
    pub fn poses(&self) -> &[(Vector3<f64>, UnitQuaternion<f64>); 2] {
        &self.poses
    }

    /// Moves each input by its rate (bounded by the limits) for `dt` s, then keeps it within
    /// the leash of the arm's hand.
    pub fn integrate(&mut self, rates: &[Rate; 2], hands: &[HandView], dt: f64) {
        let l = self.limits;
        for (i, (p, r)) in self.poses.iter_mut().enumerate() {
            let Some(h) = hands.get(i) else { continue };
            *p += bounded(rates[i].lin, l.speed_max_m_per_s) * dt;
            let d = *p - h.pos;
            if d.norm() > l.leash_m {
                *p = h.pos + d * (l.leash_m / d.norm());
            }
            let w = bounded(rates[i].ang, l.rate_max_rad_per_s) * dt;
            if w.norm() > 0.0 {
                *r = UnitQuaternion::from_scaled_axis(w) * *r;
            }
            let e = (*r * h.rot.inverse()).scaled_axis();
            if e.norm() > l.leash_rad {
                *r = UnitQuaternion::from_scaled_axis(e * (l.leash_rad / e.norm())) * h.rot;
            }
        }
    }
}

/// How an operated run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OperateEnd {
    /// The operator saw every step done at this session time, s.
    Finished(f64),
    /// The robot's safety reflex stopped it at this time, s.
    Reflex(Reflex, f64),
    /// What the person saw made them stop at this time, s.
    Stopped(f64),
    /// The time limit was reached.
    TimedOut,
}

/// How long the run goes on after the operator's last step, s (the recording's tail).
pub const SETTLE_S: f64 = 0.5;

/// Runs `session` (arms without policies) with `operator` on `input` for at most `limit_s`;
/// `watch` sees every observation and returns true to stop (a failure the person sees). With
/// [`Input::Hands`] the person takes hold of both plates when the run starts and lets go once
/// they have seen the last step done.
pub fn operate(
    session: &mut Session,
    operator: &mut Operator,
    input: Input,
    limit_s: f64,
    mut watch: impl FnMut(&Observation) -> bool,
) -> Result<(SessionResult, OperateEnd), MjError> {
    let hands = matches!(input, Input::Hands(_));
    if hands {
        let poses: Vec<_> = session
            .plant()
            .states()
            .iter()
            .map(|s| (s.pos, s.rot))
            .collect();
        for (arm, (pos, rot)) in poses.into_iter().enumerate().take(2) {
            session.teacher.push(Action {
                arm,
                start_s: 0.0,
                end_s: UNTIL_RELEASED,
                kind: ActionKind::Guide { pos, rot },
            });
        }
    }
    // The device starts where the hands are when the run starts (set at its first step).
    let mut device: Option<RateDevice> = None;
    let mut end = OperateEnd::TimedOut;
    let mut last_t = 0.0;
    let result = session.run_with(|obs, teacher, world| {
        let t = obs.t_s;
        if let Some(r) = obs.reflex {
            end = OperateEnd::Reflex(r, t);
            return Flow::Stop;
        }
        if watch(obs) {
            end = OperateEnd::Stopped(t);
            return Flow::Stop;
        }
        let rates = operator.rates(obs);
        let device = device.get_or_insert_with(|| RateDevice::at(&obs.hands, input.limits()));
        device.integrate(&rates, &obs.hands, t - last_t);
        last_t = t;
        for (i, (p, r)) in device.poses().iter().enumerate() {
            if hands {
                teacher.guide(i, t, *p, *r);
            } else {
                world.set_attractor(i, *p, *r);
            }
        }
        if let Some(f) = operator.finished_at_s() {
            if hands {
                for i in 0..2 {
                    teacher.release(i, t);
                }
            }
            if t - f >= SETTLE_S {
                end = OperateEnd::Finished(f);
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
