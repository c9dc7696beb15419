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
pub mod handover;
pub mod kept;
pub mod objects;
pub mod report;
pub mod rounds;
pub mod teaching;
pub mod tests_table;
pub mod user_corrections;
pub mod user_teleop;

use std::path::Path;

pub use report::{
    ExecutionRecord, ExperimentReport, Headline, ReplayRun, TrialOutcome, TrialRecord,
};

use super::config::{self, ControllerConfig, ExecutionConfig, PolicyConfig, Protocol};
use super::study::{FigureLink, Metric, Plan, ResultRow, RunRow, StudyError, StudySummary};
use crate::execution::SessionParams;
use crate::mujoco::{MjError, Model};
use crate::scene::{CrateSpec, SceneParams};
use crate::teacher::HandParams;

pub use crate::experiment::config::SUCCESS_RADIUS_M;
pub use error::TaskError;

/// The complete configuration of a dual-arm study: the shared sections, the video and the
/// study's own scene and task parameters.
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
    /// The video of trial 0 (a configuration without this section, such as the manifest of a
    /// run from before videos, gets the full one).
    #[serde(default)]
    pub video: VideoConfig,
}

impl<T: Default, S: Default> TrialConfig<T, S> {
    /// The paper's sizes (5 × 5) or quick ones (1 × 2), with the plan's seed and log rate,
    /// and the sections' defaults, with what the paper's dual-arm experiments ran:
    /// - the GGP as the authors' code (`policy.uncertainty = "authors_code"`): the paper's
    ///   robot experiments were run with it (SIMPLe at bcd86cb, "final experiments done for
    ///   the last round of review"), and the text leaves the time term's clip, the look-ahead
    ///   and the belief's step open;
    /// - the arms coupled in their executions (§IV-E, K_c = 800 N/m at paper time;
    ///   `controller.coupling`), while the demonstrations and corrections are recorded
    ///   uncoupled, as the authors' system records them ([`TrialConfig::correction_session`]);
    /// - the grippers closing at the Franka Hand's bounded speed
    ///   (`execution.gripper_speed_limited`).
    pub fn of_plan(plan: &Plan) -> TrialConfig<T, S> {
        TrialConfig {
            protocol: Protocol {
                trials: if plan.quick { 1 } else { 5 },
                executions: if plan.quick { 2 } else { 5 },
                seed: plan.seed,
                log_rate_hz: plan.log_rate_hz,
                ..Protocol::default()
            },
            policy: PolicyConfig::with_uncertainty(config::Uncertainty::AuthorsCode),
            controller: ControllerConfig {
                coupling: true,
                ..ControllerConfig::default()
            },
            execution: ExecutionConfig {
                gripper_speed_limited: true,
                ..ExecutionConfig::default()
            },
            teacher: HandParams::default(),
            scene: S::default(),
            task: T::default(),
            video: if plan.quick {
                VideoConfig::quick()
            } else {
                VideoConfig::full()
            },
        }
    }
}

/// The video of a study's trial 0 (the `video` section): its kept runs in sequence, replayed
/// from the logged joint positions and rendered headless (EGL) without anti-aliasing or
/// shadows, the fast settings of a software renderer; encoded with libx264 through ffmpeg.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, try_from = "VideoFields")]
pub struct VideoConfig {
    /// Whether the study renders the video (false: trial 0's run folders only).
    pub enabled: bool,
    /// Frame width, pixels (even, for H.264 in yuv420p).
    pub width_px: u32,
    /// Frame height, pixels (even).
    pub height_px: u32,
    /// Frames per second (1–240).
    pub fps: u32,
    /// Simulated seconds per second of video (2: twice real time).
    pub speed: f64,
    /// The camera: one of the scene's (`front`, `top`, `side`, `left`, `right`), `free` or
    /// `free:LX,LY,LZ,DISTANCE,AZIMUTH,ELEVATION` (m and degrees, as
    /// `experiment::movie::camera` reads it).
    pub camera: String,
    /// libx264's constant rate factor, 0–51 (higher: smaller and blurrier; 26 keeps the three
    /// committed videos near 0.4 MB each, so that results/ stays under 20 MB).
    pub crf: u8,
}

/// The `video` section as read, checked into a [`VideoConfig`].
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct VideoFields {
    enabled: bool,
    width_px: u32,
    height_px: u32,
    fps: u32,
    speed: f64,
    camera: String,
    crf: u8,
}

