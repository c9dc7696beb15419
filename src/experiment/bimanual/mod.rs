//! The paper's three dual-arm experiments (§V-A–C) in simulation, with the simulated teacher:
//! [`crate_async`] (separate demonstrations synchronised by corrections), [`crate_sync`] (one
//! bimanual demonstration, reshaped for a higher crate) and [`handover`] (gripper hand-over
//! with drag-to-restart). Each is a [`Study`](super::study::Study) whose unit is one trial.
//!
//! Protocol (paper §V: 5 trials, the final policy executed 5 times in each): per trial, its own
//! teaching from a seed (teacher speed and tremor, object start pose ± 1 cm, our choice); the
//! uncorrected policy (the negative control); correction rounds only while an execution fails
//! as a person judges it ([`rounds`]); then the executions of the final policy, each with the
//! object put back by hand. An execution succeeds when the object ends upright within
//! [`SUCCESS_RADIUS_M`] of the task's target and nothing else failed; the paper's metric (the
//! final object position against the final correction round's, §V-A) is reported beside it.

pub mod crate_async;
pub mod crate_sync;
pub mod crate_task;
pub mod handover;
pub mod objects;
pub mod report;
pub mod rounds;
pub mod teaching;

use std::path::Path;

pub use report::{ExecutionRecord, ExperimentReport, Headline, TrialOutcome, TrialRecord};

use super::config::{self, ControllerConfig, ExecutionConfig, PolicyConfig, Protocol};
use super::study::{FigureLink, Metric, Plan, ResultRow, RunRow, StudyError, StudySummary};
use crate::execution::{SessionError, SessionParams};
use crate::mujoco::{MjError, Model};
use crate::robot::Side;
use crate::scene::{CrateSpec, SceneParams};
use crate::teacher::HandParams;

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

/// The success radius around the reference object position, m (5 cm, our choice: the
/// paper reports the placements, not a radius): the default of `protocol.success_radius_m`.
pub const SUCCESS_RADIUS_M: f64 = 0.05;

/// The complete configuration of a dual-arm study: the shared sections and the study's own
/// scene and task parameters.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrialConfig<T, S> {
    /// Trials, executions, seed, success radius, logging.
    pub protocol: Protocol,
    /// Each arm's GGP.
    pub policy: PolicyConfig,
    /// The impedance controller and the coupling.
    pub controller: ControllerConfig,
    /// How sessions start and end.
    pub execution: ExecutionConfig,
    /// The simulated person's hand.
    pub teacher: HandParams,
    /// The scene: the object and what it rests on.
    pub scene: S,
    /// The study's own parameters.
    pub task: T,
}

impl<T: Default, S: Default> TrialConfig<T, S> {
    /// The paper's sizes (5 × 5) or quick ones (1 × 2), with the plan's seed and log rate,
    /// and the sections' defaults.
    pub fn of_plan(plan: &Plan) -> TrialConfig<T, S> {
        TrialConfig {
            protocol: Protocol {
                trials: if plan.quick { 1 } else { 5 },
                executions: if plan.quick { 2 } else { 5 },
                seed: plan.seed,
                log_rate_hz: plan.log_rate_hz,
                ..Protocol::default()
            },
            policy: PolicyConfig::default(),
            controller: ControllerConfig::default(),
            execution: ExecutionConfig::default(),
            teacher: HandParams::default(),
            scene: S::default(),
            task: T::default(),
        }
    }
}

impl<T, S> TrialConfig<T, S> {
    /// The session parameters, following body `object`.
    pub fn session(&self, object: &str) -> SessionParams {
        config::session_params(
            &self.policy,
            &self.controller,
            &self.execution,
            self.protocol.log_rate_hz,
            Some(object),
        )
    }
}

/// The crate scenes (crate_async; crate_sync, whose corrections and executions have the crate
/// on a support).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrateScene {
    /// The crate.
    #[serde(rename = "crate")]
    pub crate_box: CrateSpec,
    /// Sliding friction of the plates' pads (1.5, our choice: a high-grip foam).
    pub pad_friction: f64,
    /// Time constant of the foam's contact, s (MuJoCo solref; 0.2, measured to compress by
    /// about 3 cm under a 50 N squeeze, tests/crate_grasp.rs).
    pub foam_time_constant_s: f64,
    /// Height of the support the crate stands on in crate_sync's corrections and
    /// executions, m (0.12, our choice).
    pub support_height_m: f64,
    /// The crate is put down within ± this of its nominal position on x and y, m (1 cm).
    pub start_jitter_m: f64,
}

impl Default for CrateScene {
    fn default() -> CrateScene {
        let d = SceneParams::dual_panda();
        CrateScene {
            crate_box: CrateSpec::default(),
            pad_friction: d.pad_friction,
            foam_time_constant_s: d.foam_solref[0],
            support_height_m: crate::scene::CRATE_SUPPORT_HEIGHT,
            start_jitter_m: 0.01,
        }
    }
}

