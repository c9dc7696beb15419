//! The controller checks' harness: the dual-Panda scene in the same control [`Cycle`] as every
//! session, a time series of each arm at the log rate, and the torque and torque-rate limits
//! counted over every control step.

use nalgebra::Vector3;

use super::params::CheckParams;
use crate::control::{ArmCommand, Controller, JointLimits};
use crate::execution::Cycle;
use crate::io::csv::Fixed;
use crate::mujoco::{MjError, Model};
use crate::robot::{panda, Side, Vector7, ARM_DOF};

/// One arm at one logged instant of a check.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CheckSample {
    /// Simulation time, s.
    pub t_s: f64,
    /// Which arm.
    pub arm: crate::robot::Side,
    /// Tool-centre-point position, m.
    pub pos: [f64; 3],
    /// Attractor, m.
    pub goal: [f64; 3],
    /// TCP speed, m/s, and angular speed, rad/s.
    pub speed_m_per_s: f64,
    /// TCP angular speed, rad/s.
    pub angular_speed_rad_per_s: f64,
    /// Mean principal translational stiffness in effect, N/m.
    pub stiffness_n_per_m: f64,
    /// The external force applied by the check (a hand), N.
    pub ext_force_n: f64,
    /// The contact force on the end-effector, N.
    pub contact_force_n: f64,
    /// The largest commanded joint torque, Nm.
    pub max_abs_tau_nm: f64,
}

crate::csv_record!(CheckSample as r {
    "t_s" => Fixed(r.t_s, 6),
    "arm" => r.arm.name(),
    "x_m" => Fixed(r.pos[0], 6),
    "y_m" => Fixed(r.pos[1], 6),
    "z_m" => Fixed(r.pos[2], 6),
    "goal_x_m" => Fixed(r.goal[0], 6),
    "goal_y_m" => Fixed(r.goal[1], 6),
    "goal_z_m" => Fixed(r.goal[2], 6),
    "speed_m_per_s" => Fixed(r.speed_m_per_s, 6),
    "angular_speed_rad_per_s" => Fixed(r.angular_speed_rad_per_s, 6),
    "stiffness_n_per_m" => Fixed(r.stiffness_n_per_m, 6),
    "ext_force_n" => Fixed(r.ext_force_n, 6),
    "contact_force_n" => Fixed(r.contact_force_n, 6),
    "max_abs_tau_nm" => Fixed(r.max_abs_tau_nm, 6),
});

/// The scene of one check, its logging and its limit counting.
pub(super) struct Harness<'m> {
    pub(super) cycle: Cycle<'m>,
    series: Vec<CheckSample>,
    log_every: usize,
    steps: usize,
    prev_tau: Vec<Option<Vector7>>,
    torque_violations: usize,
    rate_violations: usize,
    limits: JointLimits,
    ext_force: Vec<f64>,
}

/// What a check's harness counted.
pub(super) struct Counted {
    pub series: Vec<CheckSample>,
    pub torque_violations: usize,
    pub rate_violations: usize,
    pub steps: usize,
    pub safety: Vec<(crate::robot::Side, crate::execution::SafetyPeaks)>,
}

impl<'m> Harness<'m> {
    /// Both arms of `model` at the ready pose, holding it.
    pub(super) fn new(model: &'m Model, params: &CheckParams) -> Result<Harness<'m>, MjError> {
        let dt = model.timestep();
        let controller = Controller::new(2, params.impedance(), params.coupling(), dt);
        let mut cycle = Cycle::new(model, &Side::BOTH, controller).map_err(|e| match e {
            crate::robot::RobotError::Engine(e) => e,
            crate::robot::RobotError::MissingArmPart(p) => MjError::UnknownName {
                kind: p.kind,
                name: p.name,
            },
        })?;
        for i in 0..2 {
            let s = cycle.states()[i].clone();
            *cycle.command_mut(i) = ArmCommand::hold(s.pos, s.rot, Vector7::from(panda::Q_READY));
        }
        Ok(Harness {
            cycle,
            series: Vec::new(),
            log_every: ((1.0 / params.log_rate_hz) / dt).round().max(1.0) as usize,
            steps: 0,
            prev_tau: vec![None; 2],
            torque_violations: 0,
            rate_violations: 0,
            limits: params.impedance().joints,
            ext_force: vec![0.0; 2],
        })
    }

    /// The hand's force on arm `arm`, N (world frame), until changed.
    pub(super) fn set_ee_force(&mut self, arm: usize, f: Vector3<f64>) {
        self.cycle.set_ee_wrench(arm, f, Vector3::zeros());
        self.ext_force[arm] = f.norm();
    }

    /// The contact force on arm `i`'s end-effector, N.
    pub(super) fn ee_contact_force(&self, i: usize) -> Vector3<f64> {
        self.cycle.plant().ee_contact_force(i)
    }

    /// Runs `duration` seconds of control cycles.
    pub(super) fn run(&mut self, duration: f64) -> Result<(), MjError> {
        let n = (duration / self.cycle.dt()).round() as usize;
        for _ in 0..n {
            self.cycle.step()?;
            self.steps += 1;
            self.count_limits();
            if self.steps.is_multiple_of(self.log_every) {
                self.log();
            }
        }
        Ok(())
    }

    fn count_limits(&mut self) {
        let step = self.limits.torque_rate_max * self.cycle.dt();
        for (i, t) in self.cycle.torques().iter().enumerate() {
            // 1e-9 Nm of slack for the round-off of the clamp itself.
            if (0..ARM_DOF).any(|j| t.tau[j].abs() > self.limits.torque_max[j] + 1e-9) {
                self.torque_violations += 1;
            }
            if let Some(prev) = self.prev_tau[i] {
                if (t.tau - prev).amax() > step + 1e-9 {
                    self.rate_violations += 1;
                }
            }
            self.prev_tau[i] = Some(t.tau);
        }
    }

    fn log(&mut self) {
        let t = self.cycle.time();
        for i in 0..2 {
            let s = &self.cycle.states()[i];
            let tq = &self.cycle.torques()[i];
            self.series.push(CheckSample {
                t_s: t,
                arm: Side::BOTH[i],
                pos: s.pos.into(),
                goal: self.cycle.command(i).goal_pos.into(),
                speed_m_per_s: s.twist.fixed_rows::<3>(0).norm(),
                angular_speed_rad_per_s: s.twist.fixed_rows::<3>(3).norm(),
                stiffness_n_per_m: tq.law.stiffness_linear.trace() / 3.0,
                ext_force_n: self.ext_force[i],
                contact_force_n: self.ee_contact_force(i).norm(),
                max_abs_tau_nm: tq.tau.amax(),
            });
        }
    }

    /// What was logged and counted.
    pub(super) fn finish(mut self) -> Counted {
        Counted {
            safety: self.cycle.take_safety(),
            series: self.series,
            torque_violations: self.torque_violations,
            rate_violations: self.rate_violations,
            steps: self.steps,
        }
    }
}
