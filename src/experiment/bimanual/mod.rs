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
//!
//! Trial 0 also keeps the runs a person would want to watch (the uncorrected execution, the
//! first correction round, the first execution of the final policy) with the scene's full
//! `qpos` at every logged instant; [`finish_trials`] writes them as run folders for
//! `simple render` and, as the `video` section asks ([`VideoConfig`]), renders them in
//! sequence into the study's video. Keeping them draws nothing from any random stream, so the
//! CSV results do not depend on the video.

pub mod crate_async;
pub mod crate_sync;
pub mod crate_task;
pub mod error;
pub mod finish;
pub mod handover;
pub mod kept;
pub mod objects;
pub mod outcome;
pub mod report;
pub mod rounds;
pub mod scaffold;
pub mod scenes;
pub mod settings;
pub mod teaching;
pub mod tests_table;

pub use error::TaskError;
pub use finish::{compile, finish_trials, trial_runs, trial_units, Presentation, TRIAL_HEADLINE};
pub use kept::RUN_SCENE_FILE;
pub use outcome::{
    ExecutionRecord, KeptRun, ReplayRun, RunKind, RunVerdict, TrialOutcome, TrialRecord,
};
pub use report::{ExperimentReport, Headline};
pub use scaffold::DualArmTask;
pub use scenes::{BoxScene, CrateScene, PutBackAround, NOSLIP_ITERATIONS};
pub use settings::{TrialConfig, VideoConfig, VIDEO_CAMERA};

pub use crate::experiment::config::SUCCESS_RADIUS_M;