impl TryFrom<VideoFields> for VideoConfig {
    type Error = String;

    fn try_from(f: VideoFields) -> Result<VideoConfig, String> {
        let v = VideoConfig {
            enabled: f.enabled,
            width_px: f.width_px,
            height_px: f.height_px,
            fps: f.fps,
            speed: f.speed,
            camera: f.camera,
            crf: f.crf,
        };
        v.check()?;
        Ok(v)
    }
}

/// The view of the videos: a free camera from the front, 30° above the table, looking at a point
/// between the arms' bases and the objects (where the crates and the box are carried) from
/// 1.9 m: closer than the scenes' `front` camera, which frames the whole workspace and shows
/// the 5 cm box of the hand-over only a few pixels wide at 640×360.
pub const VIDEO_CAMERA: &str = "free:0.3,0,0.25,1.9,180,-30";

impl Default for VideoConfig {
    fn default() -> VideoConfig {
        VideoConfig::full()
    }
}

impl VideoConfig {
    /// `simple reproduce`: 640×360 at 30 fps, twice real time.
    pub fn full() -> VideoConfig {
        VideoConfig {
            enabled: true,
            width_px: 640,
            height_px: 360,
            fps: 30,
            speed: 2.0,
            camera: VIDEO_CAMERA.to_owned(),
            crf: 26,
        }
    }

    /// `simple reproduce --quick`: a small, fast one (320×180 at 15 fps, four times real
    /// time), so that CI also renders and encodes a video.
    pub fn quick() -> VideoConfig {
        VideoConfig {
            width_px: 320,
            height_px: 180,
            fps: 15,
            speed: 4.0,
            crf: 28,
            ..VideoConfig::full()
        }
    }

    /// The keys (`video.KEY=VALUE`) that select the full, quick or no video, for flags that
    /// stand for them ("full", "quick", "none"); None for another name.
    pub fn preset_keys(name: &str) -> Option<Vec<String>> {
        let v = match name {
            "full" => VideoConfig::full(),
            "quick" => VideoConfig::quick(),
            "none" => {
                return Some(vec!["video.enabled=false".to_owned()]);
            }
            _ => return None,
        };
        Some(vec![
            "video.enabled=true".to_owned(),
            format!("video.width_px={}", v.width_px),
            format!("video.height_px={}", v.height_px),
            format!("video.fps={}", v.fps),
            format!("video.speed={:?}", v.speed),
            format!("video.crf={}", v.crf),
        ])
    }

    /// Whether an encoder can take these settings and the camera is one the generated scenes
    /// have (checked again against the scene when the study prepares it).
    fn check(&self) -> Result<(), String> {
        let (w, h) = (self.width_px, self.height_px);
        if !(2..=3840).contains(&w) || !(2..=2160).contains(&h) || w % 2 == 1 || h % 2 == 1 {
            return Err(format!(
                "video: width_px × height_px must be even, at least 2 and at most 3840 × 2160 \
                 (H.264 in yuv420p), not {w} × {h}"
            ));
        }
        if !(1..=240).contains(&self.fps) {
            return Err(format!("video: fps must be in 1–240, not {}", self.fps));
        }
        if !(self.speed.is_finite() && self.speed > 0.0) {
            return Err(format!("video: speed must be positive, not {}", self.speed));
        }
        if self.crf > 51 {
            return Err(format!(
                "video: crf must be in libx264's 0–51, not {}",
                self.crf
            ));
        }
        let named = crate::scene::cameras::names();
        let camera_ok = match self.camera.strip_prefix("free:") {
            Some(spec) => {
                let v: Vec<f64> = spec
                    .split(',')
                    .map(|t| t.trim().parse::<f64>().unwrap_or(f64::NAN))
                    .collect();
                v.len() == 6 && v.iter().all(|x| x.is_finite()) && v[3] > 0.0
            }
            None => self.camera == "free" || named.contains(&self.camera.as_str()),
        };
        if !camera_ok {
            return Err(format!(
                "video: camera {:?} is none of {}, free or free:LX,LY,LZ,DISTANCE,AZIMUTH,\
                 ELEVATION (six numbers, a positive distance)",
                self.camera,
                named.join(", ")
            ));
        }
        Ok(())
    }

