//! Stiffness, damping, and the paper's safety saturation and uncertainty regulation
//! (§IV-C, eq. 9, 14 and 15), for one 3-D block (translation or rotation) at a time.
//!
//! Everything here is a pure function of small fixed-size matrices: no allocation.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Safe bounds for one block: the largest free-motion speed and the largest static force.
/// Units: m/s and N for translation, rad/s and Nm for rotation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct BlockLimits {
    /// v_max: the steady speed reached when the attractor is at its saturated distance.
    pub v_max: f64,
    /// F_max: the static force at the saturated distance.
    pub f_max: f64,
}

impl BlockLimits {
    /// From the (K, Δx_max) form: with the paper's damping D = 2√K, the free-motion speed at
    /// distance Δx is K Δx / D = √K Δx / 2 (eq. 8–9), and the static force is K Δx.
    pub fn from_stiffness_and_displacement(k: f64, dx_max: f64) -> BlockLimits {
        BlockLimits {
            v_max: k.sqrt() * dx_max / 2.0,
            f_max: k * dx_max,
        }
    }

    /// The largest principal stiffness these limits allow (eq. 14): (F_max / (2 v_max))².
    pub fn max_stiffness(&self) -> f64 {
        (self.f_max / (2.0 * self.v_max)).powi(2)
    }

    /// The (K, Δx_max) form: the largest stiffness, and the attractor distance it may be
    /// pulled to (eq. 9 at that stiffness): Δx_max = 2 v_max / √K_max = F_max / K_max.
    pub fn to_stiffness_and_displacement(&self) -> (f64, f64) {
        let k = self.max_stiffness();
        (k, self.f_max / k)
    }
}

/// Safety limits of one arm, or of the coupling between two arms.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SafetyLimits {
    /// Translation: m/s and N.
    pub linear: BlockLimits,
    /// Rotation: rad/s and Nm.
    pub angular: BlockLimits,
}

/// The paper's per-arm defaults (§IV-C and §V; authors' controller at paper time): 600 N/m with
/// the displacement saturated at 0.05 m, 30 Nm/rad with 0.15 rad. This is 30 N at
/// √600·0.05/2 ≈ 0.61 m/s and 4.5 Nm at √30·0.15/2 ≈ 0.41 rad/s.
pub const PAPER_STIFFNESS_LINEAR: f64 = 600.0;
/// Rotational stiffness, Nm/rad (paper §V): see [`PAPER_STIFFNESS_LINEAR`].
pub const PAPER_STIFFNESS_ANGULAR: f64 = 30.0;
/// Saturation of the attractor distance, m (paper §V).
pub const PAPER_DISPLACEMENT_LINEAR: f64 = 0.05;
/// Saturation of the rotation delta, rad (paper §V).
pub const PAPER_DISPLACEMENT_ANGULAR: f64 = 0.15;
/// (linear N/m, angular Nm/rad).
pub const PAPER_STIFFNESS: (f64, f64) = (PAPER_STIFFNESS_LINEAR, PAPER_STIFFNESS_ANGULAR);

impl Default for SafetyLimits {
    fn default() -> SafetyLimits {
        SafetyLimits {
            linear: BlockLimits::from_stiffness_and_displacement(
                PAPER_STIFFNESS_LINEAR,
                PAPER_DISPLACEMENT_LINEAR,
            ),
            angular: BlockLimits::from_stiffness_and_displacement(
                PAPER_STIFFNESS_ANGULAR,
                PAPER_DISPLACEMENT_ANGULAR,
            ),
        }
    }
}

/// A symmetric positive semi-definite 3×3 stiffness, with its orthogonal decomposition
/// K = R K̃ Rᵀ (K̃ diagonal, eigenvalues ≥ 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Principal {
    /// R: columns are the principal directions.
    pub axes: Matrix3<f64>,
    /// K̃: the principal stiffnesses, each ≥ 0.
    pub values: Vector3<f64>,
}

impl Principal {
    /// Decomposes a stiffness matrix. Its symmetric part is used, and negative eigenvalues
    /// (from round-off or bad input) are clamped to 0 so that K stays semi-definite.
    pub fn of(k: &Matrix3<f64>) -> Principal {
        // Fast path for the common diagonal stiffness: its principal axes are the world's.
        if k.off_diagonal_is_zero() {
            return Principal {
                axes: Matrix3::identity(),
                values: k.diagonal().map(|v| v.max(0.0)),
            };
        }
        let sym = (k + k.transpose()) * 0.5;
        let eig = SymmetricEigen::new(sym);
        Principal {
            axes: eig.eigenvectors,
            values: eig.eigenvalues.map(|v| v.max(0.0)),
        }
    }

