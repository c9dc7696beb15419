//! User study proxy (paper §V-D): teleoperation against kinesthetic teaching of a bimanual
//! pick-and-stack, with SIMULATED operators. This is not human data: nothing here measures a
//! person's workload or preference (the paper's NASA-TLX); what it measures is what physics
//! makes of operators with the abilities drawn for them.
//!
//! Seven operators (by default) get abilities from a seeded stream ([`OperatorRanges`]: the
//! ranges are our choice, stated there): the rate bounds of their mice, their gain, reaction
//! delay and input noise, and whether they attend to both arms at once or to one at a time
//! (the paper's observation, §V-D). Each teaches the same task (pick the box between the two
//! plates and stack it on the other box, [`task`]) once by teleoperation ([`Operator`] on a rate
//! device, `execution::teleop`) and once kinesthetically (the simulated hand drags both plates
//! through the same sub-goals), the first method alternating with the operator's index as in
//! the paper. In each method's familiarisation phase an attempt that visibly fails (the robot's
//! reflex stops it on a self-collision or a joint limit, the box falls or turns out of the
//! grasp, the box does not end on the other box, or the attempt runs out of time) is restarted,
//! up to `protocol.max_restarts` times; with each restart the operator's delay and noise shrink
//! by `operators.restart_improvement` (a learning model of ours, documented as a parameter).
//! The first successful attempt's recording is the demonstration; its policy is executed
//! `protocol.executions` times with the box put back by hand, judged as in the other studies.
//!
//! Teaching time is the sim time of every attempt of the method, restarts included, each from
//! the start of the demonstration to its end (the operator's last sub-goal, or the failure);
//! the robot's move home and the experimenter's resetting of the box are not counted. A method
//! that never succeeded has no teaching time; for the paired t-test its time is set to the
//! longest successful time of that method (the paper's rule, §V-D).

mod report;
pub mod task;

use std::path::Path;

use nalgebra::Vector3;

use super::crate_task::both;
use super::objects::jitter;
use super::teaching::teacher;
use crate::experiment::config::{self, ControllerConfig, ExecutionConfig, PolicyConfig};
use crate::experiment::study::{Metric, Plan, RunRow, Study, StudyError, StudySummary};
use crate::mujoco::Model;
use crate::rng::Rng;
use crate::robot::Side;
use crate::teacher::teleop::{Ability, Attention, Operator};
use crate::teacher::{failure_names, HandParams, Teacher};
use task::{Cause, PlanParams, StackScene, Taught};

pub use report::{paired_t_test, PairedT};

/// The study's sizes and success criteria.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UserProtocol {
    /// Simulated operators (paper §V-D: 7 users).
    pub operators: usize,
    /// Executions of each learned policy (3, our choice).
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

/// The study's defaults; quick: 2 operators, 1 execution of each policy, 1 restart.
pub fn default_config(plan: &Plan) -> UserTeleopConfig {
    let mut controller = ControllerConfig::default();
    controller.coupling = true;
    UserTeleopConfig {
        protocol: UserProtocol {
            operators: if plan.quick { 2 } else { 7 },
            executions: if plan.quick { 1 } else { 3 },
            max_restarts: if plan.quick { 1 } else { 5 },
            seed: plan.seed,
            success_radius_m: super::SUCCESS_RADIUS_M,
            success_tilt_deg: 10.0,
            slip_max_m: 0.02,
            attempt_limit_s: 120.0,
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

/// The two teaching methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Two 6-D mice driving the attractors.
    Teleoperation,
    /// The hand drags both plates.
    Kinesthetic,
}

impl Method {
    /// Its name in the CSV files.
    pub fn name(self) -> &'static str {
        match self {
            Method::Teleoperation => "teleoperation",
            Method::Kinesthetic => "kinesthetic",
        }
    }
}

/// One attempt of a method, as recorded.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AttemptRecord {
    /// Its duration, s.
    pub duration_s: f64,
    /// What failed (None: success).
    pub failure: Option<Cause>,
}

