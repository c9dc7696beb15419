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
mod settings;
pub mod task;

use std::path::Path;

use nalgebra::Vector3;

use super::crate_task::both;
use super::objects::jitter;
use super::teaching::teacher;
use crate::experiment::config;
use crate::experiment::study::{Metric, Plan, RunRow, Study, StudyError, StudySummary};
use crate::mujoco::Model;
use crate::rng::Rng;
use crate::robot::Side;
use crate::teacher::teleop::{Ability, Attention, Operator};
use crate::teacher::{failure_names, Teacher};
use task::{Cause, Taught};

pub use report::{paired_t_test, PairedT};
pub use settings::{default_config, OperatorRanges, UserProtocol, UserTeleopConfig};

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
    /// The safety peaks of every session, per arm (safety.csv).
    #[serde(default)]
    pub safety: Vec<crate::experiment::safety::SafetyRow>,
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
    let mut safety = Vec::new();
    let mut keep = |run: String, peaks: &[(Side, crate::execution::SafetyPeaks)]| {
        safety.extend(crate::experiment::safety::rows(Some(k), &run, peaks));
    };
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
            keep(
                format!("{}/attempt_{}", method.name(), attempts.len()),
                &t.safety,
            );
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
                let (v, peaks) =
                    task::execute(model, &session, &policy, (nominal + offset, criteria))?;
                keep(format!("{}/execution_{j}", method.name()), &peaks);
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
        safety,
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
