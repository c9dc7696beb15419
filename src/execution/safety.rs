//! The safety bounds of every control cycle, measured where they are made: [`SafetyPeaks`]
//! keeps, per arm, the worst values of what the paper and the Panda bound — the impedance
//! law's spring force |K Δx| and torque (F_max, τ_max: eq. 14, derived at ẋ = 0, ẍ = 0), the
//! coupling spring (§IV-E), the end-effector speed outside the teacher's pushes (v_max, eq. 9),
//! the joint torques sent and their rate (the Panda's datasheet) — and, beside them, what
//! they do not bound but a reader wants to see: the damping force, the total wrench with its
//! damping share, the torque the law *demanded* before the clamp and the rate limiter, and in
//! how many cycles each of those acted. The [`Cycle`](super::Cycle) updates it at every step
//! (1 kHz, not the logged rate), so a check over a run's peaks is a check over every cycle of
//! it. Nothing is allocated.

use nalgebra::{Vector3, Vector6};

use crate::control::stiffness::Saturation;
use crate::robot::Vector7;

/// One arm's worst values over some control cycles.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SafetyPeaks {
    /// Control cycles observed.
    pub cycles: u64,
    /// Of them, cycles while the teacher's hand pushed on the end-effector (excluded from the
    /// speed and total-force peaks: a person may drag the arm faster than the policy moves it).
    pub pushed_cycles: u64,
    /// How the law saturated the displacement (which form of the spring bound applies).
    pub saturation: Saturation,
    /// max |K Δx|, N: the translational spring force, every cycle.
    pub spring_force_n: f64,
    /// When, s (simulation time).
    pub spring_force_t_s: f64,
    /// max over cycles and axes of |(K Δx)_i|, N: the spring force per Cartesian direction.
    pub spring_force_axis_n: f64,
    /// max |K_r Δθ|, Nm: the rotational spring torque.
    pub spring_torque_nm: f64,
    /// max over axes of |(K_r Δθ)_i|, Nm.
    pub spring_torque_axis_nm: f64,
    /// max |K_c e|, N: the coupling spring on this end-effector (0 without coupling).
    pub coupling_spring_n: f64,
    /// max |D ẋ|, N, outside pushes: the damping force (not bounded by the paper).
    pub damping_force_n: f64,
    /// max |K Δx − D ẋ|, N, outside pushes: the total translational force of the law.
    pub total_force_n: f64,
    /// When, s.
    pub total_force_t_s: f64,
    /// |D ẋ| at that cycle, N: how much of the total's peak is damping.
    pub total_force_damping_n: f64,
    /// max over cycles and joints of |τ_i| / τ_max_i for the torque *sent* (≤ 1 within the
    /// Panda's limits).
    pub torque_ratio: f64,
    /// The same for the torque the law demanded before the clamp.
    pub torque_demand_ratio: f64,
    /// Cycles in which the torque clamp changed the demand.
    pub torque_clamp_cycles: u64,
    /// max over cycles and joints of |τ_i(k) − τ_i(k−1)| of the torque sent, Nm per cycle.
    pub torque_step_nm: f64,
    /// max over cycles and joints of |τ_demand,i(k) − τ_i(k−1)|, Nm per cycle: the step the
    /// law asked for from the torque last sent.
    pub torque_demand_step_nm: f64,
    /// Cycles in which the rate limiter changed the clamped torque.
    pub rate_clamp_cycles: u64,
    /// The control period, s (to read the steps as rates).
    pub dt_s: f64,
    /// max end-effector translational speed outside pushes, m/s.
    pub ee_speed_m_per_s: f64,
    /// When, s.
    pub ee_speed_t_s: f64,
    /// The controller's v_max (eq. 9), m/s, the bound the speed is checked against.
    pub v_max_m_per_s: f64,
    /// The controller's F_max (eq. 14), N.
    pub f_max_n: f64,
    /// The controller's Cartesian τ_max (eq. 14, rotation), Nm.
    pub tau_max_nm: f64,
    /// The coupling spring's bound, N (0 when the arms are not coupled).
    pub coupling_f_max_n: f64,
}

