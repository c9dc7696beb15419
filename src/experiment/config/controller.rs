//! The `controller` section: the safe Cartesian impedance controller (paper §IV-C to §IV-E),
//! its bounds (eq. 9, 14), damping, nullspace, joint limits and the dual-arm coupling (eq. 16–17).

use crate::control::coupling::{PAPER_COUPLING_DISPLACEMENT, PAPER_COUPLING_STIFFNESS};
use crate::control::impedance::Projector;
use crate::control::stiffness::{
    Saturation, PAPER_DISPLACEMENT_ANGULAR, PAPER_DISPLACEMENT_LINEAR, PAPER_STIFFNESS_ANGULAR,
    PAPER_STIFFNESS_LINEAR,
};
use crate::control::{
    BlockLimits, CouplingParams, DampingDesign, ImpedanceParams, JointLimits, NullspaceParams,
    SafetyLimits,
};
use crate::robot::panda;

/// How D follows from K.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingChoice {
    /// The paper's D = 2√K (§IV-C): critical for a unit mass.
    Paper,
    /// Critical (scaled by `damping_ratio`) with respect to the arm's Cartesian inertia.
    InertiaAware,
}

/// Which pair of numbers bounds the controller (eq. 9, 14): they are two forms of one bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LimitsFrom {
    /// The paper's form: the largest free-motion speed and the largest static force
    /// (`v_max_m_per_s`, `f_max_n`, `w_max_rad_per_s`, `tau_max_nm`); a stiffness above
    /// (F_max / 2 v_max)² is saturated (eq. 14).
    VelocityForce,
    /// The authors' code's form: the attractor distance is saturated at a fixed
    /// `max_displacement_m` / `max_rotation_rad`, whatever the stiffness (so v_max and F_max
    /// follow the stiffness).
    Displacement,
}

/// The safe Cartesian impedance controller (paper §IV-C to §IV-E) and the coupling
/// (eq. 16–17).
///
/// The defaults are the paper's text (§IV-C, §V). The authors' controller
/// (franka_bimanual_controllers, with the SIMPLe code at the paper's final experiments) ran
/// differently, and every difference is a key here: `saturation = "per_axis"` (each Cartesian
/// component of Δx clamped, "30 N in every linear Cartesian direction"), `limits_from =
/// "displacement"` with `max_displacement_m = 0.05` (their delta_lim at paper time; 0.08 m in
/// their controller from February 2023 on) and `max_rotation_rad = 0.15`,
/// `stiffness_linear_n_per_m = 400` (their bimanual arms), `damping_ratio = 0.77` (their
/// D = 2ζ√K), `nullspace_projector = "kinematic"` (ours too), `coupling_stiffness_n_per_m =
/// 800` and `coupling_regulated = false`. `experiments/configs/authors_controller.toml` sets
/// them all.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, remote = "Self")]
pub struct ControllerConfig {
    /// Nominal translational stiffness, N/m (paper §V: 600; the authors' bimanual code: 400).
    /// With `limits_from = "velocity_force"` it may not exceed eq. 14's cap (F_max / 2 v_max)²
    /// (600 N/m with the paper's bounds): a larger value would silently run at the cap, so it
    /// is refused.
    pub stiffness_linear_n_per_m: f64,
    /// Nominal rotational stiffness, Nm/rad (paper §V: 30; capped as the linear one).
    pub stiffness_angular_nm_per_rad: f64,
    /// Which form of the safety bounds applies.
    pub limits_from: LimitsFrom,
    /// How the attractor's displacement is saturated against them: "norm" (ours: the vector
    /// scaled until both its speed, eq. 9, and its static force, eq. 14, are within bounds),
    /// "per_axis" (the authors' controller: each component clamped), or, unsafe and only for
    /// ablations and tests, "speed_only" (eq. 9 alone, this project's law before the static
    /// bound was added) and "off".
    pub saturation: Saturation,
    /// v_max, m/s: √600 · 0.05 / 2 ≈ 0.61 (the paper's 600 N/m saturated at 0.05 m).
    pub v_max_m_per_s: f64,
    /// F_max, N: 600 · 0.05 = 30.
    pub f_max_n: f64,
    /// ω_max, rad/s: √30 · 0.15 / 2 ≈ 0.41.
    pub w_max_rad_per_s: f64,
    /// τ_max (Cartesian), Nm: 30 · 0.15 = 4.5.
    pub tau_max_nm: f64,
    /// Δx_max, m, for `limits_from = "displacement"` (the authors' delta_lim at paper time:
    /// 0.05 m; 0.08 m from February 2023).
    pub max_displacement_m: f64,
    /// Δθ_max, rad, for `limits_from = "displacement"` (the authors': 0.15 rad).
    pub max_rotation_rad: f64,
    /// How D follows from K: "paper" (D = 2ζ√K, §IV-C) or "inertia_aware" (critical with
    /// respect to the Cartesian inertia, scaled by ζ).
    pub damping: DampingChoice,
    /// The damping ratio ζ of either design (1: the paper's D = 2√K; the authors' controller:
    /// 0.77).
    pub damping_ratio: f64,
    /// Nullspace posture stiffness, Nm/rad (10, as the authors' `home()`).
    pub nullspace_stiffness_nm_per_rad: f64,
    /// Nullspace posture damping, Nm·s/rad (2√10).
    pub nullspace_damping_nms_per_rad: f64,
    /// The posture torque's projector: "kinematic" (I − Jᵀ Jᵀ⁺, the authors' and franka_ros'
    /// controllers; adds no static force at the end-effector) or "dynamically_consistent"
    /// (Khatib's, which this project used before: it pressed a wall 2 N beyond F_max).
    pub nullspace_projector: Projector,
    /// Joint torque limits, Nm (Franka docs: 87 for joints 1–4, 12 for 5–7).
    pub joint_torque_max_nm: [f64; 7],
    /// Joint torque-rate limit, Nm/s (Franka docs: 1000, i.e. 1 Nm per 1 ms cycle).
    pub torque_rate_max_nm_per_s: f64,
    /// Couple the two arms (eq. 16–17).
    pub coupling: bool,
    /// K_c, N/m (the authors' code at paper time: 800).
    pub coupling_stiffness_n_per_m: f64,
    /// The relative error at which the coupling saturates, m (the authors' delta_lim, 0.05).
    pub coupling_max_error_m: f64,
    /// Whether K_c is regulated by the arms' uncertainty as the paper says (§IV-E); the
    /// authors' code keeps it constant (false).
    pub coupling_regulated: bool,
    /// Whether the coupling also acts while a person teaches or corrects (the dual-arm
    /// studies' demonstrations and correction rounds; false: as the authors' system, which
    /// sets the coupling only in `execute_dual`, SIMPLe `dual_panda.py` at bcd86cb). A
    /// configuration without this key (from before it) gets true, as it ran.
    #[serde(default = "default_true")]
    pub coupling_while_taught: bool,
}

