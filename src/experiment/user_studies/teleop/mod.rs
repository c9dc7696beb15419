//! User study proxy (paper §V-D): teleoperation against kinesthetic teaching of a bimanual
//! pick-and-stack, with SIMULATED participants. This is not human data: nothing here measures
//! a person's workload or preference (the paper's NASA-TLX); what it measures is what physics
//! makes of persons with the traits drawn for them, through each interface.
//!
//! One person per participant ([`Person`], drawn from `people`, [`PersonRanges`], each range's
//! source at its key): Fitts' law movement times, reaction and choice (Hick–Hyman) times, the
//! scatter of their movements, attention to both hands or one at a time (the paper's
//! observation, §V-D), the power law of practice across attempts, and the smallest change of a
//! felt force they notice. The same person teaches the same task (pick the box between the two
//! plates and stack it on the other box, [`task`]) by both methods, the first alternating with
//! the participant's index as in the paper, with the same intent (one list of steps per arm),
//! the same [`Operator`] (aimed movements and corrections from what they see), the same
//! session clock, the same safety reflex (self-collision, joint limit) and the same judge.
//! Only the input differs (`execution::input`): two rate-controlled 6-D mice at the authors'
//! limits, no force feedback; or their hands on the plates, the arms in teaching mode, each
//! hand a bounded spring–damper pulling the real arm (so that they feel its inertia and
//! friction, and the force they squeeze with), with force feedback.
//!
//! In each method's familiarisation phase an attempt that visibly fails (the reflex stops the
//! robot, the box falls or turns out of the grasp, the box does not end on the other box, or
//! the attempt runs out of time) is restarted, up to `protocol.max_restarts` times; the n-th
//! attempt is made by the person practised n − 1 times more (plus `practice`, their attempts
//! before the study). The first successful attempt's recording is the demonstration; its
//! policy is executed `protocol.executions` times with the box put back by hand.
//!
//! Teaching time is the session's clock over every attempt of the method, restarts included,
//! each from the person taking hold of the mice or the plates to when they see the last step
//! done (or the failure); the robot's move home and the experimenter's resetting of the box
//! are not counted. A method never taught has no teaching time; for the paired t-test its time
//! is the longest successful time of that method (the paper's rule, §V-D).
//!
//! [`PersonRanges`]: crate::teacher::person::PersonRanges

mod outcome;
mod readme;
mod report;
mod settings;
pub mod task;
mod ttest;

use std::path::Path;

use nalgebra::Vector3;

use crate::experiment::bimanual::objects::jitter;
use crate::experiment::bimanual::teaching::both;
use crate::experiment::config;
use crate::experiment::study::{Metric, Plan, RunRow, Study, StudyError, StudySummary};
use crate::mujoco::Model;
use crate::rng::Rng;
use crate::robot::Side;
use crate::teacher::failure_names;
use crate::teacher::operator::Operator;
use crate::teacher::person::Person;
use task::Taught;

pub use outcome::{AttemptRecord, Method, MethodOutcome, OperatorOutcome};
pub use settings::{default_config, Interfaces, Practice, UserProtocol, UserTeleopConfig};
pub use ttest::{paired_t_test, PairedT};

/// The compiled scene (the study's context).
pub struct Scene {
    model: Model,
}

/// Participant `k`'s person: from their own stream of the seed.
pub fn person(config: &UserTeleopConfig, k: usize) -> Person {
    let mut rng = Rng::for_unit(config.protocol.seed, "user_teleop/person", k as u64);
    config.people.draw(&mut rng)
}

/// Runs participant `k`: the person, both methods in the alternating order, executions.
pub fn run_operator(
    model: &Model,
    config: &UserTeleopConfig,
    k: usize,
) -> Result<OperatorOutcome, StudyError> {
    let p = &config.protocol;
    let person = person(config, k);
    let session = config::session_params(
        &config.policy,
        &config.controller,
        &config.execution,
        p.log_rate_hz,
        Some(crate::experiment::bimanual::crate_task::CRATE_BODY.0),
    );
    let nominal = crate::experiment::bimanual::crate_async::crate_center(model)?;
    let criteria = task::criteria(
        &config.scene,
        p.success_radius_m,
        p.success_tilt_deg.to_radians(),
        p.slip_max_m,
    );
    let first = if k.is_multiple_of(2) {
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
        let input = config.interfaces.input(method, &config.teacher);
        let mut attempts = Vec::new();
        let mut taught: Option<Taught> = None;
        for n in 1..=p.max_restarts + 1 {
            let c = nominal + jitter(&mut mrng, config.scene.start_jitter_m);
            let plans = Side::BOTH.map(|s| task::plan(s, c, &config.scene, &config.plan));
            let practised = person.practised(config.practice.of(method), n);
            let op_rng = Rng::for_unit(mrng.next_u64(), "operator", 0);
            let sense = config.interfaces.sense(method, &input);
            let op = Operator::new(practised, plans, sense, op_rng);
            let t = task::attempt(
                model,
                &session,
                (op, input, config.teacher),
                (c, criteria),
                p.attempt_limit_s,
                p.joint_margin_rad,
            )?;
            keep(
                format!("{}/attempt_{}", method.name(), attempts.len()),
                &t.safety,
            );
            attempts.push(AttemptRecord {
                duration_s: t.duration_s,
                failure: t.failure,
                movements: t.movements,
                peak_force_n: t.effort.peak_force_n,
                work_j: t.effort.work_j,
            });
            if t.failure.is_none() {
                taught = Some(t);
                break;
            }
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
        person,
        methods,
        safety,
    })
}

/// The study's one-line description.
pub const ABOUT: &str = "User study proxy (paper §V-D) with simulated participants, not people: one person each, the same for both methods, teaching a bimanual pick-and-stack with two rate-controlled 6-D mice and by hand; success, teaching time on the session's clock with restarts, failure causes, paired t-test.";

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
            model: crate::experiment::bimanual::compile(config.scene.scene())?,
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
                            ("restarts", Metric::from(m.restarts())),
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