    /// Checks the camera against `model` (one of the study's scenes), if the video is on.
    pub fn check_camera(&self, model: &Model) -> Result<(), StudyError> {
        if self.enabled {
            crate::experiment::movie::camera(model, &self.camera)?;
        }
        Ok(())
    }

    fn settings(&self) -> crate::experiment::movie::MovieSettings {
        crate::experiment::movie::MovieSettings {
            width: self.width_px,
            height: self.height_px,
            fps: self.fps,
            speed: self.speed,
            camera: self.camera.clone(),
            crf: self.crf,
            samples: 0,
        }
    }
}

impl<T, S> TrialConfig<T, S> {
    /// The session parameters of an execution a person judges (the negative control, the
    /// check after each correction round and the final executions), following body `object`:
    /// the controller's coupling and the execution's clock as configured.
    pub fn session(&self, object: &str) -> SessionParams {
        config::session_params(
            &self.policy,
            &self.controller,
            &self.execution,
            self.protocol.log_rate_hz,
            Some(object),
        )
    }

    /// The session parameters of a demonstration or a correction round, following `object`:
    /// each arm its own GGP, uncoupled unless `controller.coupling_while_taught`, as the
    /// authors' system records them (the coupling is set only in `execute_dual`, SIMPLe
    /// `dual_panda.py` at bcd86cb; their corrections, `Kinesthetic_Demonstration_BiManual(
    /// active=True)` and `correction_execute_dual`, run each arm's GGP).
    pub fn correction_session(&self, object: &str) -> SessionParams {
        let s = self.session(object);
        SessionParams {
            coupling: s.coupling.filter(|_| self.controller.coupling_while_taught),
            clock: crate::execution::Clock::PerArm,
            ..s
        }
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
    /// MuJoCo's noslip iterations (the contact fix: 0 lets a held crate creep down the soft
    /// foam at about 1 mm/s whatever the squeeze, so that 10 s of carrying alone breaks the
    /// 1 cm slip limit; [`NOSLIP_ITERATIONS`] holds it, tests/crate_grasp.rs). A
    /// configuration without this key (a manifest from before it) gets 0, as it ran.
    #[serde(default)]
    pub noslip_iterations: u32,
}

/// The noslip iterations of the dual-arm studies' scenes: 5, the least that brought a held
/// crate's creep to zero in a rig of two pads squeezing it (issue 22), and the value of the
/// committed scenes (`scene::NOSLIP_ITERATIONS`).
pub const NOSLIP_ITERATIONS: u32 = crate::scene::NOSLIP_ITERATIONS;

impl Default for CrateScene {
    fn default() -> CrateScene {
        let d = SceneParams::crate_scene();
        CrateScene {
            crate_box: CrateSpec::default(),
            pad_friction: d.pad_friction,
            foam_time_constant_s: d.foam_solref[0],
            support_height_m: crate::scene::CRATE_SUPPORT_HEIGHT,
            start_jitter_m: 0.01,
            noslip_iterations: d.noslip_iterations,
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
        p.noslip_iterations = self.noslip_iterations;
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
    /// The experimenter puts the box back for each execution within ± this of where it stood
    /// when the right arm was taught, on x and y, m (5 mm: inside an outline they traced on the
    /// table around the box when it was taught, 5 mm wider than the box on each side as the
    /// scene's place markers are; our choice of how a person uses such a mark. It was ± 2 cm
    /// around the nominal spot, which with a 3 cm box in a 2 cm-long finger pad put half the
    /// grasps off the pads, issue 22).
    pub replace_jitter_m: f64,
    /// ... turned within ± this about z, degrees (3°: its edges lined up with the outline's
    /// by eye; our choice).
    pub replace_yaw_deg: f64,
    /// MuJoCo's noslip iterations (the contact fix, as the crate scenes'; a configuration
    /// without this key, from before it, gets 0, as it ran).
    #[serde(default)]
    pub noslip_iterations: u32,
}

impl Default for BoxScene {
    fn default() -> BoxScene {
        BoxScene {
            box_mass_kg: 0.1,
            box_friction: 1.0,
            start_jitter_m: 0.01,
            replace_jitter_m: 0.005,
            replace_yaw_deg: 3.0,
            noslip_iterations: SceneParams::handover().noslip_iterations,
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
        p.noslip_iterations = self.noslip_iterations;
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

/// The scene of a kept run, in its folder.
pub const RUN_SCENE_FILE: &str = "scene.xml";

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
