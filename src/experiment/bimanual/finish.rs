//! What every dual-arm study does once its trials have run: the CSV files, the figure, trial
//! 0's kept runs (or every run) as run folders, the video, the README row and the sweep rows.

use std::path::Path;

use super::kept;
use super::outcome::{ReplayRun, TrialOutcome};
use super::report::{self, ExperimentReport};
use super::settings::TrialConfig;
use crate::experiment::config::Protocol;
use crate::experiment::study::{FigureLink, Metric, ResultRow, RunRow, StudyError, StudySummary};
use crate::mujoco::{MjError, Model};
use crate::scene::SceneParams;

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
    /// The paper's correction rounds per trial: (rounds, trials), of its 5 trials.
    pub paper_rounds: &'static [(usize, usize)],
}

/// Writes a dual-arm study's files from its trials and returns its README row and figures,
/// with `extra` appended to the row (study-specific findings): the CSV files and figure, then
/// trial 0's kept runs (`trial_0/runs/NAME/`: trajectory.csv, qpos.csv, the scene as
/// scene.xml and manifest.json, each a folder `simple render` takes; with
/// `protocol.keep_every_run`, every session of every trial instead, see [`kept`]) and, if the `video`
/// section asks for it, their video `NAME.mp4` with a still `NAME_video.png`. `scenes` are the
/// study's scenes as configured, which the runs name.
pub fn finish_trials<T: serde::Serialize, S: serde::Serialize>(
    p: &Presentation,
    parameters: &TrialConfig<T, S>,
    scenes: &[SceneParams],
    outcomes: Vec<TrialOutcome>,
    dir: &Path,
    extra: impl FnOnce(&[TrialOutcome]) -> String,
) -> Result<StudySummary, StudyError> {
    let replays: Vec<ReplayRun> = outcomes
        .first()
        .map(|o| o.replays.clone())
        .unwrap_or_default();
    let report = ExperimentReport {
        name: p.name,
        outcomes,
        paper: p.paper_error_m,
        figure_title: p.figure_title,
        figure_solid: p.figure_solid,
        paper_rounds: p.paper_rounds,
    };
    report.write(dir, parameters).map_err(|e| match e {
        report::ReportError::Io(e) => StudyError::Io(e),
        report::ReportError::Figure(e) => StudyError::Figure(e),
    })?;
    let h = report.headline();
    let mut extra = extra(&report.outcomes);
    extra.push_str(&person_time_text(&report.outcomes));
    let mut figures = vec![FigureLink {
        heading: format!("{} (paper {})", p.name, p.paper_ref),
        alt: p.name.to_owned(),
        path: format!("{0}/{0}.png", p.name),
    }];
    let models = replay_models(&replays, scenes)?;
    if parameters.protocol.keep_every_run {
        kept::write_kept(dir, p.name, &report.outcomes, scenes)?;
    } else {
        kept::write_replays(dir, p.name, &replays, &models)?;
    }
    let video = &parameters.video;
    if video.enabled && !replays.is_empty() {
        let (file, still) = (format!("{}.mp4", p.name), format!("{}_video.png", p.name));
        let segments = replays
            .iter()
            .zip(&models)
            .map(|(r, (model, _))| crate::experiment::movie::Segment {
                model,
                track: crate::execution::replay::QposTrack::new(model, r.frames.clone()),
                log: r.log.clone(),
                title: format!("{}, trial 0: {}", p.name, r.title),
            })
            .collect::<Vec<_>>();
        let outputs = crate::experiment::movie::Outputs {
            video: Some(dir.join(&file)),
            frames_dir: None,
            still: Some(dir.join(&still)),
        };
        crate::experiment::movie::render_headless(&segments, &video.settings(), &outputs)?;
        let shown: Vec<&str> = replays.iter().map(|r| r.title.as_str()).collect();
        extra.push_str(&format!("; [video of trial 0]({0}/{file})", p.name));
        figures.push(FigureLink {
            heading: format!(
                "{} on video: trial 0, {} ([MP4]({}/{file}), {}×{}, {}× real time)",
                p.name,
                shown.join("; "),
                p.name,
                video.width_px,
                video.height_px,
                video.speed
            ),
            alt: format!("{}: a frame of the video", p.name),
            path: format!("{}/{still}", p.name),
        });
    }
    Ok(StudySummary {
        rows: vec![ResultRow {
            what: p.name.to_owned(),
            ours: format!(
                "{} of {} executions succeed against the task's target ({} by the paper's \
                 definition); final error {:.4} ± {:.4} m from the target, {:.4} ± {:.4} m from \
                 the final correction round; correction rounds per trial {:.1} (min {}, max {}; \
                 trials per number of rounds {}, the paper's {}), {} of {} trials capped; negative control succeeded in {} of {} trials \
                 (what failed in it: {}){extra}",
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
                rounds_distribution(report.outcomes.iter().map(|o| o.trial.correction_rounds)),
                rounds_distribution(
                    p.paper_rounds
                        .iter()
                        .flat_map(|&(r, n)| std::iter::repeat_n(r, n))
                ),
                h.capped,
                h.trials,
                h.control_successes,
                h.trials,
                control_failures(&report.outcomes),
            ),
            paper: format!(
                "{} ± {} m from the final correction round; {}",
                p.paper_error_m.0, p.paper_error_m.1, p.paper_note
            ),
        }],
        figures,
    })
}

