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

pub use report::{
    ExecutionRecord, ExperimentReport, Headline, ReplayRun, TrialOutcome, TrialRecord,
};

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

/// The complete configuration of a dual-arm study: its sizes, the success radius, the video
/// and the study's own parameters.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TrialConfig<P> {
    /// Trials, executions, seed, log rate.
    pub size: RunSize,
    /// An execution succeeds within this distance of the reference, m.
    pub success_radius_m: f64,
    /// The video of trial 0 written beside the figure (None: no video).
    pub video: Option<VideoSpec>,
    /// The study's parameters.
    pub study: P,
}

impl<P: Default> TrialConfig<P> {
    /// The plan's sizes with the study's default parameters, and the plan's video.
    pub fn of_plan(plan: &Plan) -> TrialConfig<P> {
        TrialConfig {
            size: RunSize::of_plan(plan),
            success_radius_m: SUCCESS_RADIUS_M,
            video: Some(if plan.quick {
                VideoSpec::QUICK
            } else {
                VideoSpec::FULL
            }),
            study: P::default(),
        }
    }
}

/// The video of a study's trial 0: its runs in sequence (the failing uncorrected execution,
/// the correction rounds, the first execution of the final policy), replayed from the logged
/// joint positions and rendered headless (EGL) without anti-aliasing or shadows, the fast
/// settings of a software renderer; encoded with libx264 through ffmpeg.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct VideoSpec {
    /// Frame size, pixels.
    pub width: u32,
    /// See `width`.
    pub height: u32,
    /// Frames per second.
    pub fps: u32,
    /// Simulated seconds per second of video.
    pub speed: f64,
    /// The camera, as `experiment::movie::camera` reads it.
    pub camera: &'static str,
    /// libx264's constant rate factor (higher: smaller and blurrier).
    pub crf: u8,
}

/// The view of the videos: a free camera from the front, 30° above the table, looking at a point
/// between the arms' bases and the objects (where the crates and the box are carried) from
/// 1.9 m: closer than the scenes' `front` camera, which frames the whole workspace and shows
/// the 5 cm box of the hand-over only a few pixels wide at 640×360.
pub const VIDEO_CAMERA: &str = "free:0.3,0,0.25,1.9,180,-30";

impl VideoSpec {
    /// `simple reproduce`: 640×360 at 30 fps, twice real time.
    pub const FULL: VideoSpec = VideoSpec {
        width: 640,
        height: 360,
        fps: 30,
        speed: 2.0,
        camera: VIDEO_CAMERA,
        crf: 18,
    };
    /// `simple reproduce --quick`: a small, fast one (320×180 at 15 fps, four times real
    /// time), so that CI also renders and encodes a video.
    pub const QUICK: VideoSpec = VideoSpec {
        width: 320,
        height: 180,
        fps: 15,
        speed: 4.0,
        camera: VIDEO_CAMERA,
        crf: 28,
    };