impl Default for SafetyPeaks {
    fn default() -> Self {
        SafetyPeaks {
            cycles: 0,
            pushed_cycles: 0,
            saturation: Saturation::Norm,
            spring_force_n: 0.0,
            spring_force_t_s: 0.0,
            spring_force_axis_n: 0.0,
            spring_torque_nm: 0.0,
            spring_torque_axis_nm: 0.0,
            coupling_spring_n: 0.0,
            damping_force_n: 0.0,
            total_force_n: 0.0,
            total_force_t_s: 0.0,
            total_force_damping_n: 0.0,
            torque_ratio: 0.0,
            torque_demand_ratio: 0.0,
            torque_clamp_cycles: 0,
            torque_step_nm: 0.0,
            torque_demand_step_nm: 0.0,
            rate_clamp_cycles: 0,
            dt_s: 0.0,
            ee_speed_m_per_s: 0.0,
            ee_speed_t_s: 0.0,
            v_max_m_per_s: 0.0,
            f_max_n: 0.0,
            tau_max_nm: 0.0,
            coupling_f_max_n: 0.0,
        }
    }
}

/// The bounds a cycle's values are measured against (the controller's own).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleBounds {
    /// v_max, m/s.
    pub v_max_m_per_s: f64,
    /// F_max, N.
    pub f_max_n: f64,
    /// Cartesian τ_max, Nm.
    pub tau_max_nm: f64,
    /// The coupling's F_max, N (0: not coupled).
    pub coupling_f_max_n: f64,
    /// How the law saturates.
    pub saturation: Saturation,
}

/// What one cycle commanded and saw on one arm.
pub struct CycleSample<'a> {
    /// Simulation time, s.
    pub t_s: f64,
    /// Control period, s.
    pub dt_s: f64,
    /// The torque sent, Nm.
    pub tau: &'a Vector7,
    /// The torque the law demanded before the clamp and the rate limiter, Nm.
    pub demand: &'a Vector7,
    /// Whether the clamp acted.
    pub torque_clamped: bool,
    /// Whether the rate limiter acted.
    pub rate_clamped: bool,
    /// The torque sent the cycle before, if any, Nm.
    pub previous_tau: Option<&'a Vector7>,
    /// The Panda's torque limits, Nm.
    pub torque_max: &'a [f64; 7],
    /// The law's spring wrench K Δx, [N; Nm].
    pub spring: &'a Vector6<f64>,
    /// The law's damping wrench D ẋ, [N; Nm].
    pub damping: &'a Vector6<f64>,
    /// The coupling spring on this end-effector, N.
    pub coupling_spring: &'a Vector3<f64>,
    /// The end-effector twist, [m/s; rad/s].
    pub twist: &'a Vector6<f64>,
    /// Whether the teacher's hand pushed on this end-effector in this cycle.
    pub pushed: bool,
    /// The bounds.
    pub bounds: CycleBounds,
}

