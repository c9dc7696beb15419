//! [`ArmState`]: what the controller knows about one arm at one control step, read from MuJoCo
//! between `mj_step1` and `mj_step2` so that J, M and qfrc_bias describe the current state.

use nalgebra::{Matrix6, SMatrix, SVector, UnitQuaternion, Vector3, Vector6};

use super::arm::{ArmHandles, ARM_DOF};
use crate::mujoco::{Data, MjError, Model};

/// A joint-space vector of one arm (q, q̇, τ).
pub type Vector7 = SVector<f64, ARM_DOF>;
/// A joint-space matrix of one arm (the mass matrix, projectors).
pub type Matrix7 = SMatrix<f64, ARM_DOF, ARM_DOF>;
/// A Jacobian: twist [linear; angular] from joint velocities.
pub type Matrix6x7 = SMatrix<f64, 6, ARM_DOF>;
/// A transposed Jacobian shape: joint torques from a wrench.
pub type Matrix7x6 = SMatrix<f64, ARM_DOF, 6>;

/// Damping of the Cartesian-inertia inverse: Λ = V diag(a / (a² + ρ²)) Vᵀ for the eigenvalues
/// a of J M⁻¹ Jᵀ. Far from singularities (a ≫ ρ) this is the exact inverse; as a → 0 the
/// inertia along the lost direction goes smoothly to 0 instead of infinity, so nothing that
/// uses Λ (nullspace projection, inertia-aware damping) blows up. J M⁻¹ Jᵀ has units of 1/kg
/// (translation) and 1/(kg·m²) (rotation); for the Panda its eigenvalues are 0.1–10 away from
/// singularities, so ρ = 1e-3 changes Λ there by less than 1e-4 relative.
pub const LAMBDA_DAMPING: f64 = 1e-3;

/// One arm's kinematic and dynamic state. All vectors are in the world frame; twists and
/// wrenches are [linear; angular].
#[derive(Debug, Clone, PartialEq)]
pub struct ArmState {
    /// Joint positions, rad.
    pub q: Vector7,
    /// Joint velocities, rad/s.
    pub dq: Vector7,
    /// Tool-centre-point position, m.
    pub pos: Vector3<f64>,
    /// Tool-centre-point orientation.
    pub rot: UnitQuaternion<f64>,
    /// Geometric Jacobian of the TCP site: rows 0–2 linear, 3–5 angular.
    pub jac: Matrix6x7,
    /// TCP twist J q̇: m/s and rad/s.
    pub twist: Vector6<f64>,
    /// The arm's block of the joint-space mass matrix, kg·m² (its task-space inertia:
    /// [`ArmState::task_inertia`]).
    pub mass: Matrix7,
    /// Gravity, Coriolis and centrifugal torques (qfrc_bias), Nm.
    pub bias: Vector7,
}

/// An arm's inertia seen from its TCP, in one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TaskInertia {
    /// M⁻¹ Jᵀ, m/(kg·m²) and 1/(kg·m²): from one Cholesky solve, without forming M⁻¹.
    pub minv_jt: Matrix7x6,
    /// Cartesian inertia Λ = (J M⁻¹ Jᵀ)⁻¹ (damped, see [`LAMBDA_DAMPING`]).
    pub lambda: Matrix6<f64>,
}

impl ArmState {
    /// M⁻¹ Jᵀ and Λ of this state, computed on each call (two Cholesky factorisations). Only
    /// the laws that use Λ ask for it (inertia-aware damping, the dynamically consistent
    /// projector): the paper's law, the default, needs neither, and the reader does not compute
    /// them every cycle.
    pub fn task_inertia(&self) -> TaskInertia {
        // M is symmetric positive definite for a physical arm (armature makes it strictly so).
        let jt = self.jac.transpose();
        let minv_jt = spd_solve(&self.mass, &jt)
            .unwrap_or_else(|| self.mass.try_inverse().unwrap_or_else(Matrix7::identity) * jt);
        let a = self.jac * minv_jt;
        TaskInertia {
            minv_jt,
            lambda: damped_inverse(&((a + a.transpose()) * 0.5), LAMBDA_DAMPING),
        }
    }
}

