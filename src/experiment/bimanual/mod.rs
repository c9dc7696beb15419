//! The paper's three dual-arm experiments (§V-A–C) in simulation, with the simulated teacher:
//! [`crate_async`] (separate demonstrations synchronised by corrections), [`crate_sync`] (one
//! bimanual demonstration, reshaped for a higher crate) and [`handover`] (gripper hand-over
//! with drag-to-restart). Each is a [`Study`](super::study::Study) whose unit is one trial.
//!
//! Protocol (paper §V: 5 trials, the final policy executed 5 times in each): per trial, its own
//! teaching and corrections from a seed (teacher speed and tremor, object start pose ± 1 cm,
//! our choice), then the executions of the final policy, each with the object put back by hand
//! (± 1 cm). The metric is the final object position against the final correction round's
//! (paper §V-A); an execution succeeds when the object ends within [`SUCCESS_RADIUS_M`] of it.

pub mod crate_async;
pub mod crate_sync;
pub mod crate_task;
pub mod handover;
pub mod objects;
pub mod report;
pub mod teaching;

use std::path::Path;

pub use report::{ExecutionRecord, ExperimentReport, Headline, TrialOutcome, TrialRecord};

use super::study::{FigureLink, Plan, ResultRow, StudyError, StudySummary};
use crate::execution::{SessionError, SessionParams};
use crate::mujoco::{MjError, Model};
use crate::robot::Side;

/// Sizes, seed and logging of a run of one study (paper: 5 trials × 5 executions).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunSize {
    /// Trials, each with its own teaching and corrections.
    pub trials: usize,
    /// Executions of each trial's final policy.
    pub executions: usize,
    /// Seed: trial k draws its teacher and object poses from (seed, k).
    pub seed: u64,
    /// Rate of the per-execution time series, Hz.
    pub log_rate_hz: f64,
}

impl RunSize {
    /// `base` with this run's log rate.
    pub fn session(&self, base: &SessionParams) -> SessionParams {
        SessionParams {
            log_rate_hz: self.log_rate_hz,
            ..base.clone()
        }
    }

    /// The paper's sizes (5 × 5) or quick ones (1 × 2), with the plan's seed and log rate.
    pub fn of_plan(plan: &Plan) -> RunSize {
        RunSize {
            trials: if plan.quick { 1 } else { 5 },
            executions: if plan.quick { 2 } else { 5 },
            seed: plan.seed,
            log_rate_hz: plan.log_rate_hz,
        }
    }
}

impl Default for RunSize {
    fn default() -> RunSize {
        RunSize {
            trials: 5,
            executions: 5,
            seed: 0,
            log_rate_hz: 50.0,
        }
    }
}

/// Problems of a dual-arm task.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    /// MuJoCo failed, or a name is not in the scene.
    #[error(transparent)]
    Engine(#[from] MjError),
    /// A session could not be set up.
    #[error(transparent)]
    Session(#[from] SessionError),
    /// A recording lacks an arm the task needs.
    #[error("the recording has no {side} arm")]
    MissingArm {
        /// The arm.
        side: Side,
    },
    /// The demonstration never opened the gripper again after grasping.
    #[error("the {side} demonstration never released the object")]
    NeverReleased {
        /// The arm.
        side: Side,
    },
}

/// The success radius around the reference object position, m: 5 cm, our choice (the paper
/// states no radius, only that every placement was correct, §V-A).
pub const SUCCESS_RADIUS_M: f64 = 0.05;

/// The complete configuration of a dual-arm study: its sizes, the success radius and the
/// study's own parameters.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TrialConfig<P> {
    /// Trials, executions, seed, log rate.
    pub size: RunSize,
    /// An execution succeeds within this distance of the reference, m.
    pub success_radius_m: f64,
    /// The study's parameters.
    pub study: P,
}

impl<P: Default> TrialConfig<P> {
    /// The plan's sizes with the study's default parameters.
    pub fn of_plan(plan: &Plan) -> TrialConfig<P> {
        TrialConfig {
            size: RunSize::of_plan(plan),
            success_radius_m: SUCCESS_RADIUS_M,
            study: P::default(),
        }
    }
}

/// The unit ids of a dual-arm study: one per trial.
pub fn trial_units(size: &RunSize) -> Vec<String> {
    (0..size.trials).map(|k| format!("trial-{k:02}")).collect()
}

/// A dual-arm study as the README and its figure present it.
pub struct Presentation {
    /// The study's name.
    pub name: &'static str,
    /// The figure's title.
    pub figure_title: &'static str,
    /// The series of trial 0 drawn solid in the figure.
    pub figure_solid: &'static str,
    /// The paper's section and figure.
    pub paper_ref: &'static str,
    /// The paper's final object error, mean and std, m.
    pub paper_error_m: (f64, f64),
}

/// Writes a dual-arm study's files from its trials and returns its README row and figure,
/// with `extra` appended to the row (study-specific findings).
pub fn finish_trials(
    p: &Presentation,
    parameters: &impl serde::Serialize,
    outcomes: Vec<TrialOutcome>,
    dir: &Path,
    extra: impl FnOnce(&[TrialOutcome]) -> String,
) -> Result<StudySummary, StudyError> {
    let report = ExperimentReport {
        name: p.name,
        outcomes,
        paper: p.paper_error_m,
        figure_title: p.figure_title,
        figure_solid: p.figure_solid,
    };
    report.write(dir, parameters).map_err(|e| match e {
        report::ReportError::Io(e) => StudyError::Io(e),
        report::ReportError::Figure(e) => StudyError::Figure(e),
    })?;
    let h = report.headline();
    let extra = extra(&report.outcomes);
    Ok(StudySummary {
        rows: vec![ResultRow {
            what: p.name.to_owned(),
            ours: format!(
                "{} of {} executions succeed, final error {:.4} ± {:.4} m, {:.1} correction rounds per trial{extra}",
                h.successes, h.executions, h.error_mean_m, h.error_std_m, h.rounds_mean
            ),
            paper: format!("{} ± {} m", p.paper_error_m.0, p.paper_error_m.1),
        }],
        figures: vec![FigureLink {
            heading: format!("{} (paper {})", p.name, p.paper_ref),
            alt: p.name.to_owned(),
            path: format!("{0}/{0}.png", p.name),
        }],
    })
}

/// The compiled scene of a study, built once per process.
pub fn compile(scene: crate::scene::SceneParams) -> Result<Model, StudyError> {
    Ok(Model::from_xml_str(&scene.to_mjcf())?)
}