    /// An isotropic stiffness k·I.
    pub fn isotropic(k: f64) -> Principal {
        Principal {
            axes: Matrix3::identity(),
            values: Vector3::repeat(k.max(0.0)),
        }
    }

    /// R diag(f(K̃)) Rᵀ.
    fn map(&self, f: impl Fn(f64) -> f64) -> Matrix3<f64> {
        self.axes * Matrix3::from_diagonal(&self.values.map(f)) * self.axes.transpose()
    }

    /// K = R K̃ Rᵀ.
    pub fn matrix(&self) -> Matrix3<f64> {
        self.map(|v| v)
    }

    /// The paper's damping design: D = R · 2 K̃^{1/2} · Rᵀ (critical for a unit mass along each
    /// principal direction).
    pub fn paper_damping(&self) -> Matrix3<f64> {
        self.map(|v| 2.0 * v.sqrt())
    }

    /// Eq. 14: each principal stiffness is capped at (F_max / (2 v_max))². With scalar (isotropic)
    /// bounds, (Rᵀ F_max)_i / (Rᵀ v_max)_i is F_max / v_max along every principal direction.
    pub fn saturated(&self, limits: &BlockLimits) -> Principal {
        let k_max = limits.max_stiffness();
        Principal {
            axes: self.axes,
            values: self.values.map(|v| v.min(k_max)),
        }
    }

    /// Eq. 15: scales every principal stiffness by the uncertainty factor β ∈ [0, 1].
    pub fn scaled(&self, beta: f64) -> Principal {
        Principal {
            axes: self.axes,
            values: self.values * beta.clamp(0.0, 1.0),
        }
    }
}

