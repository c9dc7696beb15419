//! The per-arm 6-D Cartesian impedance law (paper eq. 7):
//! τ = Jᵀ (K Δx − D ẋ) + τ_null + τ_joint-limits + qfrc_bias,
//! with K saturated (eq. 14) and regulated (eq. 15), Δx saturated (eq. 9), and the posture
//! spring projected into the dynamically consistent nullspace.

use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector6};

use super::limits::{joint_limit_repulsion, JointLimits};
use super::pose_error::orientation_error;
use super::stiffness::{
    inertia_aware_damping, saturate_displacement, Principal, SafetyLimits, PAPER_STIFFNESS_ANGULAR,
    PAPER_STIFFNESS_LINEAR,
};
use crate::robot::{ArmState, Matrix7, Vector7};

/// How the damping matrix is designed from the stiffness.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum DampingDesign {
    /// The paper's D = R · 2 K̃^{1/2} · Rᵀ (§IV-C): critical for a unit mass.
    Paper,
    /// Critical damping with respect to the Cartesian inertia Λ, by the factorization design,
    /// with damping ratio `zeta`. Translation and rotation use the diagonal blocks of Λ.
    InertiaAware {
        /// Damping ratio, dimensionless (1: critical).
        zeta: f64,
    },
}

/// The joint posture spring–damper acting in the nullspace of the task.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NullspaceParams {
    /// Nm/rad. 10 as in the authors' `home()` (the authors' SIMPLe code).
    pub stiffness: f64,
    /// Nm·s/rad. 2√k as in franka_ros' example controller.
    pub damping: f64,
}

impl Default for NullspaceParams {
    fn default() -> NullspaceParams {
        NullspaceParams {
            stiffness: 10.0,
            damping: 2.0 * 10f64.sqrt(),
        }
    }
}

/// Everything the per-arm law needs besides the state and the command.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ImpedanceParams {
    /// Speed and force bounds that saturate Δx (eq. 9) and K (eq. 14).
    pub limits: SafetyLimits,
    /// How D follows from K: the paper's design by default.
    pub damping: DampingDesign,
    /// The posture spring in the nullspace.
    pub nullspace: NullspaceParams,
    /// Torque and torque-rate limits (applied by the controller) and the repulsion from the
    /// position limits (added here).
    pub joints: JointLimits,
}

impl Default for ImpedanceParams {
    fn default() -> ImpedanceParams {
        ImpedanceParams {
            limits: SafetyLimits::default(),
            damping: DampingDesign::Paper,
            nullspace: NullspaceParams::default(),
            joints: JointLimits::default(),
        }
    }
}

/// Impedance control, or kinesthetic teaching (K = D = 0, gravity compensation only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Mode {
    /// The full law: the arm is pulled to the attractor.
    Impedance,
    /// Gravity compensation only, so that the teacher can move the arm freely.
    Teaching,
}

/// What the policy asks of one arm at this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmCommand {
    /// Impedance or teaching.
    pub mode: Mode,
    /// Attractor position, world frame, m.
    pub goal_pos: Vector3<f64>,
    /// Attractor orientation, world frame.
    pub goal_rot: UnitQuaternion<f64>,
    /// Nominal translational stiffness K (symmetric PSD), N/m, before saturation and regulation.
    pub stiffness_linear: Matrix3<f64>,
    /// Nominal rotational stiffness, Nm/rad.
    pub stiffness_angular: Matrix3<f64>,
    /// Eq. 15's factor β ∈ [0, 1] from the policy's uncertainty (1: no regulation).
    pub beta: f64,
    /// Posture the nullspace spring pulls towards, rad.
    pub q_null: Vector7,
}

impl ArmCommand {
    /// Hold `pose` with the paper's stiffness (600 N/m, 30 Nm/rad), posture `q_null`.
    pub fn hold(pos: Vector3<f64>, rot: UnitQuaternion<f64>, q_null: Vector7) -> ArmCommand {
        ArmCommand {
            mode: Mode::Impedance,
            goal_pos: pos,
            goal_rot: rot,
            stiffness_linear: Matrix3::identity() * PAPER_STIFFNESS_LINEAR,
            stiffness_angular: Matrix3::identity() * PAPER_STIFFNESS_ANGULAR,
            beta: 1.0,
            q_null,
        }
    }