impl Default for ArmState {
    fn default() -> ArmState {
        ArmState {
            q: Vector7::zeros(),
            dq: Vector7::zeros(),
            pos: Vector3::zeros(),
            rot: UnitQuaternion::identity(),
            jac: Matrix6x7::zeros(),
            twist: Vector6::zeros(),
            mass: Matrix7::identity(),
            bias: Vector7::zeros(),
        }
    }
}

/// Where each entry of one arm's 7×7 mass block is kept in MuJoCo's sparse `qM` (`None`: the
/// entry is structurally zero).
type MassBlockIndex = [[Option<usize>; ARM_DOF]; ARM_DOF];

/// Reads [`ArmState`]s from a `Data`, with every buffer allocated once.
#[derive(Debug, Clone)]
pub struct StateReader {
    arms: Vec<ArmHandles>,
    nv: usize,
    jacp: Vec<f64>,
    jacr: Vec<f64>,
    /// Per arm, the positions of its mass block in `qM`, found once from the model's tree.
    mass_index: Vec<MassBlockIndex>,
}

impl StateReader {
    /// A reader for `arms` (resolved in `model`) in states of `model`.
    pub fn new(arms: Vec<ArmHandles>, model: &Model) -> StateReader {
        let nv = model.nv();
        let mass_index = arms
            .iter()
            .map(|arm| {
                let d = &arm.dof_adr;
                std::array::from_fn(|r| {
                    std::array::from_fn(|c| model.mass_sparse_index(d[r], d[c]))
                })
            })
            .collect();
        StateReader {
            arms,
            nv,
            jacp: vec![0.0; 3 * nv],
            jacr: vec![0.0; 3 * nv],
            mass_index,
        }
    }

    /// The arms read, in the order of the states.
    pub fn arms(&self) -> &[ArmHandles] {
        &self.arms
    }

    /// Fills `states[i]` for arm i. Call after `step1` (or `forward`). No allocation.
    pub fn read(&mut self, data: &Data, states: &mut [ArmState]) -> Result<(), MjError> {
        assert_eq!(states.len(), self.arms.len(), "one state per arm");
        // The arm's block straight from the sparse qM: the same numbers `mj_fullM` would copy
        // into a dense nv × nv matrix, without filling the other nv² − 49 entries.
        let qm = data.mass_sparse();
        for ((arm, state), index) in self
            .arms
            .iter()
            .zip(states.iter_mut())
            .zip(&self.mass_index)
        {
            // The one Jacobian call per arm and step.
            data.jac_site(arm.ee, Some(&mut self.jacp), Some(&mut self.jacr))?;
            let nv = self.nv;
            for (c, &dof) in arm.dof_adr.iter().enumerate() {
                state.q[c] = data.qpos()[arm.qpos_adr[c]];
                state.dq[c] = data.qvel()[dof];
                state.bias[c] = data.qfrc_bias()[dof];
                for r in 0..3 {
                    state.jac[(r, c)] = self.jacp[r * nv + dof];
                    state.jac[(r + 3, c)] = self.jacr[r * nv + dof];
                }
                for (c2, at) in index[c].iter().enumerate() {
                    state.mass[(c, c2)] = at.map_or(0.0, |k| qm[k]);
                }
            }
            state.pos = Vector3::from(data.site_pos(arm.ee));
            let m = nalgebra::Matrix3::from_row_slice(&data.site_mat(arm.ee));
            state.rot = UnitQuaternion::from_rotation_matrix(
                &nalgebra::Rotation3::from_matrix_unchecked(m),
            );
            state.twist = state.jac * state.dq;
        }
        Ok(())
    }
}

