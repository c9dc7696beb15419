//! Joint-space limits as on the real robot: torque limits, the torque-rate limit, and a
//! repulsion that keeps the joints away from their position limits.

use crate::robot::panda;
use crate::robot::{Vector7, ARM_DOF};

/// Joint-space limits of one arm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct JointLimits {
    /// |τ_i| ≤ torque_max_i, Nm (87 for joints 1–4, 12 for 5–7, Franka docs).
    pub torque_max: [f64; ARM_DOF],
    /// |dτ/dt| ≤ torque_rate_max, Nm/s (1000 Nm/s, i.e. 1 Nm per 1 ms cycle, Franka docs).
    pub torque_rate_max: f64,
    /// Position limits [min, max], rad.
    pub q_range: [[f64; 2]; ARM_DOF],
    /// Width of the band inside each position limit where the repulsion acts, rad.
    pub repulsion_margin: f64,
    /// Repulsion τ = gain · (exp(d / length) − 1) for a depth d into the band, Nm.
    pub repulsion_gain: f64,
    /// Length scale of the exponential, rad.
    pub repulsion_length: f64,
    /// Cap on the repulsion torque, Nm.
    pub repulsion_max: f64,
}

impl Default for JointLimits {
    /// The repulsion constants are those of the authors' bimanual controller (4 Nm gain,
    /// 0.05 rad length, 5 Nm cap; the authors' franka_bimanual_controllers), acting within 0.1 rad of a limit.
    fn default() -> JointLimits {
        JointLimits {
            torque_max: panda::TORQUE_MAX,
            torque_rate_max: panda::TORQUE_RATE_MAX,
            q_range: panda::JOINT_RANGE,
            repulsion_margin: 0.1,
            repulsion_gain: 4.0,
            repulsion_length: 0.05,
            repulsion_max: 5.0,
        }
    }
}

/// Torques pushing each joint out of the band near its position limits (0 outside the band).
pub fn joint_limit_repulsion(q: &Vector7, limits: &JointLimits) -> Vector7 {
    Vector7::from_fn(|i, _| {
        let [lo, hi] = limits.q_range[i];
        let push = |depth: f64| {
            if depth <= 0.0 {
                0.0
            } else {
                (limits.repulsion_gain * ((depth / limits.repulsion_length).exp() - 1.0))
                    .min(limits.repulsion_max)
            }
        };
        push(lo + limits.repulsion_margin - q[i]) - push(q[i] - (hi - limits.repulsion_margin))
    })
}

/// Clamps a torque to the joint torque limits.
pub fn clamp_torque(tau: &Vector7, limits: &JointLimits) -> Vector7 {
    Vector7::from_fn(|i, _| tau[i].clamp(-limits.torque_max[i], limits.torque_max[i]))
}

/// The torque-rate limiter: the commanded torque moves towards the requested one by at most
/// `torque_rate_max · dt` per step, like franka_ros' `saturateTorqueRate`. It acts on the
/// full commanded torque, gravity included; it starts from the first request (the robot is
/// assumed to be holding itself already).
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueRateLimiter {
    last: Option<Vector7>,
}

impl TorqueRateLimiter {
    /// A limiter with no previous torque: the first request passes unchanged.
    pub fn new() -> TorqueRateLimiter {
        TorqueRateLimiter { last: None }
    }

    /// Limits `tau` against the previous output; `dt` is the control period, s.
    pub fn apply(&mut self, tau: &Vector7, dt: f64, limits: &JointLimits) -> Vector7 {
        let out = match self.last {
            None => *tau,
            Some(last) => {
                let step = limits.torque_rate_max * dt;
                // A step within the limit passes exactly (last + (τ − last) is not always τ
                // in floating point, and would read as the limiter acting).
                Vector7::from_fn(|i, _| {
                    let d = tau[i] - last[i];
                    if d.abs() <= step {
                        tau[i]
                    } else {
                        last[i] + step.copysign(d)
                    }
                })
            }
        };
        self.last = Some(out);
        out
    }

    /// Forgets the previous torque (after a reset of the simulation).
    pub fn reset(&mut self) {
        self.last = None;
    }
}

impl Default for TorqueRateLimiter {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repulsion_is_zero_inside_and_pushes_away_from_each_limit() {
        let l = JointLimits::default();
        let mid = Vector7::from_fn(|i, _| 0.5 * (l.q_range[i][0] + l.q_range[i][1]));
        assert_eq!(joint_limit_repulsion(&mid, &l), Vector7::zeros());
        let mut near_low = mid;
        near_low[3] = l.q_range[3][0] + 0.02;
        let t = joint_limit_repulsion(&near_low, &l);
        assert!(t[3] > 0.0 && t[3] <= l.repulsion_max);
        let mut near_high = mid;
        near_high[5] = l.q_range[5][1] - 0.01;
        assert!(joint_limit_repulsion(&near_high, &l)[5] < 0.0);
    }

    #[test]
    fn rate_limiter_moves_at_most_one_newton_metre_per_millisecond() {
        let l = JointLimits::default();
        let mut lim = TorqueRateLimiter::new();
        let first = lim.apply(&Vector7::repeat(5.0), 1e-3, &l);
        assert_eq!(first, Vector7::repeat(5.0));
        let next = lim.apply(&Vector7::repeat(50.0), 1e-3, &l);
        assert!((next - Vector7::repeat(6.0)).norm() < 1e-12);
        let back = lim.apply(&Vector7::repeat(5.5), 1e-3, &l);
        assert!((back - Vector7::repeat(5.5)).norm() < 1e-12);
        // A request within one step of the last torque passes bit for bit: the controller
        // reports the limiter as acting only when it changed something.
        let odd = Vector7::repeat(5.5 + 0.1 + 0.2);
        assert_eq!(lim.apply(&odd, 1e-3, &l), odd);
    }
}