fn head(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn tail(v: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(v[3], v[4], v[5])
}

impl SafetyPeaks {
    /// Takes one cycle into account.
    pub fn observe(&mut self, s: &CycleSample<'_>) {
        self.cycles += 1;
        self.dt_s = s.dt_s;
        self.v_max_m_per_s = s.bounds.v_max_m_per_s;
        self.f_max_n = s.bounds.f_max_n;
        self.tau_max_nm = s.bounds.tau_max_nm;
        self.coupling_f_max_n = s.bounds.coupling_f_max_n;
        self.saturation = s.bounds.saturation;
        for i in 0..7 {
            self.torque_ratio = self.torque_ratio.max(s.tau[i].abs() / s.torque_max[i]);
            self.torque_demand_ratio = self
                .torque_demand_ratio
                .max(s.demand[i].abs() / s.torque_max[i]);
            if let Some(prev) = s.previous_tau {
                self.torque_step_nm = self.torque_step_nm.max((s.tau[i] - prev[i]).abs());
                self.torque_demand_step_nm =
                    self.torque_demand_step_nm.max((s.demand[i] - prev[i]).abs());
            }
        }
        self.torque_clamp_cycles += u64::from(s.torque_clamped);
        self.rate_clamp_cycles += u64::from(s.rate_clamped);
        // The spring is bounded by the law itself, pushed or not: every cycle counts.
        let spring = head(s.spring);
        if spring.norm() > self.spring_force_n {
            self.spring_force_n = spring.norm();
            self.spring_force_t_s = s.t_s;
        }
        self.spring_force_axis_n = self.spring_force_axis_n.max(spring.amax());
        let torque = tail(s.spring);
        self.spring_torque_nm = self.spring_torque_nm.max(torque.norm());
        self.spring_torque_axis_nm = self.spring_torque_axis_nm.max(torque.amax());
        self.coupling_spring_n = self.coupling_spring_n.max(s.coupling_spring.norm());
        if s.pushed {
            self.pushed_cycles += 1;
            return;
        }
        let speed = head(s.twist).norm();
        if speed > self.ee_speed_m_per_s {
            self.ee_speed_m_per_s = speed;
            self.ee_speed_t_s = s.t_s;
        }
        let damping = head(s.damping).norm();
        self.damping_force_n = self.damping_force_n.max(damping);
        let total = (spring - head(s.damping)).norm();
        if total > self.total_force_n {
            self.total_force_n = total;
            self.total_force_t_s = s.t_s;
            self.total_force_damping_n = damping;
        }
    }

    /// The worst of two sets of peaks (e.g. of two runs). The bounds are the tighter ones.
    pub fn worst(self, other: SafetyPeaks) -> SafetyPeaks {
        let pick = |a: (f64, f64), b: (f64, f64)| if b.0 > a.0 { b } else { a };
        let (spring, spring_t) = pick(
            (self.spring_force_n, self.spring_force_t_s),
            (other.spring_force_n, other.spring_force_t_s),
        );
        let (speed, speed_t) = pick(
            (self.ee_speed_m_per_s, self.ee_speed_t_s),
            (other.ee_speed_m_per_s, other.ee_speed_t_s),
        );
        let (total, total_at) = if other.total_force_n > self.total_force_n {
            (other.total_force_n, (other.total_force_t_s, other.total_force_damping_n))
        } else {
            (self.total_force_n, (self.total_force_t_s, self.total_force_damping_n))
        };
        // A set of peaks over no cycle carries no bounds.
        let bound = |a: f64, b: f64| match (self.cycles, other.cycles) {
            (0, _) => b,
            (_, 0) => a,
            _ => a.min(b),
        };
        SafetyPeaks {
            cycles: self.cycles + other.cycles,
            pushed_cycles: self.pushed_cycles + other.pushed_cycles,
            saturation: if self.cycles > 0 {
                self.saturation
            } else {
                other.saturation
            },
            spring_force_n: spring,
            spring_force_t_s: spring_t,
            spring_force_axis_n: self.spring_force_axis_n.max(other.spring_force_axis_n),
            spring_torque_nm: self.spring_torque_nm.max(other.spring_torque_nm),
            spring_torque_axis_nm: self.spring_torque_axis_nm.max(other.spring_torque_axis_nm),
            coupling_spring_n: self.coupling_spring_n.max(other.coupling_spring_n),
            damping_force_n: self.damping_force_n.max(other.damping_force_n),
            total_force_n: total,
            total_force_t_s: total_at.0,
            total_force_damping_n: total_at.1,
            torque_ratio: self.torque_ratio.max(other.torque_ratio),
            torque_demand_ratio: self.torque_demand_ratio.max(other.torque_demand_ratio),
            torque_clamp_cycles: self.torque_clamp_cycles + other.torque_clamp_cycles,
            torque_step_nm: self.torque_step_nm.max(other.torque_step_nm),
            torque_demand_step_nm: self.torque_demand_step_nm.max(other.torque_demand_step_nm),
            rate_clamp_cycles: self.rate_clamp_cycles + other.rate_clamp_cycles,
            dt_s: bound(self.dt_s, other.dt_s),
            ee_speed_m_per_s: speed,
            ee_speed_t_s: speed_t,
            v_max_m_per_s: bound(self.v_max_m_per_s, other.v_max_m_per_s),
            f_max_n: bound(self.f_max_n, other.f_max_n),
            tau_max_nm: bound(self.tau_max_nm, other.tau_max_nm),
            coupling_f_max_n: self.coupling_f_max_n.max(other.coupling_f_max_n),
        }
    }

    /// The torque rate sent, Nm/ms.
    pub fn torque_rate_nm_per_ms(&self) -> f64 {
        self.per_ms(self.torque_step_nm)
    }

    /// The torque rate demanded, Nm/ms.
    pub fn torque_demand_rate_nm_per_ms(&self) -> f64 {
        self.per_ms(self.torque_demand_step_nm)
    }

    fn per_ms(&self, step: f64) -> f64 {
        if self.dt_s > 0.0 {
            step / (self.dt_s * 1e3)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: [f64; 7] = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];

    struct Inputs {
        tau: Vector7,
        demand: Vector7,
        spring: Vector6<f64>,
        damping: Vector6<f64>,
        coupling: Vector3<f64>,
        twist: Vector6<f64>,
    }

    fn sample<'a>(x: &'a Inputs, prev: Option<&'a Vector7>, pushed: bool) -> CycleSample<'a> {
        CycleSample {
            t_s: 1.0,
            dt_s: 0.001,
            tau: &x.tau,
            demand: &x.demand,
            torque_clamped: x.demand != x.tau,
            rate_clamped: false,
            previous_tau: prev,
            torque_max: &LIMITS,
            spring: &x.spring,
            damping: &x.damping,
            coupling_spring: &x.coupling,
            twist: &x.twist,
            pushed,
            bounds: CycleBounds {
                v_max_m_per_s: 0.6,
                f_max_n: 30.0,
                tau_max_nm: 4.5,
                coupling_f_max_n: 40.0,
                saturation: Saturation::Norm,
            },
        }
    }

    #[test]
    fn peaks_are_the_worst_cycle_and_pushes_do_not_count_for_speed_and_total_force() {
        let mut p = SafetyPeaks::default();
        let a = Inputs {
            tau: Vector7::from_column_slice(&[10.0, 0.0, 0.0, 0.0, 6.0, 0.0, 0.0]),
            demand: Vector7::from_column_slice(&[10.0, 0.0, 0.0, 0.0, 18.0, 0.0, 0.0]),
            spring: Vector6::new(3.0, 4.0, 0.0, 1.0, 0.0, 0.0),
            damping: Vector6::new(0.0, -4.0, 0.0, 0.0, 0.0, 0.0),
            coupling: Vector3::new(0.0, 2.0, 0.0),
            twist: Vector6::new(0.0, 0.3, 0.4, 5.0, 0.0, 0.0),
        };
        p.observe(&sample(&a, None, false));
        let b = Inputs {
            tau: Vector7::from_column_slice(&[10.5, 0.0, 0.0, 0.0, 6.0, 0.0, -0.25]),
            demand: Vector7::from_column_slice(&[10.5, 0.0, 0.0, 0.0, 6.0, 0.0, -0.25]),
            spring: a.spring * 2.0,
            damping: a.damping * 10.0,
            coupling: a.coupling,
            twist: a.twist * 10.0,
        };
        p.observe(&sample(&b, Some(&a.tau), true));
        assert_eq!((p.cycles, p.pushed_cycles), (2, 1));
        // Joint 5: 6 of 12 Nm sent, 18 of 12 demanded (the clamp acted once).
        assert!((p.torque_ratio - 0.5).abs() < 1e-12);
        assert!((p.torque_demand_ratio - 1.5).abs() < 1e-12);
        assert_eq!(p.torque_clamp_cycles, 1);
        assert!((p.torque_rate_nm_per_ms() - 0.5).abs() < 1e-12);
        // The spring counts in the pushed cycle too: |(6, 8, 0)| = 10 N, 8 N along y.
        assert!((p.spring_force_n - 10.0).abs() < 1e-12);
        assert!((p.spring_force_axis_n - 8.0).abs() < 1e-12);
        assert!((p.spring_torque_nm - 2.0).abs() < 1e-12);
        // The pushed cycle's 5 m/s and damping are not the policy's; the total of the first
        // cycle is |(3, 8, 0)|, of which 4 N is damping.
        assert!((p.ee_speed_m_per_s - 0.5).abs() < 1e-12);
        assert!((p.total_force_n - 73f64.sqrt()).abs() < 1e-12);
        assert!((p.total_force_damping_n - 4.0).abs() < 1e-12);
        assert!((p.coupling_spring_n - 2.0).abs() < 1e-12);
        let q = SafetyPeaks {
            cycles: 1,
            spring_force_n: 12.0,
            f_max_n: 20.0,
            ..SafetyPeaks::default()
        };
        let worst = p.worst(q);
        assert_eq!(worst.spring_force_n, 12.0);
        assert_eq!(worst.f_max_n, 20.0);
        assert_eq!(worst.ee_speed_m_per_s, 0.5);
        assert_eq!(worst.cycles, 3);
        // Peaks over no cycle do not tighten the bounds.
        assert_eq!(p.worst(SafetyPeaks::default()).f_max_n, 30.0);
    }
}