/// One method's teaching by one operator and its learned policy's executions.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MethodOutcome {
    /// The method.
    pub method: Method,
    /// 1 if the operator used it first, 2 second.
    pub order: usize,
    /// Every attempt, in order.
    pub attempts: Vec<AttemptRecord>,
    /// Per execution of the learned policy: success, and the error from the target, m.
    pub executions: Vec<(bool, f64, String)>,
}

impl MethodOutcome {
    /// Whether an attempt succeeded (the last one, then).
    pub fn taught(&self) -> bool {
        self.attempts.last().is_some_and(|a| a.failure.is_none())
    }

    /// The teaching time, s: every attempt's duration, restarts included (None: never taught).
    pub fn teaching_time_s(&self) -> Option<f64> {
        self.taught()
            .then(|| self.attempts.iter().map(|a| a.duration_s).sum())
    }

    /// Restarts: attempts after the first.
    pub fn restarts(&self) -> usize {
        self.attempts.len().saturating_sub(1)
    }

    /// The cause of the last failed attempt (None: none failed).
    pub fn last_failure(&self) -> Option<Cause> {
        self.attempts.iter().rev().find_map(|a| a.failure)
    }
}

/// One operator: their abilities and both methods.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OperatorOutcome {
    /// The operator's index.
    pub operator: usize,
    /// Their abilities at the first attempt.
    pub ability: Ability,
    /// The kinesthetic hand's speed factor.
    pub hand_speed_factor: f64,
    /// Teleoperation, then kinesthetic teaching (whatever the order).
    pub methods: Vec<MethodOutcome>,
}

/// The compiled scene (the study's context).
pub struct Scene {
    model: Model,
}

/// Runs operator `k`: abilities, both methods in the alternating order, executions.
pub fn run_operator(
    model: &Model,
    config: &UserTeleopConfig,
    k: usize,
) -> Result<OperatorOutcome, StudyError> {
    let p = &config.protocol;
    let mut rng = Rng::for_unit(p.seed, "user_teleop", k as u64);
    let ability = config.operators.draw(&mut rng);
    let hand = teacher(&mut rng, config.teacher, 1.0);
    let hand_speed_factor = hand.speed_factor;
    let session = config::session_params(
        &config.policy,
        &config.controller,
        &config.execution,
        p.log_rate_hz,
        Some(super::crate_task::CRATE_BODY.0),
    );
    let nominal = super::crate_async::crate_center(model)?;
    let criteria = task::criteria(
        &config.scene,
        p.success_radius_m,
        p.success_tilt_deg.to_radians(),
        p.slip_max_m,
    );
    let first = if k % 2 == 0 {
        Method::Teleoperation
    } else {
        Method::Kinesthetic
    };
    let mut methods = Vec::new();
    for method in [Method::Teleoperation, Method::Kinesthetic] {
        let stream = format!("user_teleop/{}", method.name());
        let mut mrng = Rng::for_unit(p.seed, &stream, k as u64);
        let mut attempts = Vec::new();
        let mut taught: Option<Taught> = None;
        let mut a = ability;
        for _ in 0..=p.max_restarts {
            let c = nominal + jitter(&mut mrng, config.scene.start_jitter_m);
            let plans = Side::BOTH.map(|s| task::plan(s, c, &config.scene, &config.plan));
            let t = match method {
                Method::Teleoperation => {
                    let op_rng = Rng::for_unit(mrng.next_u64(), "operator", 0);
                    let op = Operator::new(a, plans, op_rng);
                    task::teleoperation(
                        model,
                        &session,
                        op,
                        (c, criteria),
                        p.attempt_limit_s,
                        p.joint_margin_rad,
                    )?
                }
                Method::Kinesthetic => {
                    let mut h: Teacher = Teacher::new(config.teacher, Vec::new(), &mut mrng);
                    h.speed_factor = hand_speed_factor;
                    task::kinesthetic(model, &session, h, &plans, &config.plan, (c, criteria))?
                }
            };
            attempts.push(AttemptRecord {
                duration_s: t.duration_s,
                failure: t.failure,
            });
            if t.failure.is_none() {
                taught = Some(t);
                break;
            }
            let f = 1.0 - config.operators.restart_improvement;
            a.delay_s *= f;
            a.noise *= f;
        }
        let mut executions = Vec::new();
        if let Some(t) = taught {
            let policy = both(&t.recording)?;
            for j in 0..p.executions {
                let mut erng = Rng::for_unit(
                    p.seed,
                    &format!("{stream}/execution"),
                    (k * 1000 + j) as u64,
                );
                let offset: Vector3<f64> = jitter(&mut erng, config.scene.start_jitter_m);
                let v = task::execute(model, &session, &policy, (nominal + offset, criteria))?;
                executions.push((v.success(), v.error_m, failure_names(&v.failures)));
            }
        }
        methods.push(MethodOutcome {
            method,
            order: if method == first { 1 } else { 2 },
            attempts,
            executions,
        });
    }
    Ok(OperatorOutcome {
        operator: k,
        ability,
        hand_speed_factor,
        methods,
    })
}

