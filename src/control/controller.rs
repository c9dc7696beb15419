//! [`Controller`]: the per-arm law for one or two arms, plus the dual-arm coupling, torque
//! clamping and rate limiting. It holds only the rate limiters' memory; everything else is
//! computed from its inputs, with no allocation per step.

use nalgebra::{Vector3, Vector6};

use super::coupling::{coupling_forces, CouplingForces, CouplingParams};
use super::impedance::{arm_torque, ArmCommand, ArmOutput, ImpedanceParams};
use super::limits::{clamp_torque, TorqueRateLimiter};
use crate::robot::{ArmState, Vector7};

/// Coupling between arm 0 (left) and arm 1 (right) for one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingCommand {
    /// Δx_rel^des = x_r^des − x_l^des, m.
    pub desired_rel: Vector3<f64>,
    /// Regulation factor of K_c (eq. 15).
    pub beta: f64,
}

impl CouplingCommand {
    /// The coupling of two arms commanded `left` and `right`: Δx_rel^des from their goals
    /// (eq. 16), regulated by the smaller of their β (the more uncertain arm, eq. 15).
    pub fn between(left: &ArmCommand, right: &ArmCommand) -> CouplingCommand {
        CouplingCommand {
            desired_rel: right.goal_pos - left.goal_pos,
            beta: left.beta.min(right.beta),
        }
    }
}

/// What the controller sends to one arm at one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmTorque {
    /// The torque to apply: clamped to the torque limits and rate limited, Nm.
    pub tau: Vector7,
    /// What the law asked for before the clamp and the rate limiter (law and coupling), Nm.
    pub demand: Vector7,
    /// Whether the torque clamp changed the demand in this step.
    pub torque_clamped: bool,
    /// Whether the rate limiter changed the clamped torque in this step.
    pub rate_clamped: bool,
    /// The per-arm law's details (stiffness in effect, wrench, displacement).
    pub law: ArmOutput,
    /// The coupling force on this end-effector, N.
    pub coupling_force: Vector3<f64>,
    /// Its spring part K_c e, N (zero without coupling).
    pub coupling_spring: Vector3<f64>,
}

/// Controller for `n` arms (1 or 2) sharing one set of parameters.
#[derive(Debug, Clone)]
pub struct Controller {
    /// The per-arm law's parameters, the same for every arm.
    pub params: ImpedanceParams,
    /// The dual-arm coupling (eq. 16–17); a zero stiffness turns it off.
    pub coupling: CouplingParams,
    /// Control period, s.
    pub dt: f64,
    limiters: Vec<TorqueRateLimiter>,
}

impl Controller {
    /// A controller for `arms` arms with control period `dt`, s.
    pub fn new(arms: usize, params: ImpedanceParams, coupling: CouplingParams, dt: f64) -> Self {
        Controller {
            params,
            coupling,
            dt,
            limiters: vec![TorqueRateLimiter::new(); arms],
        }
    }

    /// Forget the rate limiters' memory (after a simulation reset).
    pub fn reset(&mut self) {
        self.limiters.iter_mut().for_each(TorqueRateLimiter::reset);
    }

    /// Computes the torques of every arm. With two arms and `coupling` given, eq. 16–17 are
    /// added through each arm's own Jacobian.
    pub fn compute(
        &mut self,
        states: &[ArmState],
        commands: &[ArmCommand],
        coupling: Option<&CouplingCommand>,
        out: &mut [ArmTorque],
    ) {
        let n = self.limiters.len();
        assert!(states.len() == n && commands.len() == n && out.len() == n);
        let forces = match (coupling, n) {
            (Some(c), 2) if self.coupling.stiffness > 0.0 => coupling_forces(
                &states[0],
                &states[1],
                &c.desired_rel,
                &self.coupling,
                c.beta,
            ),
            _ => CouplingForces::default(),
        };
        for i in 0..n {
            let law = arm_torque(&states[i], &commands[i], &self.params);
            let (f, spring) = match i {
                0 => (forces.left, forces.spring),
                1 => (forces.right, -forces.spring),
                _ => (Vector3::zeros(), Vector3::zeros()),
            };
            let wrench = Vector6::new(f.x, f.y, f.z, 0.0, 0.0, 0.0);
            let demand = law.tau + states[i].jac.transpose() * wrench;
            let clamped = clamp_torque(&demand, &self.params.joints);
            let tau = self.limiters[i].apply(&clamped, self.dt, &self.params.joints);
            out[i] = ArmTorque {
                tau,
                demand,
                torque_clamped: clamped != demand,
                rate_clamped: tau != clamped,
                law,
                coupling_force: f,
                coupling_spring: spring,
            };
        }
    }
}
