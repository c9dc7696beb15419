//! The per-arm 6-D Cartesian impedance law (paper eq. 7):
//! τ = Jᵀ (K Δx − D ẋ) + τ_null + τ_joint-limits + qfrc_bias,
//! with K saturated (eq. 14) and regulated (eq. 15), Δx saturated (eq. 9 and the static force
//! bound), and the posture spring projected into the task's nullspace (the authors' kinematic
//! projector by default, which adds no static force at the end-effector).

use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector6};

use super::limits::{joint_limit_repulsion, JointLimits};
use super::pose_error::orientation_error;
use super::stiffness::{
    inertia_aware_damping, saturate_displacement, Principal, SafetyLimits, Saturation,
    PAPER_STIFFNESS_ANGULAR, PAPER_STIFFNESS_LINEAR,
};
use std::cell::OnceCell;

use crate::robot::{
    damped_inverse, spd_solve, ArmState, Matrix6x7, Matrix7, TaskInertia, Vector7, LAMBDA_DAMPING,
};

/// How the damping matrix is designed from the stiffness.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum DampingDesign {
    /// The paper's D = R · 2ζ K̃^{1/2} · Rᵀ (§IV-C, where ζ = 1): critical for a unit mass at
    /// ζ = 1. The authors' controller runs ζ = 0.77.
    Paper {
        /// Damping ratio, dimensionless (the paper: 1).
        zeta: f64,
    },
    /// Critical damping with respect to the Cartesian inertia Λ, by the factorization design,
    /// with damping ratio `zeta`. Translation and rotation use the diagonal blocks of Λ.
    InertiaAware {
        /// Damping ratio, dimensionless (1: critical).
        zeta: f64,
    },
}

/// Which projector takes the posture torque into the task's nullspace.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Projector {
    /// N = I − Jᵀ (J Jᵀ)⁻¹ J, as the authors' controller and franka_ros' example controller
    /// (which use Jᵀ's pseudo-inverse). J N = 0, so in static equilibrium the projected torque
    /// makes no force at the end-effector: the static force stays the spring's.
    Kinematic,
    /// Nᵀ = I − Jᵀ J̄ᵀ with J̄ = M⁻¹ Jᵀ Λ: no task-space *acceleration* (Khatib), but J N ≠ 0,
    /// so against a wall part of the posture torque presses the end-effector beyond F_max.
    DynamicallyConsistent,
}

/// The joint posture spring–damper acting in the nullspace of the task.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NullspaceParams {
    /// Nm/rad. 10 as in the authors' `home()` (the authors' SIMPLe code).
    pub stiffness: f64,
    /// Nm·s/rad. 2√k as in franka_ros' example controller.
    pub damping: f64,
    /// The projector.
    pub projector: Projector,
}

impl Default for NullspaceParams {
    fn default() -> NullspaceParams {
        NullspaceParams {
            stiffness: 10.0,
            damping: 2.0 * 10f64.sqrt(),
            projector: Projector::Kinematic,
        }
    }
}

/// Everything the per-arm law needs besides the state and the command.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ImpedanceParams {
    /// Speed and force bounds that saturate Δx (eq. 9) and K (eq. 14).
    pub limits: SafetyLimits,
    /// How Δx is saturated against them.
    pub saturation: Saturation,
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
            saturation: Saturation::Norm,
            damping: DampingDesign::Paper { zeta: 1.0 },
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
    /// Its spring part K Δx, [N; Nm]: the static force the paper bounds by F_max (eq. 14).
    pub spring: Vector6<f64>,
    /// Its damping part D ẋ, [N; Nm] (subtracted): not bounded by the paper.
    pub damping: Vector6<f64>,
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

