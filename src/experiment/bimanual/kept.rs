//! Every session of a dual-arm study kept as a run folder (`protocol.keep_every_run`, off by
//! default so that `results/` stays small): each demonstration, correction and execution of
//! every trial becomes `trial_K/runs/NAME/` with `trajectory.csv`, `qpos.csv`, the scene it
//! ran in (`scene.xml`) and a manifest that says what the run was ([`RunKind`]), where it
//! came in the trial, and how the person judged it ([`RunVerdict`]). These are the folders
//! `simple render` replays and `simple export lerobot` turns into episodes.
//!
//! Keeping draws nothing from any random stream, so the CSV results do not depend on it.

use std::collections::BTreeMap;
use std::path::Path;

use super::outcome::{KeptRun, ReplayRun, RunKind, RunVerdict, TrialOutcome};
use crate::execution::SessionResult;
use crate::experiment::study::StudyError;
use crate::mujoco::{MjError, Model};
use crate::scene::SceneParams;
use crate::teacher::Verdict;

/// The scene of a kept run, in its folder.
pub const RUN_SCENE_FILE: &str = "scene.xml";

impl TrialOutcome {
    /// Keeps a whole session as a run folder if the study keeps every run
    /// (`keep_all_runs`; a no-op otherwise).
    pub fn keep(
        &mut self,
        name: &str,
        kind: RunKind,
        scene: &str,
        result: &SessionResult,
        verdict: Option<&Verdict>,
    ) {
        self.count_person_time(kind, result);
        let all = (f64::NEG_INFINITY, f64::INFINITY);
        self.keep_part(name, kind, scene, result, verdict, all);
    }

    /// Adds a session to the person's time: demonstrations and corrections to the hands-on
    /// time (the longer of the two hands' engaged times) and, with the checks they watch
    /// (uncorrected and after each round), to the watched time; executions of the final
    /// policy not at all.
    fn count_person_time(&mut self, kind: RunKind, result: &SessionResult) {
        let taught = matches!(kind, RunKind::Demonstration | RunKind::Correction);
        if taught {
            let engaged = result
                .effort
                .iter()
                .map(|e| e.engaged_s)
                .fold(0.0, f64::max);
            self.person_time.hands_on_s += engaged;
        }
        if taught || kind == RunKind::Attempt {
            self.person_time.watched_s += result.duration;
        }
    }

    /// [`TrialOutcome::keep`] of the part of a session with simulation time in
    /// [`from_s`, `until_s`) (the hand-over's executions share one session).
    pub fn keep_part(
        &mut self,
        name: &str,
        kind: RunKind,
        scene: &str,
        result: &SessionResult,
        verdict: Option<&Verdict>,
        (from_s, until_s): (f64, f64),
    ) {
        if !self.keep_all_runs {
            return;
        }
        let inside = |t: f64| t >= from_s - 1e-9 && t < until_s - 1e-9;
        let run = ReplayRun {
            name: name.to_owned(),
            title: name.replace('_', " "),
            scene: scene.to_owned(),
            log: result
                .log
                .iter()
                .filter(|r| inside(r.t_s))
                .copied()
                .collect(),
            frames: result
                .frames
                .iter()
                .filter(|f| inside(f.t_s))
                .cloned()
                .collect(),
        };
        self.kept.push(KeptRun {
            run,
            kind,
            order: self.kept.len(),
            verdict: verdict.map(RunVerdict::from),
        });
    }
}

/// The manifest parameters of a run folder of trial `trial`.
pub fn run_parameters(
    run: &ReplayRun,
    trial: usize,
    kind: RunKind,
    order: Option<usize>,
    verdict: Option<&RunVerdict>,
) -> serde_json::Value {
    let mut p = serde_json::json!({
        "scene": RUN_SCENE_FILE,
        "scene_name": run.scene,
        "trial": trial,
        "run": run.name,
        "title": run.title,
        "kind": kind.name(),
    });
    if let Some(order) = order {
        p["order"] = order.into();
    }
    if let Some(v) = verdict {
        p["verdict"] = serde_json::to_value(v).expect("plain data serialises");
    }
    p
}

/// Writes a run into `dir/trial_K/runs/NAME/`: trajectory.csv, qpos.csv, the scene it ran in
/// (scene.xml, as configured) and a manifest naming it.
pub(super) fn write_run(
    dir: &Path,
    study: &str,
    trial: usize,
    run: &ReplayRun,
    (model, xml): (&Model, &str),
    parameters: &serde_json::Value,
) -> Result<(), StudyError> {
    let run_dir = dir
        .join(format!("trial_{trial}"))
        .join("runs")
        .join(&run.name);
    std::fs::create_dir_all(&run_dir).map_err(|e| crate::io::IoError::new(&run_dir, e))?;
    crate::execution::replay::write_run_files(&run_dir, model, &run.log, &run.frames)?;
    crate::io::write_atomic(&run_dir.join(RUN_SCENE_FILE), xml.as_bytes())?;
    crate::io::write_manifest(
        &run_dir,
        &format!("{study}/trial_{trial}/{}", run.name),
        parameters,
    )?;
    Ok(())
}

/// The compiled scenes (with their MJCF) that `runs` name, from the study's `scenes`.
pub fn scene_models<'a>(
    runs: impl Iterator<Item = &'a ReplayRun>,
    scenes: &[SceneParams],
) -> Result<BTreeMap<String, (Model, String)>, StudyError> {
    let mut models = BTreeMap::new();
    for r in runs {
        if models.contains_key(&r.scene) {
            continue;
        }
        let scene = scenes.iter().find(|s| s.name == r.scene).ok_or_else(|| {
            MjError::InvalidInput(format!("the study has no scene named {:?}", r.scene))
        })?;
        let xml = scene.to_mjcf();
        models.insert(r.scene.clone(), (Model::from_xml_str(&xml)?, xml));
    }
    Ok(models)
}

/// Writes every kept run of every trial as its run folder.
pub(super) fn write_kept(
    dir: &Path,
    study: &str,
    outcomes: &[TrialOutcome],
    scenes: &[SceneParams],
) -> Result<(), StudyError> {
    let models = scene_models(
        outcomes.iter().flat_map(|o| &o.kept).map(|k| &k.run),
        scenes,
    )?;
    for o in outcomes {
        for k in &o.kept {
            let (model, xml) = &models[&k.run.scene];
            let p = run_parameters(
                &k.run,
                o.trial.trial,
                k.kind,
                Some(k.order),
                k.verdict.as_ref(),
            );
            write_run(dir, study, o.trial.trial, &k.run, (model, xml), &p)?;
        }
    }
    Ok(())
}

/// Writes trial 0's replays (the runs its video shows) as run folders.
pub(super) fn write_replays(
    dir: &Path,
    study: &str,
    replays: &[ReplayRun],
    models: &[(Model, String)],
) -> Result<(), StudyError> {
    for (r, (model, xml)) in replays.iter().zip(models) {
        let p = run_parameters(r, 0, RunKind::of_name(&r.name), None, None);
        write_run(dir, study, 0, r, (model, xml), &p)?;
    }
    Ok(())
}