impl CrateScene {
    /// The scene with the crate on the table.
    pub fn low(&self) -> SceneParams {
        self.soften(SceneParams::crate_scene_with(&self.crate_box))
    }

    /// The scene with the crate on its support.
    pub fn high(&self) -> SceneParams {
        self.soften(SceneParams::crate_high_with(
            &self.crate_box,
            self.support_height_m,
        ))
    }

    fn soften(&self, mut p: SceneParams) -> SceneParams {
        p.pad_friction = self.pad_friction;
        p.foam_solref[0] = self.foam_time_constant_s;
        p
    }
}

/// The hand-over box.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxScene {
    /// Mass, kg (0.1).
    pub box_mass_kg: f64,
    /// Sliding friction (1.0).
    pub box_friction: f64,
    /// The box starts within ± this of its spot on x and y, m (1 cm).
    pub start_jitter_m: f64,
    /// The experimenter puts the box down for each execution within ± this of its spot, m
    /// (2 cm: a person's hand).
    pub replace_jitter_m: f64,
    /// ... turned within ± this about z, degrees (10°).
    pub replace_yaw_deg: f64,
}

impl Default for BoxScene {
    fn default() -> BoxScene {
        BoxScene {
            box_mass_kg: 0.1,
            box_friction: 1.0,
            start_jitter_m: 0.01,
            replace_jitter_m: 0.02,
            replace_yaw_deg: 10.0,
        }
    }
}

impl BoxScene {
    /// The hand-over scene with this box.
    pub fn scene(&self) -> SceneParams {
        let mut p = SceneParams::handover();
        if let Some(b) = p.objects.first_mut() {
            b.mass = self.box_mass_kg;
            b.friction = self.box_friction;
        }
        p
    }
}

/// The unit ids of a dual-arm study: one per trial.
pub fn trial_units(protocol: &Protocol) -> Vec<String> {
    (0..protocol.trials)
        .map(|k| format!("trial-{k:02}"))
        .collect()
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
    /// What else the paper reports (successes, correction rounds).
    pub paper_note: &'static str,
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
                "{} of {} executions succeed against the task's target ({} by the paper's \
                 definition); final error {:.4} ± {:.4} m from the target, {:.4} ± {:.4} m from \
                 the final correction round; correction rounds per trial {:.1} (min {}, max {}), \
                 {} of {} trials capped; negative control succeeded in {} of {} trials{extra}",
                h.successes,
                h.executions,
                h.successes_ref,
                h.error_mean_m,
                h.error_std_m,
                h.error_ref_mean_m,
                h.error_ref_std_m,
                h.rounds_mean,
                h.rounds_min,
                h.rounds_max,
                h.capped,
                h.trials,
                h.control_successes,
                h.trials,
            ),
            paper: format!(
                "{} ± {} m from the final correction round; {}",
                p.paper_error_m.0, p.paper_error_m.1, p.paper_note
            ),
        }],
        figures: vec![FigureLink {
            heading: format!("{} (paper {})", p.name, p.paper_ref),
            alt: p.name.to_owned(),
            path: format!("{0}/{0}.png", p.name),
        }],
    })
}

/// The compiled scene of a study, built once per process.
pub fn compile(scene: SceneParams) -> Result<Model, StudyError> {
    Ok(Model::from_xml_str(&scene.to_mjcf())?)
}

/// A dual-arm study's sweep rows: one per execution, with its trial's corrections.
pub fn trial_runs(name: &str, outcomes: &[TrialOutcome]) -> Vec<RunRow> {
    outcomes
        .iter()
        .flat_map(|o| {
            o.executions.iter().map(move |e| RunRow {
                trial: Some(e.trial),
                item: Some(e.execution),
                label: name.to_owned(),
                metrics: vec![
                    ("success", Metric::Flag(e.success)),
                    ("success_ref", Metric::Flag(e.success_ref)),
                    ("error_m", Metric::from(e.error_m)),
                    ("error_ref_m", Metric::from(e.error_ref_m)),
                    ("tilt_deg", Metric::from(e.tilt_deg)),
                    ("max_slip_m", Metric::from(e.max_slip_m)),
                    ("arrival_gap_s", Metric::from(e.arrival_gap_s)),
                    ("duration_s", Metric::from(e.duration_s)),
                    (
                        "correction_rounds",
                        Metric::from(o.trial.correction_rounds as f64),
                    ),
                    ("capped", Metric::Flag(o.trial.capped)),
                    ("control_success", Metric::Flag(o.trial.control_success)),
                    ("control_error_m", Metric::from(o.trial.control_error_m)),
                ],
            })
        })
        .collect()
}

/// The metrics a sweep of a dual-arm study plots first.
pub const TRIAL_HEADLINE: &[&str] = &["success", "error_m", "correction_rounds"];