/// The damping of one block (rows and columns `at`..`at` + 3 of Λ), asking for Λ only if the
/// design uses it.
fn block_damping<'a>(
    k: &Principal,
    design: DampingDesign,
    inertia: impl FnOnce() -> &'a TaskInertia,
    at: usize,
) -> Matrix3<f64> {
    match design {
        DampingDesign::Paper { zeta } => k.unit_mass_damping(zeta),
        DampingDesign::InertiaAware { zeta } => {
            let lambda_block = inertia().lambda.fixed_view::<3, 3>(at, at).into_owned();
            inertia_aware_damping(&lambda_block, &k.matrix(), zeta)
        }
    }
}

/// The nullspace projector of `kind` (see [`Projector`]) in `state`, applied to the posture
/// torque.
pub fn nullspace_projector(state: &ArmState, kind: Projector) -> Matrix7 {
    let inertia = OnceCell::new();
    projector(&state.jac, kind, || {
        inertia.get_or_init(|| state.task_inertia())
    })
}

/// The projector of `kind` for Jacobian `jac`, with the task inertia from `inertia` (asked
/// for by the dynamically consistent projector only).
fn projector<'a>(
    jac: &Matrix6x7,
    kind: Projector,
    inertia: impl FnOnce() -> &'a TaskInertia,
) -> Matrix7 {
    match kind {
        Projector::Kinematic => {
            // Jᵀ⁺ = (J Jᵀ)⁻¹ J; J Jᵀ is positive definite away from singularities, and near
            // one the damped inverse keeps the projector bounded.
            let jjt = jac * jac.transpose();
            let pinv_t =
                spd_solve(&jjt, jac).unwrap_or_else(|| damped_inverse(&jjt, LAMBDA_DAMPING) * jac);
            Matrix7::identity() - jac.transpose() * pinv_t
        }
        Projector::DynamicallyConsistent => {
            // J M⁻¹ = (M⁻¹ Jᵀ)ᵀ, M being symmetric.
            let inertia = inertia();
            let jbar_t = inertia.lambda * inertia.minv_jt.transpose();
            Matrix7::identity() - jac.transpose() * jbar_t
        }
    }
}

