//! The safety bounds of every control cycle, measured where they are made: [`SafetyPeaks`]
//! keeps, per arm, the worst commanded torque against the Panda's limits, the worst torque
//! step (Nm per 1 ms cycle), and — outside the teacher's pushes — the fastest end-effector
//! speed and the largest translational force of the impedance law. The [`Cycle`](super::Cycle)
//! updates it at every step (1 kHz, not the logged rate), so a check over a run's peaks is a
//! check over every cycle of it. Nothing is allocated.

use nalgebra::{Vector3, Vector6};

use crate::robot::Vector7;

/// One arm's worst values over some control cycles.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SafetyPeaks {
    /// Control cycles observed.
    pub cycles: u64,
    /// Of them, cycles while the teacher's hand pushed on the end-effector (excluded from the
    /// speed and force peaks: a person may drag the arm faster than the policy moves it).
    pub pushed_cycles: u64,
    /// max over cycles and joints of |τ_i| / τ_max_i (≤ 1 within the Panda's limits).
    pub torque_ratio: f64,
    /// max over cycles and joints of |τ_i(k) − τ_i(k−1)|, Nm per cycle of `dt_s`.
    pub torque_step_nm: f64,
    /// The control period, s (to read `torque_step_nm` as a rate).
    pub dt_s: f64,
    /// max end-effector translational speed outside pushes, m/s.
    pub ee_speed_m_per_s: f64,
    /// When, s (simulation time).
    pub ee_speed_t_s: f64,
    /// max |translational force of the impedance law| (K Δx − D ẋ) outside pushes, N.
    pub policy_force_n: f64,
    /// When, s (simulation time).
    pub policy_force_t_s: f64,
    /// The controller's v_max (eq. 9), m/s, the bound the speed is checked against.
    pub v_max_m_per_s: f64,
    /// The controller's F_max (eq. 14), N.
    pub f_max_n: f64,
}

impl Default for SafetyPeaks {
    fn default() -> Self {
        SafetyPeaks {
            cycles: 0,
            pushed_cycles: 0,
            torque_ratio: 0.0,
            torque_step_nm: 0.0,
            dt_s: 0.0,
            ee_speed_m_per_s: 0.0,
            ee_speed_t_s: f64::NAN,
            policy_force_n: 0.0,
            policy_force_t_s: f64::NAN,
            v_max_m_per_s: f64::NAN,
            f_max_n: f64::NAN,
        }
    }
}

/// What one cycle commanded and saw on one arm.
pub struct CycleSample<'a> {
    /// Simulation time, s.
    pub t_s: f64,
    /// Control period, s.
    pub dt_s: f64,
    /// The torque sent, Nm.
    pub tau: &'a Vector7,
    /// The torque sent the cycle before, if any, Nm.
    pub previous_tau: Option<&'a Vector7>,
    /// The Panda's torque limits, Nm.
    pub torque_max: &'a [f64; 7],
    /// The impedance law's task wrench, [N; Nm].
    pub wrench: &'a Vector6<f64>,
    /// The end-effector twist, [m/s; rad/s].
    pub twist: &'a Vector6<f64>,
    /// Whether the teacher's hand pushed on this end-effector in this cycle.
    pub pushed: bool,
    /// The controller's v_max, m/s, and F_max, N.
    pub v_max_m_per_s: f64,
    /// See `v_max_m_per_s`.
    pub f_max_n: f64,
}

impl SafetyPeaks {
    /// Takes one cycle into account.
    pub fn observe(&mut self, s: &CycleSample<'_>) {
        self.cycles += 1;
        self.dt_s = s.dt_s;
        self.v_max_m_per_s = s.v_max_m_per_s;
        self.f_max_n = s.f_max_n;
        for i in 0..7 {
            let ratio = s.tau[i].abs() / s.torque_max[i];
            self.torque_ratio = self.torque_ratio.max(ratio);
            if let Some(prev) = s.previous_tau {
                self.torque_step_nm = self.torque_step_nm.max((s.tau[i] - prev[i]).abs());
            }
        }
        if s.pushed {
            self.pushed_cycles += 1;
            return;
        }
        let speed = Vector3::new(s.twist[0], s.twist[1], s.twist[2]).norm();
        if speed > self.ee_speed_m_per_s {
            self.ee_speed_m_per_s = speed;
            self.ee_speed_t_s = s.t_s;
        }
        let force = Vector3::new(s.wrench[0], s.wrench[1], s.wrench[2]).norm();
        if force > self.policy_force_n {
            self.policy_force_n = force;
            self.policy_force_t_s = s.t_s;
        }
    }