    fn settings(&self) -> crate::experiment::movie::MovieSettings {
        crate::experiment::movie::MovieSettings {
            width: self.width,
            height: self.height,
            fps: self.fps,
            speed: self.speed,
            camera: self.camera.to_owned(),
            crf: self.crf,
            samples: 0,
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

/// Writes a dual-arm study's files from its trials and returns its README row and figures,
/// with `extra` appended to the row (study-specific findings): the CSV files and figure, then
/// trial 0's runs (`trial_0/runs/NAME/`: trajectory.csv, qpos.csv, manifest.json, each a
/// folder `simple render` takes) and, if the configuration asks for it, their video
/// `NAME.mp4` with a still `NAME_video.png`.
pub fn finish_trials<P: serde::Serialize>(
    p: &Presentation,
    parameters: &TrialConfig<P>,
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
    };
    report.write(dir, parameters).map_err(|e| match e {
        report::ReportError::Io(e) => StudyError::Io(e),
        report::ReportError::Figure(e) => StudyError::Figure(e),
    })?;
    let h = report.headline();
    let mut extra = extra(&report.outcomes);
    let mut figures = vec![FigureLink {
        heading: format!("{} (paper {})", p.name, p.paper_ref),
        alt: p.name.to_owned(),
        path: format!("{0}/{0}.png", p.name),
    }];
    let models = replay_models(&replays)?;
    write_replays(dir, p.name, &replays, &models)?;
    if let (Some(spec), false) = (parameters.video, replays.is_empty()) {
        let (video, still) = (format!("{}.mp4", p.name), format!("{}_video.png", p.name));
        let segments = replays
            .iter()
            .zip(&models)
            .map(|(r, model)| crate::experiment::movie::Segment {
                model,
                track: crate::execution::replay::QposTrack::new(model, r.frames.clone()),
                log: r.log.clone(),
                title: format!("{}, trial 0: {}", p.name, r.title),
            })
            .collect::<Vec<_>>();
        let outputs = crate::experiment::movie::Outputs {
            video: Some(dir.join(&video)),
            frames_dir: None,
            still: Some(dir.join(&still)),
        };
        crate::experiment::movie::render_headless(&segments, &spec.settings(), &outputs)?;
        let shown: Vec<&str> = replays.iter().map(|r| r.title.as_str()).collect();
        extra.push_str(&format!("; [video of trial 0]({0}/{video})", p.name));
        figures.push(FigureLink {
            heading: format!(
                "{} on video: trial 0, {} ([MP4]({}/{video}), {}×{}, {}× real time)",
                p.name,
                shown.join("; "),
                p.name,
                spec.width,
                spec.height,
                spec.speed
            ),
            alt: format!("{}: a frame of the video", p.name),
            path: format!("{}/{still}", p.name),
        });
    }
    Ok(StudySummary {
        rows: vec![ResultRow {
            what: p.name.to_owned(),
            ours: format!(
                "{} of {} executions succeed, final error {:.4} ± {:.4} m, {:.1} correction rounds per trial{extra}",
                h.successes, h.executions, h.error_mean_m, h.error_std_m, h.rounds_mean
            ),
            paper: format!("{} ± {} m", p.paper_error_m.0, p.paper_error_m.1),
        }],
        figures,
    })
}

/// The compiled scene of each replayed run (presets compiled once each).
fn replay_models(replays: &[ReplayRun]) -> Result<Vec<Model>, StudyError> {
    let presets = crate::scene::SceneParams::all();
    replays
        .iter()
        .map(|r| {
            let params = presets
                .iter()
                .find(|p| p.name == r.scene)
                .cloned()
                .ok_or_else(|| {
                    MjError::InvalidInput(format!("no scene preset named {:?}", r.scene))
                })?;
            compile(params)
        })
        .collect()
}

/// Writes each replayed run into `dir/trial_0/runs/NAME/`: trajectory.csv, qpos.csv and a
/// manifest naming the scene preset.
fn write_replays(
    dir: &Path,
    study: &str,
    replays: &[ReplayRun],
    models: &[Model],
) -> Result<(), StudyError> {
    for (r, model) in replays.iter().zip(models) {
        let run_dir = dir.join("trial_0").join("runs").join(&r.name);
        std::fs::create_dir_all(&run_dir).map_err(|e| crate::io::IoError::new(&run_dir, e))?;
        crate::execution::replay::write_run_files(&run_dir, model, &r.log, &r.frames)?;
        let parameters = serde_json::json!({
            "scene_preset": r.scene,
            "trial": 0,
            "run": r.name,
            "title": r.title,
        });
        crate::io::write_manifest(
            &run_dir,
            &format!("{study}/trial_0/{}", r.name),
            &parameters,
        )?;
    }
    Ok(())
}

/// The compiled scene of a study, built once per process.
pub fn compile(scene: crate::scene::SceneParams) -> Result<Model, StudyError> {
    Ok(Model::from_xml_str(&scene.to_mjcf())?)
}
