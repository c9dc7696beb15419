//! The session parameters the lower floors take, made of the sections.

use super::controller::ControllerConfig;
use super::execution::{ClockChoice, ExecutionConfig};
use super::policy::PolicyConfig;
use crate::execution::{Clock, SessionParams};

/// The session parameters of these sections, following `object` (a body name) if given.
pub fn session_params(
    policy: &PolicyConfig,
    controller: &ControllerConfig,
    execution: &ExecutionConfig,
    log_rate_hz: f64,
    object: Option<&str>,
) -> SessionParams {
    SessionParams {
        rate_hz: policy.rate_hz,
        log_rate_hz,
        ggp: policy.ggp(),
        impedance: controller.impedance(),
        stiffness_linear: controller.stiffness_linear_n_per_m,
        stiffness_angular: controller.stiffness_angular_nm_per_rad,
        coupling: controller.coupling(),
        approach_tolerance_m: execution.approach_tolerance_m,
        approach_timeout_s: execution.approach_timeout_s,
        finish_tolerance_m: execution.finish_tolerance_m,
        finish_tolerance_rad: execution.finish_tolerance_rad,
        max_duration_factor: execution.max_duration_factor,
        extra_time_s: execution.extra_time_s,
        grasp_below_m: execution.binary_grasp.then_some(execution.grasp_below_m),
        object: object.map(str::to_owned),
        clock: match execution.clock {
            ClockChoice::PerArm => Clock::PerArm,
            ClockChoice::Shared => Clock::Shared {
                within_m: execution.shared_clock_within_m,
            },
        },
        gripper_speed_m_per_s: execution
            .gripper_speed_limited
            .then_some(execution.gripper_speed_m_per_s),
    }
}

/// `session` as a person's demonstration or correction runs it: each arm its own GGP and
/// clock, uncoupled unless `controller.coupling_while_taught`, as the authors' system records
/// them (the coupling is set only in `execute_dual`, SIMPLe `dual_panda.py` at bcd86cb; their
/// corrections, `Kinesthetic_Demonstration_BiManual(active=True)` and
/// `correction_execute_dual`, run each arm's GGP).
pub fn taught_session(session: SessionParams, controller: &ControllerConfig) -> SessionParams {
    SessionParams {
        coupling: session
            .coupling
            .filter(|_| controller.coupling_while_taught),
        clock: Clock::PerArm,
        ..session
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::CouplingParams;
    use crate::policy::Kernel;

    #[test]
    fn the_defaults_are_the_parameters_the_studies_ran_with() {
        let s = session_params(
            &PolicyConfig::default(),
            &ControllerConfig::default(),
            &ExecutionConfig::default(),
            50.0,
            None,
        );
        let d = SessionParams::default();
        assert_eq!(s.impedance, d.impedance);
        assert_eq!(s.rate_hz, d.rate_hz);
        assert_eq!(
            (s.stiffness_linear, s.stiffness_angular),
            (d.stiffness_linear, d.stiffness_angular)
        );
        assert_eq!(s.grasp_below_m, d.grasp_below_m);
        assert_eq!(s.coupling, None);
        let g = PolicyConfig::default().ggp();
        assert_eq!(
            (
                g.state,
                g.lambda_pose,
                g.lambda_time,
                g.time_cost_cap,
                g.lookahead
            ),
            (
                d.ggp.state,
                d.ggp.lambda_pose,
                d.ggp.lambda_time,
                d.ggp.time_cost_cap,
                d.ggp.lookahead
            )
        );
        // σ_th set explicitly is the kernel's own.
        assert_eq!(g.sigma_threshold, Some(Kernel::NegExp.sigma_threshold()));
        let coupled = ControllerConfig {
            coupling: true,
            ..ControllerConfig::default()
        };
        assert_eq!(coupled.coupling(), Some(CouplingParams::default()));
    }
}
