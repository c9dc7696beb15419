//! The `execution` section: how a session starts (the approach to the demonstration's
//! start), how it ends, its clock and its gripper.

use super::bounded;
use crate::execution::{SessionParams, GRASP_BELOW_M};

/// How a session starts (the approach to the demonstration's start) and ends.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecutionConfig {
    /// The arms have reached their start within this distance, m (our choice).
    pub approach_tolerance_m: f64,
    /// The longest approach, s (at most 600).
    #[serde(deserialize_with = "bounded::up_to::<_, 600>")]
    pub approach_timeout_s: f64,
    /// An arm has finished within this distance of its demonstration's end, m.
    pub finish_tolerance_m: f64,
    /// ... and within this angle of its end orientation, rad.
    pub finish_tolerance_rad: f64,
    /// An execution ends at the latest after this many times the demonstration's duration
    /// (at most 100)...
    #[serde(deserialize_with = "bounded::up_to::<_, 100>")]
    pub max_duration_factor: f64,
    /// ... plus this, s (at most 600).
    #[serde(deserialize_with = "bounded::up_to::<_, 600>")]
    pub extra_time_s: f64,
    /// Binary grasp as the authors' gripper interface: a recorded width below
    /// `grasp_below_m` closes the gripper with its force limit; otherwise the recorded width
    /// is the servo's set point.
    pub binary_grasp: bool,
    /// The authors' grasp threshold, m (0.07).
    pub grasp_below_m: f64,
    /// How two arms keep time in an execution: "per_arm" (each arm its GGP and time belief,
    /// Algorithm 1) or "shared" (one time index for both arms, advancing only while both are
    /// within `shared_clock_within_m` of their recorded poses there, the stiffness not
    /// regulated: the authors' `execute_dual`, SIMPLe `dual_panda.py` at bcd86cb, with which
    /// they measured the final executions).
    #[serde(default)]
    pub clock: ClockChoice,
    /// The shared clock advances while both arms are within this of their poses, m (the
    /// authors' `attractor_distance_threshold`, 0.08).
    #[serde(default = "default_shared_within")]
    pub shared_clock_within_m: f64,
    /// Whether the grippers close at a bounded speed, as the Franka Hand does (false: the
    /// position servo alone, which shuts 8 cm in under 0.1 s).
    #[serde(default)]
    pub gripper_speed_limited: bool,
    /// That speed, m/s of opening (0.1: the authors' grasp speed, SIMPLe `panda.py` at
    /// bcd86cb).
    #[serde(default = "default_gripper_speed")]
    pub gripper_speed_m_per_s: f64,
}

/// The `execution.clock` setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClockChoice {
    /// Each arm its own time belief.
    #[default]
    PerArm,
    /// One time index for both arms.
    Shared,
}

fn default_shared_within() -> f64 {
    0.08
}

fn default_gripper_speed() -> f64 {
    crate::execution::GRIPPER_SPEED
}

impl Default for ExecutionConfig {
    fn default() -> ExecutionConfig {
        let s = SessionParams::default();
        ExecutionConfig {
            approach_tolerance_m: s.approach_tolerance_m,
            approach_timeout_s: s.approach_timeout_s,
            finish_tolerance_m: s.finish_tolerance_m,
            finish_tolerance_rad: s.finish_tolerance_rad,
            max_duration_factor: s.max_duration_factor,
            extra_time_s: s.extra_time_s,
            binary_grasp: s.grasp_below_m.is_some(),
            grasp_below_m: s.grasp_below_m.unwrap_or(GRASP_BELOW_M),
            clock: ClockChoice::PerArm,
            shared_clock_within_m: default_shared_within(),
            gripper_speed_limited: s.gripper_speed_m_per_s.is_some(),
            gripper_speed_m_per_s: s
                .gripper_speed_m_per_s
                .unwrap_or(crate::execution::GRIPPER_SPEED),
        }
    }
}
