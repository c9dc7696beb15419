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
        BlockLimits::from_stiffness_displacement_and_ratio(k, dx_max, 1.0)
    }

    /// The (K, Δx_max) form for the damping D = 2ζ√K (ζ = 1 the paper's, 0.77 the authors'
    /// controller): the free-motion speed at Δx is K Δx / D = √K Δx / (2ζ), so that eq. 9 gives
    /// back exactly Δx_max.
    pub fn from_stiffness_displacement_and_ratio(k: f64, dx_max: f64, zeta: f64) -> BlockLimits {
        BlockLimits {
            v_max: k.sqrt() * dx_max / (2.0 * zeta),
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

    /// The paper's design with a damping ratio: D = R · 2ζ K̃^{1/2} · Rᵀ (ζ = 1 is
    /// [`Principal::paper_damping`]; the authors' controller runs ζ = 0.77).
    pub fn unit_mass_damping(&self, zeta: f64) -> Matrix3<f64> {
        self.map(|v| 2.0 * zeta * v.sqrt())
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

/// How the attractor's displacement Δx is saturated (eq. 9 and the static bound behind eq. 14).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Saturation {
    /// Ours: Δx is scaled down, keeping its direction, until both the free-motion speed it
    /// drives, |D⁻¹ K Δx| ≤ v_max (eq. 9), and the static force it makes, |K Δx| ≤ F_max (the
    /// premise of eq. 14, at ẋ = 0, ẍ = 0), hold. With the paper's damping and K within eq. 14
    /// the speed form implies the force form; with any other damping it does not.
    Norm,
    /// The authors' controller: every world component of Δx is clamped to ±Δx_lim, the largest
    /// distance for which each component's speed and static force stay within v_max and F_max
    /// ("30 N in every linear Cartesian direction", paper §V). The vector's norm may then reach
    /// √3 times the per-axis bound.
    PerAxis,
    /// Only the speed form of eq. 9, as this project's law before the static bound was added:
    /// with an inertia-aware damping the static force reaches ζ √Λ F_max. Not safe; kept for
    /// ablations and for the tests that show the safety check catching it.
    SpeedOnly,
    /// No saturation at all. Not safe; for the tests that show the safety check catching it.
    Off,
}

impl Saturation {
    /// The name used in configuration files and CSV.
    pub fn name(self) -> &'static str {
        match self {
            Saturation::Norm => "norm",
            Saturation::PerAxis => "per_axis",
            Saturation::SpeedOnly => "speed_only",
            Saturation::Off => "off",
        }
    }

    /// The name's inverse (None for an unknown name).
    pub fn from_name(name: &str) -> Option<Saturation> {
        [
            Saturation::Norm,
            Saturation::PerAxis,
            Saturation::SpeedOnly,
            Saturation::Off,
        ]
        .into_iter()
        .find(|s| s.name() == name)
    }
}

/// |D⁻¹ v| for a symmetric positive semi-definite damping D: the speed a force v drives.
/// D is only semi-definite where some principal stiffness is 0 (D vanishes with K in both
/// designs); the pseudo-inverse then ignores the directions that drive no motion.
fn driven_speed(damping: &Matrix3<f64>, force: &Vector3<f64>) -> Vector3<f64> {
    match damping.cholesky() {
        Some(chol) => chol.solve(force),
        None => damping
            .pseudo_inverse(1e-12)
            .map_or(Vector3::zeros(), |d_inv| d_inv * force),
    }
}

/// The factor in (0, 1] that brings `value` down to `bound` (1 when within it or not finite).
fn shrink(value: f64, bound: f64) -> f64 {
    if value > bound && value.is_finite() {
        bound / value
    } else {
        1.0
    }
}

/// Saturates the displacement `dx` of one block (translation or rotation) against `limits`
/// under `mode` (see [`Saturation`]). Eq. 9 in its general form is Δx_max = K⁻¹ D v_max: the
/// free-motion speed |D⁻¹ K Δx| at most v_max; for the paper's D = 2√K this is
/// Δx_max = 2 R K̃^{−1/2} Rᵀ v_max. The static bound is |K Δx| ≤ F_max. Directions without
/// stiffness drive neither motion nor force and are not limited.
pub fn saturate_displacement(
    dx: &Vector3<f64>,
    stiffness: &Matrix3<f64>,
    damping: &Matrix3<f64>,
    limits: &BlockLimits,
    mode: Saturation,
) -> Vector3<f64> {
    match mode {
        Saturation::Off => *dx,
        Saturation::SpeedOnly => {
            let speed = driven_speed(damping, &(stiffness * dx)).norm();
            dx * shrink(speed, limits.v_max)
        }
        Saturation::Norm => {
            let force = stiffness * dx;
            let speed = driven_speed(damping, &force).norm();
            dx * shrink(speed, limits.v_max).min(shrink(force.norm(), limits.f_max))
        }
        Saturation::PerAxis => {
            let lim = per_axis_limit(stiffness, damping, limits);
            dx.map(|c| c.clamp(-lim, lim))
        }
    }
}

/// The per-axis clamp Δx_lim of [`Saturation::PerAxis`]: along each principal direction r_j
/// with stiffness k_j > 0 and damping d_j = r_jᵀ D r_j, a displacement δ drives the speed
/// k_j δ / d_j and the static force k_j δ; Δx_lim is the smallest δ over the directions at which
/// either reaches its bound. For an isotropic K (the paper's) this is exactly the distance at
/// which every Cartesian component reaches v_max or F_max; for an anisotropic one it is the
/// stiffest direction's, i.e. conservative.
fn per_axis_limit(stiffness: &Matrix3<f64>, damping: &Matrix3<f64>, limits: &BlockLimits) -> f64 {
    let p = Principal::of(stiffness);
    let mut lim = f64::INFINITY;
    for j in 0..3 {
        let k = p.values[j];
        if k <= 0.0 {
            continue;
        }
        let r = p.axes.column(j);
        let d = (r.transpose() * damping * r)[(0, 0)];
        let by_speed = if d > 0.0 {
            limits.v_max * d / k
        } else {
            f64::INFINITY
        };
        lim = lim.min(by_speed).min(limits.f_max / k);
    }
    lim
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
        let sat = saturate_displacement(&dx, &p.matrix(), &p.paper_damping(), &limits, Saturation::Norm);
        // 0.05 m in the direction of dx.
        assert!((sat.norm() - 0.05).abs() < 1e-12);
        assert!((sat.normalize() - dx.normalize()).norm() < 1e-12);
        assert!(((p.matrix() * sat).norm() - limits.f_max).abs() < 1e-9);
        // A small displacement is untouched.
        let small = Vector3::new(0.01, 0.0, 0.0);
        assert_eq!(
            saturate_displacement(&small, &p.matrix(), &p.paper_damping(), &limits, Saturation::Norm),
            small
        );
        // Anisotropic: the free-motion speed D⁻¹KΔx is exactly v_max after saturation.
        let q = Principal::of(&Matrix3::from_diagonal(&Vector3::new(100.0, 600.0, 0.0)));
        let sat = saturate_displacement(&dx, &q.matrix(), &q.paper_damping(), &limits, Saturation::Norm);
        let v = Vector3::new(
            sat.x * 100f64.sqrt() / 2.0,
            sat.y * 600f64.sqrt() / 2.0,
            0.0,
        );
        assert!((v.norm() - limits.v_max).abs() < 1e-9);
    }

    #[test]
    fn with_an_inertia_aware_damping_only_the_force_form_keeps_the_static_force() {
        // A 3 kg Cartesian inertia, critically damped (ζ = 1): D = 2√(ΛK) = √3 · 2√K. The
        // speed form alone allows a Δx √3 times the paper's, i.e. a spring force of
        // ζ √Λ F_max = 52 N; with the force form as well it stays at F_max = 30 N.
        let limits = SafetyLimits::default().linear;
        let k = Matrix3::identity() * 600.0;
        let d = inertia_aware_damping(&(Matrix3::identity() * 3.0), &k, 1.0);
        let dx = Vector3::new(0.0, 0.5, -0.5);
        let speed_only = saturate_displacement(&dx, &k, &d, &limits, Saturation::SpeedOnly);
        let f = (k * speed_only).norm();
        assert!((f - 3f64.sqrt() * limits.f_max).abs() < 1e-9, "{f}");
        let both = saturate_displacement(&dx, &k, &d, &limits, Saturation::Norm);
        assert!(((k * both).norm() - limits.f_max).abs() < 1e-9);
        // ... and the speed it drives is then below v_max (the force form is the binding one).
        assert!(driven_speed(&d, &(k * both)).norm() < limits.v_max);
        // Off leaves it alone.
        assert_eq!(saturate_displacement(&dx, &k, &d, &limits, Saturation::Off), dx);
    }

    #[test]
    fn per_axis_saturation_bounds_every_component_as_the_authors_controller() {
        let limits = SafetyLimits::default().linear;
        let p = Principal::isotropic(600.0);
        let (k, d) = (p.matrix(), p.paper_damping());
        let dx = Vector3::new(0.2, -0.3, 0.01);
        let sat = saturate_displacement(&dx, &k, &d, &limits, Saturation::PerAxis);
        // 0.05 m per axis, as the authors' delta_lim: 30 N per component, more in norm.
        assert!((sat - Vector3::new(0.05, -0.05, 0.01)).norm() < 1e-12, "{sat}");
        let f = k * sat;
        assert!(f.amax() <= limits.f_max * (1.0 + 1e-12));
        assert!(f.norm() > limits.f_max);
        // With ζ = 0.77 (the authors' damping) the speed form binds first: 0.77 · 0.05 m.
        let d77 = p.unit_mass_damping(0.77);
        let sat = saturate_displacement(&dx, &k, &d77, &limits, Saturation::PerAxis);
        assert!((sat.x - 0.77 * 0.05).abs() < 1e-12, "{sat}");
        // The displacement form of the limits for ζ = 0.77 gives back the authors' 0.05 m.
        let l77 = BlockLimits::from_stiffness_displacement_and_ratio(600.0, 0.05, 0.77);
        let sat = saturate_displacement(&dx, &k, &d77, &l77, Saturation::PerAxis);
        assert!((sat.x - 0.05).abs() < 1e-12, "{sat}");
        assert_eq!(Saturation::from_name("per_axis"), Some(Saturation::PerAxis));
        assert_eq!(Saturation::from_name("bogus"), None);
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
