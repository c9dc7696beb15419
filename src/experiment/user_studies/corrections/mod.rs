//! The paper's second user study (§V-E: corrections vs new demonstrations) as a measured
//! simulation with simulated teachers: a PROXY of the study, not human data. No number here
//! replaces the paper's preferences or Likert answers; what it measures is what those rest on
//! physically: how long the person's hands are busy, how much mechanical work they do on the
//! arms, the largest force they apply, how far they guide the plates, and whether the robot
//! then succeeds.
//!
//! Task (paper §V-E): place a box on the crate with both arms (the plates squeeze it, as in
//! §V-B), with 0, 1 or 2 waypoints the box passes through after it is picked (the paper's way
//! of lengthening the demonstration). Per (teacher, task) pair: the teacher demonstrates from
//! the box's nominal start; the box then starts `task.offset_m` away (10 cm nearer the robot,
//! along the plates: the plates of the original policy meet it off its centre and put it
//! 5–8 cm off the crate's centre, so the uncorrected policy visibly fails: the negative
//! control, checked in every pair); then the same person teaches the new start both ways, each from the original
//! policy: by correcting executions (rounds only while an execution visibly fails, steering
//! the plates onto the box they saw the plates miss, [`AlignWithObject`]) and by demonstrating
//! the whole task again from the new start (again while an execution fails). The paper's users
//! chose one; here every teacher does both, so the two can be compared pair by pair.
//!
//! Teachers (`teachers`): 12 with abilities drawn from a seeded stream: the force limit of
//! their hand (20–60 N, issue 18), their speed (± 20 %), and the size of their hand as the
//! stiffness of their grip (2000–4000 N/m around the default 3000: a small hand holds a handle
//! with less skin in contact and gives more under the same force; our choice). The paper
//! observed that shorter, smaller-handed or less muscular users struggled more with corrections;
//! here that is a hypothesis the physics can confirm or not: a hand stronger than the robot's
//! impedance moves the plates further per round. The arm's pull on a plate held off its path is
//! bounded by the controller's saturation (eq. 9, 14: 30 N at the defaults) and softened by β
//! away from the demonstration (eq. 15), so a hand that can exceed that pull steers the plates
//! as far as it likes in one round, and one that cannot needs more rounds or fails
//! (`experiments/sweeps/user_corrections_strength.toml` goes below the paper's range).
//!
//! Measured per method over all its rounds ([`HandEffort`](crate::execution::HandEffort), accumulated by the session at the
//! 1 kHz cycle where the hand's force is applied), over the same span for both methods: the
//! time the hands are on the arms, and the time from the person's first touch to the task's end
//! (the last moment a plate moved: a correction lasts the execution the person corrects, a
//! demonstration the demonstration); the work ∫|F·v| dt, the force–time ∫|F| dt (what holding
//! a force costs even without motion along it), the peak force (from the physics: the
//! demonstrations squeeze with a set force, `task.demo_squeeze_n`, and the peak is flagged where
//! it is the hand's limit), and the path the hands guided; then the final policy's success
//! (the teacher's last check, plus `protocol.executions` more). Each pair takes six sessions of
//! 10–15 s simulated (demonstration, control, correction and its check, new demonstration and
//! its check), so the default run is about four to five CPU-minutes.
//!
//! [`AlignWithObject`]: crate::teacher::AlignWithObject

mod config;
mod outcome;
mod report;
mod summary;
pub mod task;
pub mod tests_rows;

use std::path::Path;

pub use config::{
    default_config, CorrConfig, CorrProtocol, CorrScene, CorrTask, TeacherPool, BOX_BODY,
};
pub use outcome::{Abilities, Method, MethodOutcome, PairOutcome, PAPER};
pub use report::{at_limit, correlation, Correlation, MethodRow};
pub use task::{box_strokes, run_pair, session_effort, PairSetup};

use crate::experiment::bimanual::TaskError;
use crate::experiment::study::{Metric, Plan, RunRow, Study, StudyError, StudySummary};
use crate::mujoco::Model;