fn default_true() -> bool {
    true
}

impl serde::Serialize for ControllerConfig {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ControllerConfig::serialize(self, s)
    }
}

impl<'de> serde::Deserialize<'de> for ControllerConfig {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<ControllerConfig, D::Error> {
        let c = ControllerConfig::deserialize(d)?;
        c.check().map_err(serde::de::Error::custom)?;
        Ok(c)
    }
}

impl Default for ControllerConfig {
    fn default() -> ControllerConfig {
        let limits = SafetyLimits::default();
        let nullspace = NullspaceParams::default();
        ControllerConfig {
            stiffness_linear_n_per_m: PAPER_STIFFNESS_LINEAR,
            stiffness_angular_nm_per_rad: PAPER_STIFFNESS_ANGULAR,
            limits_from: LimitsFrom::VelocityForce,
            saturation: Saturation::Norm,
            v_max_m_per_s: limits.linear.v_max,
            f_max_n: limits.linear.f_max,
            w_max_rad_per_s: limits.angular.v_max,
            tau_max_nm: limits.angular.f_max,
            max_displacement_m: PAPER_DISPLACEMENT_LINEAR,
            max_rotation_rad: PAPER_DISPLACEMENT_ANGULAR,
            damping: DampingChoice::Paper,
            damping_ratio: 1.0,
            nullspace_stiffness_nm_per_rad: nullspace.stiffness,
            nullspace_damping_nms_per_rad: nullspace.damping,
            nullspace_projector: nullspace.projector,
            joint_torque_max_nm: panda::TORQUE_MAX,
            torque_rate_max_nm_per_s: panda::TORQUE_RATE_MAX,
            coupling: false,
            coupling_stiffness_n_per_m: PAPER_COUPLING_STIFFNESS,
            coupling_max_error_m: PAPER_COUPLING_DISPLACEMENT,
            coupling_regulated: true,
            coupling_while_taught: false,
        }
    }
}