/// Correction rounds per trial as "2: 3, 3: 2" (rounds: trials), fewest rounds first.
fn rounds_distribution(rounds: impl Iterator<Item = usize>) -> String {
    let mut counts = std::collections::BTreeMap::new();
    for r in rounds {
        *counts.entry(r).or_insert(0usize) += 1;
    }
    counts
        .iter()
        .map(|(r, n)| format!("{r}: {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What failed in the trials' negative controls, each distinct set with its count
/// ("out_of_step+not_lifted × 5"), most frequent first.
fn control_failures(outcomes: &[TrialOutcome]) -> String {
    let mut counts: Vec<(String, usize)> = Vec::new();
    for o in outcomes {
        let f = if o.trial.control_failures.is_empty() {
            "nothing".to_owned()
        } else {
            o.trial.control_failures.clone()
        };
        match counts.iter_mut().find(|(k, _)| *k == f) {
            Some((_, n)) => *n += 1,
            None => counts.push((f, 1)),
        }
    }
    counts.sort_by(|a, b| b.1.cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    counts
        .iter()
        .map(|(f, n)| format!("{f} × {n}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The compiled scene of each kept run, with its MJCF: the study's scene of the name the run
/// gives.
fn replay_models(
    replays: &[ReplayRun],
    scenes: &[SceneParams],
) -> Result<Vec<(Model, String)>, StudyError> {
    replays
        .iter()
        .map(|r| {
            let scene = scenes.iter().find(|s| s.name == r.scene).ok_or_else(|| {
                MjError::InvalidInput(format!("the study has no scene named {:?}", r.scene))
            })?;
            let xml = scene.to_mjcf();
            Ok((Model::from_xml_str(&xml)?, xml))
        })
        .collect()
}

/// The compiled scene of a study, built once per process.
pub fn compile(scene: SceneParams) -> Result<Model, StudyError> {
    Ok(Model::from_xml_str(&scene.to_mjcf())?)
}

/// The person's time per trial, for the README row: hands on the arms and watched, mean and
/// range over the trials, s.
fn person_time_text(outcomes: &[TrialOutcome]) -> String {
    let stats = |f: fn(&TrialOutcome) -> f64| {
        let xs: Vec<f64> = outcomes.iter().map(f).collect();
        let n = xs.len().max(1) as f64;
        let mean = xs.iter().sum::<f64>() / n;
        let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        (mean, lo, hi)
    };
    if outcomes.is_empty() {
        return String::new();
    }
    let (h, hl, hh) = stats(|o| o.person_time.hands_on_s);
    let (w, wl, wh) = stats(|o| o.person_time.watched_s);
    let who = if outcomes.iter().all(|o| o.person.is_some()) {
        "the trial's person"
    } else {
        "the ideal observer"
    };
    format!(
        "; person-time per trial ({who}): hands on {h:.1} s ({hl:.1}–{hh:.1}), first touch to \
         last check {w:.1} s ({wl:.1}–{wh:.1})"
    )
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
                    ("correction_rounds", Metric::from(o.trial.correction_rounds)),
                    ("capped", Metric::Flag(o.trial.capped)),
                    ("control_success", Metric::Flag(o.trial.control_success)),
                    ("control_error_m", Metric::from(o.trial.control_error_m)),
                    ("hands_on_s", Metric::from(o.person_time.hands_on_s)),
                    ("person_time_s", Metric::from(o.person_time.watched_s)),
                ],
            })
        })
        .collect()
}

/// The metrics a sweep of a dual-arm study plots first.
pub const TRIAL_HEADLINE: &[&str] = &["success", "error_m", "correction_rounds"];
