//! The controller checks' parameters: the controller under test and each check's sizes.

use crate::control::{CouplingParams, ImpedanceParams};
use crate::experiment::config::ControllerConfig;

/// Parameters of the checks.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CheckParams {
    /// The controller under test (the paper's defaults) and the coupling of the coupling
    /// check (eq. 16–17, K_c = 800 N/m).
    pub controller: ControllerConfig,
    /// Rate of the time-series CSVs, Hz (the controller runs at 1 kHz).
    pub log_rate_hz: f64,
    /// Distance of the step goal in the speed check, m.
    pub step_distance_m: f64,
    /// Rotation of the goal in the angular speed check, rad.
    pub step_rotation_rad: f64,
    /// How far behind the wall surface the goal is in the force check, m.
    pub wall_goal_depth_m: f64,
    /// External force of the teaching and σ = 1 checks, N.
    pub teach_force_n: f64,
    /// How long that force pushes, s.
    pub teach_push_s: f64,
    /// σ_th of eq. 15: σ at distance λ for the negative exponential kernel, 1 − e⁻¹.
    pub sigma_threshold: f64,
    /// Static force of the compliance checks, N.
    pub compliance_force_n: f64,
    /// Per-arm stiffness while the coupling check holds the arms, N/m. The follower moves by
    /// K_c / (K_arm + K_c) of the push; with the paper's K_arm = 600 N/m it would cover 57 % of a
    /// 5 cm push (2.1 cm relative error), so the check holds the arms softly, as SIMPLe does when
    /// a perturbation drives σ up.
    pub coupling_arm_stiffness_n_per_m: f64,
    /// How far the coupling check drags the left arm, m.
    pub coupling_push_m: f64,
}

impl CheckParams {
    /// The per-arm law under test.
    pub fn impedance(&self) -> ImpedanceParams {
        self.controller.impedance()
    }

    /// The coupling of the coupling check.
    pub fn coupling(&self) -> CouplingParams {
        self.controller.coupling_params()
    }
}

impl Default for CheckParams {
    fn default() -> CheckParams {
        CheckParams {
            controller: ControllerConfig::default(),
            log_rate_hz: 100.0,
            step_distance_m: 0.4,
            step_rotation_rad: 1.0,
            wall_goal_depth_m: 0.3,
            teach_force_n: 10.0,
            teach_push_s: 0.3,
            sigma_threshold: 1.0 - (-1f64).exp(),
            compliance_force_n: 12.0,
            coupling_arm_stiffness_n_per_m: 100.0,
            coupling_push_m: 0.05,
        }
    }
}
