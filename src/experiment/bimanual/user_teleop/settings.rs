//! The study's configuration: sizes and limits, the ranges the operators' abilities are drawn
//! from, and the shared sections, each key with its unit and where its value comes from.

use super::task::{PlanParams, StackScene};
use crate::experiment::config::{ControllerConfig, ExecutionConfig, PolicyConfig};
use crate::experiment::study::Plan;
use crate::rng::Rng;
use crate::teacher::teleop::{Ability, Attention};
use crate::teacher::HandParams;

/// The study's sizes and success criteria.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UserProtocol {
    /// Simulated operators (paper §V-D: 7 users).
    pub operators: usize,
    /// Executions of each learned policy (2, our choice: the paper executes 5; 2 keeps the
    /// default run within its time budget, the teleoperated demonstrations being long).
    pub executions: usize,
    /// Restarts allowed per method in the familiarisation phase (paper §V-D: up to 5).
    pub max_restarts: usize,
    /// Seed: operator k's abilities and attempts draw from (seed, k).
    pub seed: u64,
    /// An execution (or attempt) succeeds when the box ends within this distance of its
    /// place on the other box, m (5 cm, as the other dual-arm studies).
    pub success_radius_m: f64,
    /// ... tilted less than this, degrees (10°).
    pub success_tilt_deg: f64,
    /// ... and slipped less than this in the grasp, m (2 cm, our choice: the box is carried
    /// further than the crates).
    pub slip_max_m: f64,
    /// A teleoperation attempt ends unfinished after this long, s (our choice: 120 s).
    pub attempt_limit_s: f64,
    /// The robot's reflex stops it when a joint comes within this of an end of its range,
    /// rad (0.05, our choice).
    pub joint_margin_rad: f64,
    /// Rate of the logged time series, Hz (no series are written; the sessions log).
    pub log_rate_hz: f64,
}

/// The ranges the operators' abilities are drawn from, uniformly (our choice: the paper
/// reports nothing of its users' skills; the ranges span careful to clumsy use of a 6-D mouse).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorRanges {
    /// Translational rate bound, m/s (0.06–0.2: 6-D mice are commonly mapped to 0.1–0.25 m/s
    /// at full deflection; the upper end also keeps the default run within its time budget).
    pub speed_m_s: [f64; 2],
    /// Rotational rate bound, rad/s.
    pub rate_rad_s: [f64; 2],
    /// Gain, 1/s.
    pub gain_per_s: [f64; 2],
    /// Reaction delay, s (human visuo-motor delays are 0.15–0.4 s).
    pub delay_s: [f64; 2],
    /// Input noise, fraction of the rate bound.
    pub noise: [f64; 2],
    /// Correlation time of the noise, s.
    pub noise_tau_s: f64,
    /// Probability that an operator attends to one arm at a time (0.5, our choice: the paper
    /// says users "tend to" do so).
    pub one_at_a_time_probability: f64,
    /// One at a time: longest stay on one arm before switching, s.
    pub dwell_s: [f64; 2],
    /// Sub-goal tolerance, m.
    pub tolerance_m: f64,
    /// Sub-goal tolerance, rad.
    pub tolerance_rad: f64,
    /// Tolerance on where they see the carried box, m (3 cm: by eye, on a 30 × 40 cm box).
    pub object_tolerance_m: f64,
    /// Each restart multiplies the operator's delay and noise by (1 − this) (0.1, our
    /// choice: a little practice; 0 switches learning off).
    pub restart_improvement: f64,
}

impl Default for OperatorRanges {
    fn default() -> OperatorRanges {
        OperatorRanges {
            speed_m_s: [0.06, 0.2],
            rate_rad_s: [0.2, 0.6],
            gain_per_s: [1.5, 4.0],
            delay_s: [0.15, 0.4],
            noise: [0.05, 0.4],
            noise_tau_s: 0.3,
            one_at_a_time_probability: 0.5,
            dwell_s: [1.0, 4.0],
            tolerance_m: 0.01,
            tolerance_rad: 0.1,
            object_tolerance_m: 0.03,
            restart_improvement: 0.1,
        }
    }
}

impl OperatorRanges {
    /// An operator's abilities drawn from `rng`, in a fixed order.
    pub fn draw(&self, rng: &mut Rng) -> Ability {
        let mut u = |r: [f64; 2]| rng.uniform_in(r[0], r[1]);
        let speed_m_s = u(self.speed_m_s);
        let rate_rad_s = u(self.rate_rad_s);
        let gain_per_s = u(self.gain_per_s);
        let delay_s = u(self.delay_s);
        let noise = u(self.noise);
        let dwell_s = u(self.dwell_s);
        let attention = if rng.uniform() < self.one_at_a_time_probability {
            Attention::OneAtATime
        } else {
            Attention::Both
        };
        Ability {
            speed_m_s,
            rate_rad_s,
            gain_per_s,
            delay_s,
            noise,
            noise_tau_s: self.noise_tau_s,
            attention,
            dwell_s,
            tolerance_m: self.tolerance_m,
            tolerance_rad: self.tolerance_rad,
            object_tolerance_m: self.object_tolerance_m,
        }
    }
}

/// The study's complete configuration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UserTeleopConfig {
    /// Sizes, seed, success criteria, limits.
    pub protocol: UserProtocol,
    /// Each arm's GGP.
    pub policy: PolicyConfig,
    /// The impedance controller and the coupling (coupled, as the bimanual demonstration of
    /// §V-B).
    pub controller: ControllerConfig,
    /// How sessions start and end.
    pub execution: ExecutionConfig,
    /// The simulated hand in kinesthetic teaching.
    pub teacher: HandParams,
    /// The boxes.
    pub scene: StackScene,
    /// How the arms take and carry the box.
    pub plan: PlanParams,
    /// The operators' abilities.
    pub operators: OperatorRanges,
}

/// The study's defaults; quick (a smoke test of a few seconds): 2 operators, no restarts,
/// teleoperation attempts cut at 40 s, 1 execution of each policy.
pub fn default_config(plan: &Plan) -> UserTeleopConfig {
    let mut controller = ControllerConfig::default();
    controller.coupling = true;
    UserTeleopConfig {
        protocol: UserProtocol {
            operators: if plan.quick { 2 } else { 7 },
            executions: if plan.quick { 1 } else { 2 },
            max_restarts: if plan.quick { 0 } else { 5 },
            seed: plan.seed,
            success_radius_m: super::super::SUCCESS_RADIUS_M,
            success_tilt_deg: 10.0,
            slip_max_m: 0.02,
            attempt_limit_s: if plan.quick { 40.0 } else { 120.0 },
            joint_margin_rad: 0.05,
            log_rate_hz: plan.log_rate_hz,
        },
        policy: PolicyConfig::default(),
        controller,
        execution: ExecutionConfig::default(),
        teacher: HandParams::default(),
        scene: StackScene::default(),
        plan: PlanParams::default(),
        operators: OperatorRanges::default(),
    }
}