/// X = A⁻¹ B for a symmetric positive definite A, by Cholesky factorisation A = L Lᵀ and two
/// triangular substitutions, with plain loops over fixed sizes (nalgebra's generic
/// `Cholesky::solve` was half of the controller's time). None if A is not positive definite.
// Index loops read as the textbook recurrences.
#[allow(clippy::needless_range_loop)]
pub fn spd_solve<const N: usize, const M: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SMatrix<f64, N, M>,
) -> Option<SMatrix<f64, N, M>> {
    let mut l = [[0.0f64; N]; N];
    for j in 0..N {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        // Not positive (or NaN): not positive definite.
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..N {
            let mut v = a[(i, j)];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            l[i][j] = v / d;
        }
    }
    let mut x = *b;
    for c in 0..M {
        // L y = b, then Lᵀ x = y.
        for i in 0..N {
            let mut v = x[(i, c)];
            for k in 0..i {
                v -= l[i][k] * x[(k, c)];
            }
            x[(i, c)] = v / l[i][i];
        }
        for i in (0..N).rev() {
            let mut v = x[(i, c)];
            for k in i + 1..N {
                v -= l[k][i] * x[(k, c)];
            }
            x[(i, c)] = v / l[i][i];
        }
    }
    Some(x)
}

/// V diag(a / (a² + ρ²)) Vᵀ of a symmetric positive semi-definite matrix A = V diag(a) Vᵀ,
/// computed without an eigen-decomposition as (A² + ρ² I)⁻¹ A: A² + ρ² I is positive definite,
/// so one 6×6 Cholesky factorisation suffices.
pub fn damped_inverse(a: &Matrix6<f64>, rho: f64) -> Matrix6<f64> {
    let regularised = a * a + Matrix6::identity() * (rho * rho);
    // Only for non-finite input is it not positive definite: then no inertia rather than NaN.
    spd_solve(&regularised, a).unwrap_or_else(Matrix6::zeros)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spd_solve_matches_a_general_solve_and_rejects_indefinite_matrices() {
        let hash = |k: usize| ((k as f64 * 12.9898).sin() * 43758.5453).fract() - 0.5;
        let g = Matrix7::from_fn(|r, c| hash(r * 7 + c + 1));
        let a = g * g.transpose() + Matrix7::identity() * 0.1;
        let b = Matrix7x6::from_fn(|r, c| hash(100 + r * 6 + c));
        let x = spd_solve(&a, &b).unwrap();
        let reference = a.lu().solve(&b).unwrap();
        assert!(
            (x - reference).norm() < 1e-10 * reference.norm(),
            "{x} vs {reference}"
        );
        let mut indefinite = a;
        indefinite[(3, 3)] = -1.0;
        assert!(spd_solve(&indefinite, &b).is_none());
        assert!(spd_solve(&(a * f64::NAN), &b).is_none());
    }

    #[test]
    fn damped_inverse_equals_the_eigen_form_and_the_exact_inverse_when_well_conditioned() {
        let hash = |k: usize| ((k as f64 * 12.9898).sin() * 43758.5453).fract() - 0.5;
        let b = Matrix6::from_fn(|r, c| hash(6 * r + c + 1));
        // Eigenvalues spread from about 1e-4 to 10: one nearly singular direction.
        let eig = nalgebra::SymmetricEigen::new(b * b.transpose());
        let values = nalgebra::Vector6::new(1e-4, 0.05, 0.3, 1.0, 3.0, 10.0);
        let a = eig.eigenvectors * Matrix6::from_diagonal(&values) * eig.eigenvectors.transpose();
        let rho = 1e-3;
        let want = eig.eigenvectors
            * Matrix6::from_diagonal(&values.map(|v| v / (v * v + rho * rho)))
            * eig.eigenvectors.transpose();
        let got = damped_inverse(&a, rho);
        assert!(
            (got - want).norm() < 1e-8 * want.norm(),
            "{}",
            (got - want).norm()
        );
        // Along a well-conditioned direction it is the inverse, up to (ρ/a)² = 1e-8 for a = 10.
        let v = eig.eigenvectors.column(5).into_owned();
        assert!((got * a * v - v).norm() < 2e-8);
        // Along the nearly singular one the inertia stays bounded (1e-4/(1e-8+1e-6) ≈ 99).
        assert!(got.norm() < 1e3);
    }
}