impl ControllerConfig {
    /// Refuses a stiffness eq. 14 would silently cap (the law would run at the cap while the
    /// manifest and a sweep's table showed the value asked for).
    pub fn check(&self) -> Result<(), String> {
        if self.limits_from != LimitsFrom::VelocityForce {
            return Ok(());
        }
        let caps = [
            (
                "stiffness_linear_n_per_m",
                self.stiffness_linear_n_per_m,
                "N/m",
                self.v_max_m_per_s,
                self.f_max_n,
                "v_max_m_per_s",
                "f_max_n",
            ),
            (
                "stiffness_angular_nm_per_rad",
                self.stiffness_angular_nm_per_rad,
                "Nm/rad",
                self.w_max_rad_per_s,
                self.tau_max_nm,
                "w_max_rad_per_s",
                "tau_max_nm",
            ),
        ];
        for (key, k, unit, v_max, f_max, v_key, f_key) in caps {
            let cap = BlockLimits { v_max, f_max }.max_stiffness();
            // Round-off of the default bounds (600.0000000000001) is not a request above it.
            if k > cap * (1.0 + 1e-9) {
                return Err(format!(
                    "`{key}` = {k} {unit} is above eq. 14's cap (F_max / 2 v_max)² = {cap:.1} \
                     {unit} for `{f_key}` = {f_max} and `{v_key}` = {v_max}: the law would run \
                     at {cap:.1}. Raise `{f_key}` or lower `{v_key}`, or set limits_from = \
                     \"displacement\" to saturate Δx at max_displacement_m instead"
                ));
            }
        }
        Ok(())
    }

    /// The per-arm law's parameters.
    pub fn impedance(&self) -> ImpedanceParams {
        let limits = match self.limits_from {
            LimitsFrom::VelocityForce => SafetyLimits {
                linear: BlockLimits {
                    v_max: self.v_max_m_per_s,
                    f_max: self.f_max_n,
                },
                angular: BlockLimits {
                    v_max: self.w_max_rad_per_s,
                    f_max: self.tau_max_nm,
                },
            },
            // The speed bound is the one the damping gives at Δx_max (D = 2ζ√K), so that eq. 9
            // gives back exactly Δx_max.
            LimitsFrom::Displacement => SafetyLimits {
                linear: BlockLimits::from_stiffness_displacement_and_ratio(
                    self.stiffness_linear_n_per_m,
                    self.max_displacement_m,
                    self.damping_ratio,
                ),
                angular: BlockLimits::from_stiffness_displacement_and_ratio(
                    self.stiffness_angular_nm_per_rad,
                    self.max_rotation_rad,
                    self.damping_ratio,
                ),
            },
        };
        ImpedanceParams {
            limits,
            saturation: self.saturation,
            damping: match self.damping {
                DampingChoice::Paper => DampingDesign::Paper {
                    zeta: self.damping_ratio,
                },
                DampingChoice::InertiaAware => DampingDesign::InertiaAware {
                    zeta: self.damping_ratio,
                },
            },
            nullspace: NullspaceParams {
                stiffness: self.nullspace_stiffness_nm_per_rad,
                damping: self.nullspace_damping_nms_per_rad,
                projector: self.nullspace_projector,
            },
            joints: JointLimits {
                torque_max: self.joint_torque_max_nm,
                torque_rate_max: self.torque_rate_max_nm_per_s,
                ..JointLimits::default()
            },
        }
    }

    /// The coupling, if on.
    pub fn coupling(&self) -> Option<CouplingParams> {
        self.coupling.then(|| self.coupling_params())
    }

    /// The coupling's parameters (whether or not it is on).
    pub fn coupling_params(&self) -> CouplingParams {
        let k = self.coupling_stiffness_n_per_m;
        CouplingParams {
            stiffness: k,
            saturation: self.saturation,
            regulated: self.coupling_regulated,
            ..CouplingParams::with_stiffness(k).with_max_error(self.coupling_max_error_m)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_displacement_form_keeps_delta_x_whatever_the_stiffness() {
        let c = ControllerConfig {
            limits_from: LimitsFrom::Displacement,
            stiffness_linear_n_per_m: 400.0,
            ..ControllerConfig::default()
        };
        let (k, dx) = c.impedance().limits.linear.to_stiffness_and_displacement();
        assert!(
            (k - 400.0).abs() < 1e-9 && (dx - 0.05).abs() < 1e-12,
            "{k} {dx}"
        );
        // The paper's form with the paper's numbers is the same bound at 600 N/m.
        let p = ControllerConfig::default().impedance().limits.linear;
        let (k, dx) = p.to_stiffness_and_displacement();
        assert!(
            (k - 600.0).abs() < 1e-9 && (dx - 0.05).abs() < 1e-12,
            "{k} {dx}"
        );
    }
}