/// The study's one-line description.
pub const ABOUT: &str = "Corrections vs new demonstrations (paper §V-E), a proxy with 12 simulated teachers: box on the crate with 0, 1, 2 waypoints, the box's start offset after the first demonstration, each teacher corrects and re-demonstrates; time, work, peak force, touched path, success.";

/// The study: one unit per (teacher, task).
pub struct UserCorrections;

impl Study for UserCorrections {
    type Config = CorrConfig;
    type Context = Model;
    type Fragment = PairOutcome;

    fn name(&self) -> &'static str {
        "user_corrections"
    }

    fn config(&self, plan: &Plan) -> CorrConfig {
        default_config(plan)
    }

    fn units(&self, config: &CorrConfig) -> Vec<String> {
        config
            .pairs()
            .iter()
            .map(|(t, w)| format!("teacher-{t:02}-waypoints-{w}"))
            .collect()
    }

    fn unit_cost(&self) -> u32 {
        8_000
    }

    fn prepare(&self, config: &CorrConfig) -> Result<Model, StudyError> {
        crate::experiment::bimanual::compile(config.scene_params())
    }

    fn run_unit(
        &self,
        model: &Model,
        config: &CorrConfig,
        index: usize,
    ) -> Result<PairOutcome, StudyError> {
        let (teacher, waypoints) = config.pairs()[index];
        let setup = PairSetup {
            model,
            nominal: config.nominal_start(),
            teacher,
            waypoints,
        };
        Ok(run_pair(&setup, config).map_err(|e: TaskError| e)?)
    }

    fn finish(
        &self,
        config: &CorrConfig,
        outcomes: Vec<PairOutcome>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        summary::finish(config, &outcomes, dir)
    }

    fn runs(&self, _config: &CorrConfig, outcomes: &[PairOutcome]) -> Vec<RunRow> {
        outcomes
            .iter()
            .flat_map(|o| {
                let redo = o.methods.iter().find(|m| m.method == Method::Redemonstrate);
                o.methods.iter().map(move |m| {
                    let rate = report::success_rate(m);
                    // On the correcting row: whether correcting was the cheaper in this pair.
                    let cheaper = |f: fn(&MethodOutcome) -> f64| {
                        (m.method == Method::Correct)
                            .then_some(redo)
                            .flatten()
                            .map(|r| f(m) < f(r))
                    };
                    RunRow {
                        trial: Some(o.teacher),
                        item: Some(o.waypoints),
                        label: m.method.name().to_owned(),
                        metrics: vec![
                            ("hands_on_time_s", Metric::from(m.effort.engaged_s)),
                            ("touch_to_task_end_s", Metric::from(m.span_s)),
                            ("work_j", Metric::from(m.effort.work_j)),
                            ("peak_force_n", Metric::from(m.effort.peak_force_n)),
                            ("touched_path_m", Metric::from(m.effort.path_m)),
                            ("rounds", Metric::from(m.rounds)),
                            ("success_rate", Metric::from(rate)),
                            ("accepted", Metric::Flag(m.accepted)),
                            ("control_success", Metric::Flag(o.control_success)),
                            ("force_max_n", Metric::from(o.abilities.force_max_n)),
                            (
                                "correcting_cheaper_hands_on",
                                Metric::from(cheaper(|x| x.effort.engaged_s)),
                            ),
                            (
                                "correcting_cheaper_touch_to_task_end",
                                Metric::from(cheaper(|x| x.span_s)),
                            ),
                            (
                                "correcting_cheaper_work",
                                Metric::from(cheaper(|x| x.effort.work_j)),
                            ),
                        ],
                    }
                })
            })
            .collect()
    }

    fn headline(&self) -> &'static [&'static str] {
        &[
            "hands_on_time_s",
            "touch_to_task_end_s",
            "work_j",
            "success_rate",
        ]
    }

    fn seed_key(&self) -> Option<&'static str> {
        Some("protocol.seed")
    }
}
