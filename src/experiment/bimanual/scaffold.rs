//! One scaffold for the dual-arm studies: a [`DualArmTask`] gives only what is its own (its
//! task and scene sections, its compiled scenes, one trial: teaching, corrections and the
//! judge's criteria, and the finding its README row adds), and is a [`Study`] through the
//! impl below: one unit per trial, the files, figure, run folders and video of
//! [`finish_trials`], the sweep rows of [`trial_runs`], seeded by `protocol.seed`.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::error::TaskError;
use super::finish::{finish_trials, trial_runs, trial_units, Presentation, TRIAL_HEADLINE};
use super::outcome::TrialOutcome;
use super::settings::TrialConfig;
use crate::experiment::study::{read_shared, Plan, RunRow, Study, StudyError, StudySummary};
use crate::scene::SceneParams;

/// What one dual-arm study is made of beside the shared machinery.
pub trait DualArmTask: Sync {
    /// The study's `task` section.
    type Task: Serialize + DeserializeOwned + Clone + Send + Sync;
    /// The study's `scene` section.
    type Scene: Serialize + DeserializeOwned + Clone + Send + Sync;
    /// What every trial shares (the compiled scenes).
    type Context: Send + Sync;

    /// How the README and the figure present it (its name is the study's).
    fn presentation(&self) -> &'static Presentation;
    /// The configuration a plan asks for.
    fn config(&self, plan: &Plan) -> TrialConfig<Self::Task, Self::Scene>;
    /// The scenes its runs ran in, as configured (the kept runs name them).
    fn scenes(&self, config: &TrialConfig<Self::Task, Self::Scene>) -> Vec<SceneParams>;
    /// Compiles what every trial shares, and checks the video's camera against it.
    fn prepare(
        &self,
        config: &TrialConfig<Self::Task, Self::Scene>,
    ) -> Result<Self::Context, StudyError>;
    /// Trial `trial`: its teaching, the uncorrected control, the correction rounds and the
    /// executions of the final policy.
    fn run_trial(
        &self,
        context: &Self::Context,
        config: &TrialConfig<Self::Task, Self::Scene>,
        trial: usize,
    ) -> Result<TrialOutcome, TaskError>;
    /// What the study's README row adds to the shared columns (e.g. "; plates arrive up to
    /// 1.51 s apart uncorrected, …").
    fn finding(&self, outcomes: &[TrialOutcome]) -> String;
}

impl<X: DualArmTask> Study for X {
    type Config = TrialConfig<X::Task, X::Scene>;
    type Context = X::Context;
    type Fragment = TrialOutcome;

    fn name(&self) -> &'static str {
        self.presentation().name
    }

    fn config(&self, plan: &Plan) -> Self::Config {
        DualArmTask::config(self, plan)
    }

    fn units(&self, config: &Self::Config) -> Vec<String> {
        trial_units(&config.protocol)
    }

    fn unit_cost(&self) -> u32 {
        10_000
    }

    fn prepare(&self, config: &Self::Config) -> Result<X::Context, StudyError> {
        DualArmTask::prepare(self, config)
    }

    fn run_unit(
        &self,
        context: &X::Context,
        config: &Self::Config,
        index: usize,
    ) -> Result<TrialOutcome, StudyError> {
        Ok(self.run_trial(context, config, index)?)
    }

    fn finish(
        &self,
        config: &Self::Config,
        outcomes: Vec<TrialOutcome>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        let scenes = self.scenes(config);
        finish_trials(self.presentation(), config, &scenes, outcomes, dir, |o| {
            self.finding(o)
        })
    }

    fn runs(&self, _config: &Self::Config, outcomes: &[TrialOutcome]) -> Vec<RunRow> {
        trial_runs(self.presentation().name, outcomes)
    }

    fn headline(&self) -> &'static [&'static str] {
        TRIAL_HEADLINE
    }

    fn seed_key(&self) -> Option<&'static str> {
        Some("protocol.seed")
    }

    /// The study, the trial and the configuration but for what only the finishing reads
    /// (whether every session is kept as a run folder, whether the video is rendered): the
    /// simulation is the same whatever they say (another study, such as `lerobot`, may keep
    /// trials of this one it would not).
    fn shared_key(&self, config: &Self::Config, index: usize) -> Option<String> {
        let mut simulated = config.clone();
        simulated.protocol.keep_every_run = false;
        simulated.video.enabled = false;
        let json = serde_json::to_string(&simulated).ok()?;
        Some(format!("{} trial {index} {json}", self.presentation().name))
    }

    /// The trial with every session kept ([`TrialOutcome::kept`]), whatever the study keeps.
    fn run_shared(
        &self,
        context: &X::Context,
        config: &Self::Config,
        index: usize,
    ) -> Result<Vec<u8>, StudyError> {
        let mut every_run = config.clone();
        every_run.protocol.keep_every_run = true;
        let outcome = self.run_trial(context, &every_run, index)?;
        Ok(serde_json::to_vec(&outcome).expect("fragments are plain data"))
    }

    /// The shared trial less the sessions this configuration does not keep.
    fn shared_fragment(
        &self,
        config: &Self::Config,
        index: usize,
        shared: &[u8],
    ) -> Result<TrialOutcome, StudyError> {
        let mut outcome: TrialOutcome = read_shared(self.presentation().name, index, shared)?;
        if !config.protocol.keep_every_run {
            outcome.kept.clear();
        }
        Ok(outcome)
    }
}
