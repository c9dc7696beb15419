//! The study's configuration: sizes and limits, the ranges the participants are drawn from
//! (one person each, the same for both methods), their prior practice, the two interfaces, and
//! the shared sections, each key with its unit and where its value comes from.

use super::outcome::Method;
use super::task::{PlanParams, StackScene};
use crate::execution::input::{Input, InputLimits, MICE};
use crate::experiment::config::{ControllerConfig, ExecutionConfig, PolicyConfig};
use crate::experiment::study::Plan;
use crate::teacher::operator::{Feel, SpeedLimits};
use crate::teacher::person::PersonRanges;
use crate::teacher::HandParams;

/// The study's sizes and success criteria.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UserProtocol {
    /// Simulated participants (paper §V-D: 7 users).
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
    /// An attempt, by either method, ends unfinished after this long, s (our choice: 120 s).
    pub attempt_limit_s: f64,
    /// The robot's reflex stops it when a joint comes within this of an end of its range,
    /// rad (0.05, our choice).
    pub joint_margin_rad: f64,
    /// Rate of the logged time series, Hz (no series are written; the sessions log).
    pub log_rate_hz: f64,
}

/// The two interfaces (the `interfaces` section): the mice's limits, and how fast a person's
/// hand moves a plate at most.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Interfaces {
    /// The 6-D mice: 0.1 m/s and 1.0 rad/s at full deflection (the authors'
    /// `scripts/bimanual_teleoperation.py`), the attractor within the controller's saturation
    /// (0.05 m, 0.15 rad, paper §V).
    pub mice: InputLimits,
    /// Kinesthetic teaching: the fastest a person moves a plate by hand, m/s (1.0, our choice:
    /// the peak hand speed of brisk reaches; the hand's force limit and the arm's inertia
    /// usually bound it first).
    pub hand_speed_max_m_per_s: f64,
    /// ... and turns it, rad/s (3.0, our choice).
    pub hand_rate_max_rad_per_s: f64,
    /// Whether the person feels, through their hands on the plates, the forces on them (true:
    /// kinesthetic teaching as it is; false: a control that takes the force feedback away and
    /// leaves the rest).
    #[serde(default = "yes")]
    pub hand_force_feedback: bool,
}

fn yes() -> bool {
    true
}

impl Default for Interfaces {
    fn default() -> Interfaces {
        Interfaces {
            mice: MICE,
            hand_speed_max_m_per_s: 1.0,
            hand_rate_max_rad_per_s: 3.0,
            hand_force_feedback: true,
        }
    }
}

impl Interfaces {
    /// What the person feels through the input of `method`, and how fast they know it goes.
    pub fn sense(&self, method: Method, input: &Input) -> (Feel, SpeedLimits) {
        let (feel, limits) = input.sense();
        match method {
            Method::Kinesthetic if !self.hand_force_feedback => (Feel::Nothing, limits),
            _ => (feel, limits),
        }
    }

    /// The input of `method` for a person with `hand`.
    pub fn input(&self, method: Method, hand: &HandParams) -> Input {
        match method {
            Method::Teleoperation => Input::Mice(self.mice),
            Method::Kinesthetic => Input::Hands(InputLimits::hand(
                hand,
                self.hand_speed_max_m_per_s,
                self.hand_rate_max_rad_per_s,
            )),
        }
    }
}

/// How much each method had been practised before the study, in attempts (the `practice`
/// section; 0 and 0: novices with both, as the paper's users). The power law of practice
/// ([`Person::practised`]) counts these before the study's own attempts, so that e.g.
/// `practice.teleoperation = 100` is a population of expert teleoperators.
///
/// [`Person::practised`]: crate::teacher::person::Person::practised
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Practice {
    /// Prior teleoperation attempts.
    pub teleoperation: f64,
    /// Prior kinesthetic demonstrations.
    pub kinesthetic: f64,
}

impl Practice {
    /// The prior attempts with `method`.
    pub fn of(&self, method: Method) -> f64 {
        match method {
            Method::Teleoperation => self.teleoperation,
            Method::Kinesthetic => self.kinesthetic,
        }
        .max(0.0)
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
    /// The person's hand on a plate in kinesthetic teaching: its grip (a bounded
    /// spring–damper pulling the real arm) and the force it applies at most.
    pub teacher: HandParams,
    /// The boxes.
    pub scene: StackScene,
    /// How the arms take and carry the box.
    pub plan: PlanParams,
    /// The ranges the participants are drawn from: one person per participant, the same for
    /// both methods (speed, reaction and choice times, scatter, attention, learning, force
    /// discrimination; each range's source at its key).
    #[serde(deserialize_with = "crate::teacher::person::checked_ranges")]
    pub people: PersonRanges,
    /// How much each method had been practised before the study.
    pub practice: Practice,
    /// The two interfaces.
    pub interfaces: Interfaces,
}

/// The study's defaults; quick (a smoke test of a few seconds): 2 operators, no restarts,
/// teleoperation attempts cut at 40 s, 1 execution of each policy.
pub fn default_config(plan: &Plan) -> UserTeleopConfig {
    let controller = ControllerConfig {
        coupling: true,
        ..ControllerConfig::default()
    };
    UserTeleopConfig {
        protocol: UserProtocol {
            operators: if plan.quick { 2 } else { 7 },
            executions: if plan.quick { 1 } else { 2 },
            max_restarts: if plan.quick { 0 } else { 5 },
            seed: plan.seed,
            success_radius_m: crate::experiment::bimanual::SUCCESS_RADIUS_M,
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
        people: PersonRanges::default(),
        practice: Practice {
            teleoperation: 0.0,
            kinesthetic: 0.0,
        },
        interfaces: Interfaces::default(),
    }
}