    /// Teaching mode: the arm only compensates gravity.
    pub fn teaching(state: &ArmState) -> ArmCommand {
        ArmCommand {
            mode: Mode::Teaching,
            ..ArmCommand::hold(state.pos, state.rot, state.q)
        }
    }
}

/// The result of the law for one arm, before torque clamping and rate limiting.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ArmOutput {
    /// Joint torque, gravity compensation included, Nm.
    pub tau: Vector7,
    /// Task wrench F = K Δx − D ẋ, [N; Nm].
    pub wrench: Vector6<f64>,
    /// The displacement after saturation, [m; rad].
    pub displacement: Vector6<f64>,
    /// The translational stiffness in effect (after saturation and regulation), N/m.
    pub stiffness_linear: Matrix3<f64>,
    /// The rotational stiffness in effect, Nm/rad.
    pub stiffness_angular: Matrix3<f64>,
}

/// The applied stiffness of one block: eq. 14, then eq. 15.
fn effective(k: &Matrix3<f64>, limits: &super::stiffness::BlockLimits, beta: f64) -> Principal {
    Principal::of(k).saturated(limits).scaled(beta)
}

fn block_damping(k: &Principal, lambda_block: Matrix3<f64>, design: DampingDesign) -> Matrix3<f64> {
    match design {
        DampingDesign::Paper => k.paper_damping(),
        DampingDesign::InertiaAware { zeta } => {
            inertia_aware_damping(&lambda_block, &k.matrix(), zeta)
        }
    }
}

/// The dynamically consistent nullspace projector Nᵀ = I − Jᵀ J̄ᵀ with J̄ = M⁻¹ Jᵀ Λ: torques
/// through it produce no task-space acceleration.
pub fn nullspace_projector(state: &ArmState) -> Matrix7 {
    // J M⁻¹ = (M⁻¹ Jᵀ)ᵀ, M being symmetric.
    let jbar_t = state.lambda * state.minv_jt.transpose();
    Matrix7::identity() - state.jac.transpose() * jbar_t
}