/// The per-arm law. Pure: no state, no allocation.
pub fn arm_torque(state: &ArmState, cmd: &ArmCommand, params: &ImpedanceParams) -> ArmOutput {
    if cmd.mode == Mode::Teaching {
        return ArmOutput {
            tau: state.bias,
            wrench: Vector6::zeros(),
            spring: Vector6::zeros(),
            damping: Vector6::zeros(),
            displacement: Vector6::zeros(),
            stiffness_linear: Matrix3::zeros(),
            stiffness_angular: Matrix3::zeros(),
        };
    }
    let k_lin = effective(&cmd.stiffness_linear, &params.limits.linear, cmd.beta);
    let k_ang = effective(&cmd.stiffness_angular, &params.limits.angular, cmd.beta);
    // Λ and M⁻¹ Jᵀ at most once, and only for the options that use them: the paper's damping
    // and the kinematic projector (the defaults) need neither, which saves two Cholesky
    // factorisations per arm and cycle.
    let inertia = OnceCell::new();
    let task_inertia = || inertia.get_or_init(|| state.task_inertia());
    let d_lin = block_damping(&k_lin, params.damping, task_inertia, 0);
    let d_ang = block_damping(&k_ang, params.damping, task_inertia, 3);
    let (kl, ka) = (k_lin.matrix(), k_ang.matrix());

    let dx_lin = saturate_displacement(
        &(cmd.goal_pos - state.pos),
        &kl,
        &d_lin,
        &params.limits.linear,
        params.saturation,
    );
    let dx_ang = saturate_displacement(
        &orientation_error(&cmd.goal_rot, &state.rot),
        &ka,
        &d_ang,
        &params.limits.angular,
        params.saturation,
    );
    let v = state.twist.fixed_rows::<3>(0).into_owned();
    let w = state.twist.fixed_rows::<3>(3).into_owned();
    let (f_spring, m_spring) = (kl * dx_lin, ka * dx_ang);
    let (f_damp, m_damp) = (d_lin * v, d_ang * w);
    let spring = Vector6::new(
        f_spring.x, f_spring.y, f_spring.z, m_spring.x, m_spring.y, m_spring.z,
    );
    let damping = Vector6::new(f_damp.x, f_damp.y, f_damp.z, m_damp.x, m_damp.y, m_damp.z);
    let wrench = spring - damping;

    let posture =
        (cmd.q_null - state.q) * params.nullspace.stiffness - state.dq * params.nullspace.damping;
    let tau = state.jac.transpose() * wrench
        + projector(&state.jac, params.nullspace.projector, task_inertia) * posture
        + joint_limit_repulsion(&state.q, &params.joints)
        + state.bias;
    ArmOutput {
        tau,
        wrench,
        spring,
        damping,
        displacement: Vector6::new(dx_lin.x, dx_lin.y, dx_lin.z, dx_ang.x, dx_ang.y, dx_ang.z),
        stiffness_linear: kl,
        stiffness_angular: ka,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Matrix6x7;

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
        s
    }

    #[test]
    fn nullspace_torques_cause_no_task_acceleration() {
        let s = state();
        let n = nullspace_projector(&s, Projector::DynamicallyConsistent);
        let tau0 = Vector7::from_fn(|i, _| (i as f64).cos());
        // ẍ = J M⁻¹ τ for τ = N τ0 must vanish. The damped Λ (ρ = 1e-3) is off by a relative
        // (ρ/a_min)² along the weakest direction a_min of J M⁻¹ Jᵀ, and so is the residual.
        let mass_inv = s.mass.try_inverse().unwrap();
        let inertia = s.task_inertia();
        assert!((inertia.minv_jt - mass_inv * s.jac.transpose()).norm() < 1e-12);
        let a = s.jac * mass_inv * s.jac.transpose();
        let a_min = a.symmetric_eigenvalues().min();
        let scale = (s.jac * mass_inv).norm() * tau0.norm();
        let acc = s.jac * mass_inv * (n * tau0);
        let rho = crate::robot::LAMBDA_DAMPING;
        assert!(acc.norm() < 10.0 * (rho / a_min).powi(2) * scale, "{acc}");
        // Without damping the projection is exact.
        let exact = TaskInertia {
            lambda: a.try_inverse().unwrap(),
            ..inertia
        };
        let n = projector(&s.jac, Projector::DynamicallyConsistent, || &exact);
        let acc = s.jac * mass_inv * (n * tau0);
        assert!(acc.norm() < 1e-9 * tau0.norm(), "{acc}");
    }

    #[test]
    fn the_kinematic_projector_adds_no_static_end_effector_force() {
        // In static equilibrium a joint torque τ is held by an end-effector force F with
        // Jᵀ F = τ in the range of Jᵀ; the least-squares force (J Jᵀ)⁻¹ J τ is the part of τ
        // that reaches the end-effector. Through the kinematic projector it vanishes; through
        // the dynamically consistent one it does not (the `force_wall` excess).
        let s = state();
        let tau0 = Vector7::from_fn(|i, _| (i as f64 + 0.5).sin() * 10.0);
        let jjt = s.jac * s.jac.transpose();
        let static_force = |n: Matrix7| jjt.try_inverse().unwrap() * s.jac * (n * tau0);
        let kin = static_force(nullspace_projector(&s, Projector::Kinematic));
        assert!(kin.norm() < 1e-9 * tau0.norm(), "{kin}");
        let dc = static_force(nullspace_projector(&s, Projector::DynamicallyConsistent));
        assert!(dc.norm() > 1e-2 * tau0.norm(), "{dc}");
        // It is a projector: N² = N, and it keeps what Jᵀ cannot produce.
        let n = nullspace_projector(&s, Projector::Kinematic);
        assert!((n * n - n).norm() < 1e-9);
        assert!((n * s.jac.transpose()).norm() < 1e-9);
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