/// The study's one-line description.
pub const ABOUT: &str = "User study proxy (paper §V-D) with simulated operators, not people: teleoperation with two rate-controlled 6-D mice against kinesthetic teaching of a bimanual pick-and-stack; success, teaching time with restarts, failure causes, paired t-test.";

/// The study: one unit per operator.
pub struct UserTeleop;

impl Study for UserTeleop {
    type Config = UserTeleopConfig;
    type Context = Scene;
    type Fragment = OperatorOutcome;

    fn name(&self) -> &'static str {
        "user_teleop"
    }

    fn config(&self, plan: &Plan) -> UserTeleopConfig {
        default_config(plan)
    }

    fn units(&self, config: &UserTeleopConfig) -> Vec<String> {
        (0..config.protocol.operators)
            .map(|k| format!("operator-{k:02}"))
            .collect()
    }

    fn unit_cost(&self) -> u32 {
        20_000
    }

    fn prepare(&self, config: &UserTeleopConfig) -> Result<Scene, StudyError> {
        Ok(Scene {
            model: super::compile(config.scene.scene())?,
        })
    }

    fn run_unit(
        &self,
        scene: &Scene,
        config: &UserTeleopConfig,
        index: usize,
    ) -> Result<OperatorOutcome, StudyError> {
        run_operator(&scene.model, config, index)
    }

    fn finish(
        &self,
        config: &UserTeleopConfig,
        outcomes: Vec<OperatorOutcome>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        report::write(config, &outcomes, dir)
    }

    fn runs(&self, _config: &UserTeleopConfig, outcomes: &[OperatorOutcome]) -> Vec<RunRow> {
        outcomes
            .iter()
            .flat_map(|o| {
                o.methods.iter().map(move |m| {
                    let ok = m.executions.iter().filter(|e| e.0).count();
                    let n = m.executions.len();
                    RunRow {
                        trial: Some(o.operator),
                        item: Some(m.order),
                        label: m.method.name().to_owned(),
                        metrics: vec![
                            ("taught", Metric::Flag(m.taught())),
                            ("teaching_time_s", Metric::from(m.teaching_time_s())),
                            ("restarts", Metric::from(m.restarts() as f64)),
                            (
                                "policy_success_rate",
                                Metric::from((n > 0).then(|| ok as f64 / n as f64)),
                            ),
                        ],
                    }
                })
            })
            .collect()
    }

    fn headline(&self) -> &'static [&'static str] {
        &["taught", "teaching_time_s", "policy_success_rate"]
    }

    fn seed_key(&self) -> Option<&'static str> {
        Some("protocol.seed")
    }
}