    /// The worst of two sets of peaks (e.g. of two runs).
    pub fn worst(self, other: SafetyPeaks) -> SafetyPeaks {
        let (speed, speed_t) = if other.ee_speed_m_per_s > self.ee_speed_m_per_s {
            (other.ee_speed_m_per_s, other.ee_speed_t_s)
        } else {
            (self.ee_speed_m_per_s, self.ee_speed_t_s)
        };
        let (force, force_t) = if other.policy_force_n > self.policy_force_n {
            (other.policy_force_n, other.policy_force_t_s)
        } else {
            (self.policy_force_n, self.policy_force_t_s)
        };
        SafetyPeaks {
            cycles: self.cycles + other.cycles,
            pushed_cycles: self.pushed_cycles + other.pushed_cycles,
            torque_ratio: self.torque_ratio.max(other.torque_ratio),
            torque_step_nm: self.torque_step_nm.max(other.torque_step_nm),
            dt_s: if self.cycles > 0 {
                self.dt_s
            } else {
                other.dt_s
            },
            ee_speed_m_per_s: speed,
            ee_speed_t_s: speed_t,
            policy_force_n: force,
            policy_force_t_s: force_t,
            v_max_m_per_s: self.v_max_m_per_s.min(other.v_max_m_per_s),
            f_max_n: self.f_max_n.min(other.f_max_n),
        }
    }

    /// The torque rate, Nm/ms.
    pub fn torque_rate_nm_per_ms(&self) -> f64 {
        if self.dt_s > 0.0 {
            self.torque_step_nm / (self.dt_s * 1e3)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample<'a>(
        tau: &'a Vector7,
        prev: Option<&'a Vector7>,
        wrench: &'a Vector6<f64>,
        twist: &'a Vector6<f64>,
        pushed: bool,
    ) -> CycleSample<'a> {
        const LIMITS: [f64; 7] = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];
        CycleSample {
            t_s: 1.0,
            dt_s: 0.001,
            tau,
            previous_tau: prev,
            torque_max: &LIMITS,
            wrench,
            twist,
            pushed,
            v_max_m_per_s: 0.6,
            f_max_n: 30.0,
        }
    }

    #[test]
    fn peaks_are_the_worst_cycle_and_pushes_do_not_count_for_speed_and_force() {
        let mut p = SafetyPeaks::default();
        let a = Vector7::from_column_slice(&[10.0, 0.0, 0.0, 0.0, 6.0, 0.0, 0.0]);
        let b = Vector7::from_column_slice(&[10.5, 0.0, 0.0, 0.0, 6.0, 0.0, -0.25]);
        let w = Vector6::new(3.0, 4.0, 0.0, 9.0, 9.0, 9.0);
        let v = Vector6::new(0.0, 0.3, 0.4, 5.0, 0.0, 0.0);
        p.observe(&sample(&a, None, &w, &v, false));
        let (w2, v2) = (w * 10.0, v * 10.0);
        p.observe(&sample(&b, Some(&a), &w2, &v2, true));
        assert_eq!(p.cycles, 2);
        assert_eq!(p.pushed_cycles, 1);
        // Joint 5: 6 of 12 Nm is the largest fraction.
        assert!((p.torque_ratio - 0.5).abs() < 1e-12);
        assert!((p.torque_step_nm - 0.5).abs() < 1e-12);
        assert!((p.torque_rate_nm_per_ms() - 0.5).abs() < 1e-12);
        // The pushed cycle's 5 m/s and 50 N are not the policy's.
        assert!((p.ee_speed_m_per_s - 0.5).abs() < 1e-12);
        assert!((p.policy_force_n - 5.0).abs() < 1e-12);
        let q = SafetyPeaks {
            policy_force_n: 7.0,
            ..SafetyPeaks::default()
        };
        let worst = p.worst(q);
        assert_eq!(worst.policy_force_n, 7.0);
        assert_eq!(worst.ee_speed_m_per_s, 0.5);
        assert_eq!(worst.cycles, 2);
    }
}