/// Eq. 15's factor: β = (1 − σ) / (1 − σ_th) when σ > σ_th, else 1. σ is the policy's epistemic
/// uncertainty in [0, 1]; the result is clamped to [0, 1].
pub fn regulation_factor(sigma: f64, sigma_th: f64) -> f64 {
    if sigma > sigma_th && sigma_th < 1.0 {
        ((1.0 - sigma) / (1.0 - sigma_th)).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// Eq. 9 in its general form, Δx_max = K⁻¹ D v_max: scales the displacement `dx` down (keeping
/// its direction) so that the free-motion speed it would drive, |D⁻¹ K Δx|, is at most v_max.
/// For the paper's damping D⁻¹K = ½ R K̃^{1/2} Rᵀ, which gives Δx_max = 2 R K̃^{−1/2} Rᵀ v_max.
/// Directions without stiffness drive no motion and are not limited.
pub fn saturate_displacement(
    dx: &Vector3<f64>,
    stiffness: &Matrix3<f64>,
    damping: &Matrix3<f64>,
    v_max: f64,
) -> Vector3<f64> {
    let force = stiffness * dx;
    // D is only semi-definite where some principal stiffness is 0 (D vanishes with K in both
    // designs); the pseudo-inverse then ignores the directions that drive no motion.
    let speed = match damping.cholesky() {
        Some(chol) => chol.solve(&force).norm(),
        None => damping
            .pseudo_inverse(1e-12)
            .map_or(0.0, |d_inv| (d_inv * force).norm()),
    };
    if speed > v_max && speed.is_finite() {
        dx * (v_max / speed)
    } else {
        *dx
    }
}

trait OffDiagonal {
    fn off_diagonal_is_zero(&self) -> bool;
}

impl OffDiagonal for Matrix3<f64> {
    fn off_diagonal_is_zero(&self) -> bool {
        (0..3).all(|r| (0..3).all(|c| r == c || self[(r, c)] == 0.0))
    }
}

/// The symmetric square root of a symmetric positive semi-definite matrix.
pub fn sqrt_psd(m: &Matrix3<f64>) -> Matrix3<f64> {
    let eig = SymmetricEigen::new((m + m.transpose()) * 0.5);
    eig.eigenvectors
        * Matrix3::from_diagonal(&eig.eigenvalues.map(|v| v.max(0.0).sqrt()))
        * eig.eigenvectors.transpose()
}

/// Inertia-aware critical damping by the factorization design (Albu-Schäffer et al., ICRA
/// 2003): D = Λ^{1/2} ζ K^{1/2} + K^{1/2} ζ Λ^{1/2}. With Λ and K commuting (e.g. scalars) it is
/// 2ζ√(ΛK), the critical damping of the mass–spring pair.
pub fn inertia_aware_damping(
    lambda: &Matrix3<f64>,
    stiffness: &Matrix3<f64>,
    zeta: f64,
) -> Matrix3<f64> {
    let a = sqrt_psd(lambda);
    let k = sqrt_psd(stiffness);
    (a * k + k * a) * zeta
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_defaults_give_30_newton_at_0_61_metres_per_second() {
        let l = SafetyLimits::default();
        assert!((l.linear.f_max - 30.0).abs() < 1e-12);
        assert!((l.linear.v_max - 600f64.sqrt() * 0.025).abs() < 1e-12);
        assert!((l.linear.v_max - 0.612).abs() < 1e-3);
        assert!((l.angular.f_max - 4.5).abs() < 1e-12);
        assert!((l.angular.v_max - 0.411).abs() < 1e-3);
        // And back: the (v_max, F_max) form returns the paper's K and Δx_max.
        let (k, dx) = l.linear.to_stiffness_and_displacement();
        assert!((k - 600.0).abs() < 1e-9 && (dx - 0.05).abs() < 1e-12);
        let (k, dx) = l.angular.to_stiffness_and_displacement();
        assert!((k - 30.0).abs() < 1e-9 && (dx - 0.15).abs() < 1e-12);
    }

    #[test]
    fn stiffness_saturation_caps_each_principal_value() {
        let limits = BlockLimits {
            v_max: 0.5,
            f_max: 20.0,
        }; // K_max = 400
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 1.1).into_inner();
        let k = r * Matrix3::from_diagonal(&Vector3::new(100.0, 900.0, 5000.0)) * r.transpose();
        let sat = Principal::of(&k).saturated(&limits);
        let mut v: Vec<f64> = sat.values.iter().copied().collect();
        v.sort_by(f64::total_cmp);
        assert!((v[0] - 100.0).abs() < 1e-9 && (v[1] - 400.0).abs() < 1e-9);
        assert!((v[2] - 400.0).abs() < 1e-9);
        // The saturated matrix keeps the principal directions: it commutes with K.
        let ks = sat.matrix();
        assert!((ks * k - k * ks).norm() < 1e-6 * k.norm() * ks.norm());
    }

    #[test]
    fn displacement_saturation_bounds_speed_and_force() {
        let limits = SafetyLimits::default().linear;
        let p = Principal::isotropic(600.0);
        let dx = Vector3::new(0.3, -0.2, 0.1);
        let sat = saturate_displacement(&dx, &p.matrix(), &p.paper_damping(), limits.v_max);
        // 0.05 m in the direction of dx.
        assert!((sat.norm() - 0.05).abs() < 1e-12);
        assert!((sat.normalize() - dx.normalize()).norm() < 1e-12);
        assert!(((p.matrix() * sat).norm() - limits.f_max).abs() < 1e-9);
        // A small displacement is untouched.
        let small = Vector3::new(0.01, 0.0, 0.0);
        assert_eq!(
            saturate_displacement(&small, &p.matrix(), &p.paper_damping(), limits.v_max),
            small
        );
        // Anisotropic: the free-motion speed D⁻¹KΔx is exactly v_max after saturation.
        let q = Principal::of(&Matrix3::from_diagonal(&Vector3::new(100.0, 600.0, 0.0)));
        let sat = saturate_displacement(&dx, &q.matrix(), &q.paper_damping(), limits.v_max);
        let v = Vector3::new(
            sat.x * 100f64.sqrt() / 2.0,
            sat.y * 600f64.sqrt() / 2.0,
            0.0,
        );
        assert!((v.norm() - limits.v_max).abs() < 1e-9);
    }

    #[test]
    fn regulation_is_one_up_to_the_threshold_and_zero_at_full_uncertainty() {
        let th = 1.0 - (-1f64).exp();
        assert_eq!(regulation_factor(0.0, th), 1.0);
        assert_eq!(regulation_factor(th, th), 1.0);
        assert!((regulation_factor(0.5 * (1.0 + th), th) - 0.5).abs() < 1e-12);
        assert_eq!(regulation_factor(1.0, th), 0.0);
    }

    #[test]
    fn inertia_aware_damping_is_critical_for_scalar_inertia() {
        let lambda = Matrix3::identity() * 3.0;
        let k = Matrix3::identity() * 600.0;
        let d = inertia_aware_damping(&lambda, &k, 1.0);
        assert!((d - Matrix3::identity() * 2.0 * (3.0f64 * 600.0).sqrt()).norm() < 1e-9);
    }
}