/// The per-arm law. Pure: no state, no allocation.
pub fn arm_torque(state: &ArmState, cmd: &ArmCommand, params: &ImpedanceParams) -> ArmOutput {
    if cmd.mode == Mode::Teaching {
        return ArmOutput {
            tau: state.bias,
            wrench: Vector6::zeros(),
            displacement: Vector6::zeros(),
            stiffness_linear: Matrix3::zeros(),
            stiffness_angular: Matrix3::zeros(),
        };
    }
    let k_lin = effective(&cmd.stiffness_linear, &params.limits.linear, cmd.beta);
    let k_ang = effective(&cmd.stiffness_angular, &params.limits.angular, cmd.beta);
    let lambda_lin = state.lambda.fixed_view::<3, 3>(0, 0).into_owned();
    let lambda_ang = state.lambda.fixed_view::<3, 3>(3, 3).into_owned();
    let d_lin = block_damping(&k_lin, lambda_lin, params.damping);
    let d_ang = block_damping(&k_ang, lambda_ang, params.damping);
    let (kl, ka) = (k_lin.matrix(), k_ang.matrix());

    let dx_lin = saturate_displacement(
        &(cmd.goal_pos - state.pos),
        &kl,
        &d_lin,
        params.limits.linear.v_max,
    );
    let dx_ang = saturate_displacement(
        &orientation_error(&cmd.goal_rot, &state.rot),
        &ka,
        &d_ang,
        params.limits.angular.v_max,
    );
    let v = state.twist.fixed_rows::<3>(0).into_owned();
    let w = state.twist.fixed_rows::<3>(3).into_owned();
    let f = kl * dx_lin - d_lin * v;
    let m = ka * dx_ang - d_ang * w;
    let wrench = Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);

    let posture =
        (cmd.q_null - state.q) * params.nullspace.stiffness - state.dq * params.nullspace.damping;
    let tau = state.jac.transpose() * wrench
        + nullspace_projector(state) * posture
        + joint_limit_repulsion(&state.q, &params.joints)
        + state.bias;
    ArmOutput {
        tau,
        wrench,
        displacement: Vector6::new(dx_lin.x, dx_lin.y, dx_lin.z, dx_ang.x, dx_ang.y, dx_ang.z),
        stiffness_linear: kl,
        stiffness_angular: ka,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::{derive_inertias, Matrix6x7};

    /// A made-up but physical 7-DOF state: full-rank J, SPD M.
    fn state() -> ArmState {
        let mut s = ArmState::default();
        // Entries from a hash of the index: effectively random, hence full rank.
        let hash = |k: usize| ((k as f64 * 12.9898).sin() * 43758.5453).fract();
        s.jac = Matrix6x7::from_fn(|r, c| hash(r * 7 + c + 1) - 0.5);
        s.mass = Matrix7::from_fn(|r, c| if r == c { 1.0 + 0.2 * r as f64 } else { 0.05 });
        s.q = Vector7::from_fn(|i, _| 0.1 * i as f64 - 0.3);
        s.q[3] = -1.5;
        s.q[5] = 1.5;
        s.dq = Vector7::from_fn(|i, _| 0.05 * (i as f64 - 3.0));
        s.twist = s.jac * s.dq;
        derive_inertias(&mut s);
        s
    }

    #[test]
    fn nullspace_torques_cause_no_task_acceleration() {
        let s = state();
        let n = nullspace_projector(&s);
        let tau0 = Vector7::from_fn(|i, _| (i as f64).cos());
        // ẍ = J M⁻¹ τ for τ = N τ0 must vanish. The damped Λ (ρ = 1e-3) is off by a relative
        // (ρ/a_min)² along the weakest direction a_min of J M⁻¹ Jᵀ, and so is the residual.
        let mass_inv = s.mass.try_inverse().unwrap();
        assert!((s.minv_jt - mass_inv * s.jac.transpose()).norm() < 1e-12);
        let a = s.jac * mass_inv * s.jac.transpose();
        let a_min = a.symmetric_eigenvalues().min();
        let scale = (s.jac * mass_inv).norm() * tau0.norm();
        let acc = s.jac * mass_inv * (n * tau0);
        let rho = crate::robot::LAMBDA_DAMPING;
        assert!(acc.norm() < 10.0 * (rho / a_min).powi(2) * scale, "{acc}");
        // Without damping the projection is exact.
        let exact = ArmState {
            lambda: a.try_inverse().unwrap(),
            ..s.clone()
        };
        let acc = s.jac * mass_inv * (nullspace_projector(&exact) * tau0);
        assert!(acc.norm() < 1e-9 * tau0.norm(), "{acc}");
    }

    #[test]
    fn teaching_mode_only_compensates_gravity() {
        let mut s = state();
        s.bias = Vector7::repeat(2.0);
        let out = arm_torque(&s, &ArmCommand::teaching(&s), &ImpedanceParams::default());
        assert_eq!(out.tau, s.bias);
        assert_eq!(out.stiffness_linear, Matrix3::zeros());
    }

    #[test]
    fn far_goal_gives_at_most_the_saturated_force() {
        let mut s = state();
        s.dq = Vector7::zeros();
        s.twist = Vector6::zeros();
        let params = ImpedanceParams::default();
        let cmd = ArmCommand::hold(
            s.pos + Vector3::new(1.0, 0.0, 0.0),
            s.rot * UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 2.0, 0.0)),
            s.q,
        );
        let out = arm_torque(&s, &cmd, &params);
        let f = out.wrench.fixed_rows::<3>(0).norm();
        let m = out.wrench.fixed_rows::<3>(3).norm();
        assert!((f - 30.0).abs() < 1e-9, "{f}");
        assert!((m - 4.5).abs() < 1e-9, "{m}");
        // Regulated with β = 0.25: K = 150 N/m; the displacement limit 2 v_max/√K grows, so
        // the force is K·Δx_max = 2 v_max √K = 15 N.
        let out = arm_torque(&s, &ArmCommand { beta: 0.25, ..cmd }, &params);
        let f = out.wrench.fixed_rows::<3>(0).norm();
        assert!((f - 2.0 * params.limits.linear.v_max * 150f64.sqrt()).abs() < 1e-9);
    }
}
