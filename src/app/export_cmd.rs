//! `simple export lerobot RUN_DIR... --out DATASET_DIR`: run folders (or study folders, each
//! kept run in them) read and checked, then exported as a LeRobotDataset v3.0 by
//! `experiment::lerobot`. Every input problem exits 2 before anything is written, and the
//! dataset folder is written whole or not at all.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use clap::{Args, Subcommand, ValueEnum};

use super::{ArgError, CliError};
use crate::execution::replay::{self, RunScene};
use crate::experiment::bimanual::RunKind;
use crate::experiment::lerobot::{self, EpisodeSource, ExportOptions, StateProfile};
use crate::mujoco::Model;

/// The formats `simple export` writes.
#[derive(Subcommand, Debug)]
pub enum ExportCommand {
    /// A LeRobotDataset v3.0 (what lerobot 0.4.0 to 0.6.1 load, and ACT, Diffusion Policy and
    /// pi0 train on): one episode per run folder, its execution phase only (the approach to
    /// the start pose dropped), resampled at --fps. Writes DATASET_DIR/data/chunk-000/
    /// file-000.parquet (one row per frame, one row group per episode), meta/info.json,
    /// meta/stats.json (exact min, max, mean, std, count and q01–q99), meta/tasks.parquet,
    /// meta/episodes/…parquet, videos/observation.images.CAMERA/chunk-000/file-EEE.mp4 (one
    /// per episode: H.264 yuv420p, a keyframe every 2 frames, no B-frames, exactly one frame
    /// per row, no overlay), meta/simple_bimanual.json (each episode's source run, manifest
    /// and verdict, and the sampling rules) and README.md (a dataset card). Features, left
    /// arm then right, world frame, SI units: observation.state (per arm x, y, z, qw, qx, qy,
    /// qz and, if an arm has one, the gripper opening; or --state joints), action (the
    /// commanded attractor in autonomous runs, the next frame's state in teaching and
    /// correction runs), observation.environment_state (the followed object's pose),
    /// simple.* (joint angles, stiffness, σ, β, time belief, whether a policy drove the
    /// arm, external force; lerobot's policies skip them), next.done and the index
    /// columns. Quaternions are sign-continuous within each episode.
    ///
    /// The fps/log-rate rule: every run must have been logged at least as fast as --fps
    /// (frames are never invented between log rows); a slower run exits 2 saying to rerun
    /// with --log-rate (simple execute, teach, correct) or --set protocol.log_rate_hz (a
    /// study). simple reproduce logs at 10 Hz, simple run and the study binaries at 50 Hz.
    Lerobot(LerobotArgs),
}

/// What `observation.state` and `action` hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StateArg {
    /// Per arm the tool pose (x, y, z, qw, qx, qy, qz) and gripper: what SIMPLe learns.
    Pose,
    /// Per arm the seven joint angles and gripper; the action is the next frame's.
    Joints,
}

/// The flags of `simple export lerobot`.
#[derive(Args, Debug)]
pub struct LerobotArgs {
    /// Run folders (written by simple execute, simple teach --run, simple correct --run, or a
    /// study's trial_K/runs/RUN) or study folders, whose every kept run is taken (run a
    /// study with --set protocol.keep_every_run=true to keep every run of every trial).
    #[arg(required = true)]
    pub runs: Vec<PathBuf>,
    /// The dataset folder: it must not exist, be empty, or be an earlier export (which is
    /// replaced once the new one is complete). Its parent folder must exist.
    #[arg(long)]
    pub out: PathBuf,
    /// Frames per second, an integer; at most each run's log rate.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub fps: u32,
    /// Cameras to render, comma-separated (the scenes have front, top, side, left, right);
    /// each becomes observation.images.CAMERA.
    #[arg(long, value_delimiter = ',', default_value = "front")]
    pub camera: Vec<String>,
    /// Video frame size WIDTHxHEIGHT, pixels, both even.
    #[arg(long, default_value = "640x480", value_parser = super::render_cmd::resolution)]
    pub resolution: (u32, u32),
    /// libx264's constant rate factor of the videos, 0–51 (lerobot's own default is 30).
    #[arg(long, default_value_t = 23, value_parser = clap::value_parser!(u8).range(0..=51))]
    pub crf: u8,
    /// No videos (no observation.images.* features): much faster, and no OpenGL or ffmpeg.
    #[arg(long)]
    pub no_video: bool,
    /// The task text of every episode [default: the study's task for a study's runs, else
    /// the scene's name].
    #[arg(long)]
    pub task: Option<String>,
    /// What observation.state and action hold.
    #[arg(long, value_enum, default_value = "pose")]
    pub state: StateArg,
    /// Only runs of these kinds, comma-separated: demonstration, correction, attempt (the
    /// uncorrected control and other runs of intermediate policies), execution (the final
    /// policy's) [default: every kind].
    #[arg(long, value_delimiter = ',')]
    pub kind: Vec<String>,
}

/// Why the inputs cannot be exported (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum ExportInputError {
    /// Neither a run folder nor a study folder with kept runs.
    #[error(
        "{0}: neither a run folder (trajectory.csv, qpos.csv, manifest.json) nor a study \
         folder with kept runs (trial_K/runs/RUN/)"
    )]
    NotRuns(PathBuf),
    /// A kind that does not exist.
    #[error("--kind {0:?} is none of demonstration, correction, attempt, execution")]
    Kind(String),
    /// Nothing left after --kind.
    #[error("no run of the kinds asked for (--kind)")]
    NoneOfKind,
    /// A manifest that is not JSON.
    #[error("{path}: {message}")]
    Manifest {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An output folder that would destroy something.
    #[error(
        "--out {0}: exists and is not an earlier export (meta/info.json and \
         meta/simple_bimanual.json); choose a new or empty folder"
    )]
    OutExists(PathBuf),
    /// An output folder whose parent does not exist.
    #[error("--out {0}: its parent folder does not exist")]
    OutParent(PathBuf),
    /// The export refused a run.
    #[error(transparent)]
    Export(lerobot::ExportError),
}

fn bad(e: ExportInputError) -> CliError {
    CliError::bad_input(e)
}

/// `trial_K` → K.
fn trial_number(name: &str) -> Option<u64> {
    name.strip_prefix("trial_")?.parse().ok()
}

/// A study's kept run folders: trial_K/runs/* by K, then by the order they ran in (their
/// manifest's `order`) or by name.
fn study_runs(dir: &Path) -> Vec<PathBuf> {
    let mut trials: Vec<(u64, PathBuf)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| Some((trial_number(&e.file_name().to_string_lossy())?, e.path())))
        .filter(|(_, p)| p.join("runs").is_dir())
        .collect();
    trials.sort();
    let mut out = Vec::new();
    for (_, t) in trials {
        let mut runs: Vec<(u64, String, PathBuf)> = std::fs::read_dir(t.join("runs"))
            .into_iter()
            .flatten()
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.join("trajectory.csv").is_file())
            .map(|p| {
                let order = read_manifest(&p)
                    .ok()
                    .and_then(|m| params(&m)["order"].as_u64())
                    .unwrap_or(u64::MAX);
                let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
                (order, name.unwrap_or_default(), p)
            })
            .collect();
        runs.sort();
        out.extend(runs.into_iter().map(|(_, _, p)| p));
    }
    out
}

/// The run folders the arguments name, in order.
fn run_folders(paths: &[PathBuf]) -> Result<Vec<PathBuf>, CliError> {
    let mut out = Vec::new();
    for p in paths {
        if p.join("trajectory.csv").is_file() {
            out.push(p.clone());
            continue;
        }
        let runs = if p.is_dir() {
            study_runs(p)
        } else {
            Vec::new()
        };
        if runs.is_empty() {
            return Err(bad(ExportInputError::NotRuns(p.clone())));
        }
        out.extend(runs);
    }
    Ok(out)
}

fn read_manifest(dir: &Path) -> Result<serde_json::Value, ExportInputError> {
    let path = dir.join("manifest.json");
    let err = |message: String| ExportInputError::Manifest {
        path: path.clone(),
        message,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| err(e.to_string()))?;
    serde_json::from_str(&text).map_err(|e| err(e.to_string()))
}

/// A manifest's parameters: `config`, or `parameters` in folders from before `config`.
fn params(m: &serde_json::Value) -> &serde_json::Value {
    if m["config"].is_object() {
        &m["config"]
    } else {
        &m["parameters"]
    }
}

/// What a run was: its manifest's `kind`, else from the command that wrote it, else from
/// the folder's name.
fn kind_of(dir: &Path, m: &serde_json::Value) -> RunKind {
    if let Some(k) = params(m)["kind"].as_str().and_then(RunKind::parse) {
        return k;
    }
    match m["experiment"].as_str() {
        Some("execute") => RunKind::Execution,
        Some("teach") => RunKind::Demonstration,
        Some("correct") => RunKind::Correction,
        _ => RunKind::of_name(
            &dir.file_name()
                .map(|n| n.to_string_lossy())
                .unwrap_or_default(),
        ),
    }
}

/// Compiled scenes, shared by the runs made in the same one.
#[derive(Default)]
struct Scenes(HashMap<String, Arc<Model>>);

impl Scenes {
    /// The scene of run folder `dir` and its name (the preset's, or the file's stem).
    fn of(&mut self, dir: &Path) -> Result<(Arc<Model>, String), CliError> {
        let scene = replay::read_run_scene(dir).map_err(CliError::bad_input)?;
        let (key, name) = match &scene {
            RunScene::Preset(n) => (format!("preset:{n}"), n.clone()),
            RunScene::File(p) => (
                format!(
                    "file:{}",
                    String::from_utf8_lossy(&std::fs::read(p).unwrap_or_default())
                ),
                p.file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            ),
        };
        if let Some(m) = self.0.get(&key) {
            return Ok((m.clone(), name));
        }
        let model = Arc::new(super::render_cmd::run_model(dir)?);
        self.0.insert(key, model.clone());
        Ok((model, name))
    }
}

/// Reads one run folder into an episode source.
fn read_run(
    dir: &Path,
    scenes: &mut Scenes,
    task: Option<&str>,
) -> Result<EpisodeSource, CliError> {
    let manifest = read_manifest(dir).map_err(bad)?;
    let (model, scene_name) = scenes.of(dir)?;
    let log =
        replay::read_trajectory_csv(&dir.join("trajectory.csv")).map_err(CliError::bad_input)?;
    let frames =
        replay::read_qpos_csv(&dir.join("qpos.csv"), &model).map_err(CliError::bad_input)?;
    let study = manifest["experiment"]
        .as_str()
        .and_then(|e| e.split('/').next())
        .and_then(lerobot::study_task);
    let scene_name = params(&manifest)["scene_name"]
        .as_str()
        .map_or(scene_name, str::to_owned);
    Ok(EpisodeSource {
        source: dir.display().to_string(),
        kind: kind_of(dir, &manifest),
        task: task
            .map(str::to_owned)
            .or(study.map(str::to_owned))
            .unwrap_or(scene_name),
        model,
        log,
        frames,
        manifest,
    })
}

/// Checks `--out`: its parent exists and is writable, and it does not exist, is empty, or
/// is an earlier export.
fn check_out(out: &Path) -> Result<(), CliError> {
    let parent = super::parent_of(out);
    if !parent.is_dir() {
        return Err(bad(ExportInputError::OutParent(out.to_owned())));
    }
    super::check_writable(&parent)?;
    if out.exists() {
        let empty = std::fs::read_dir(out)
            .map(|mut d| d.next().is_none())
            .unwrap_or(false);
        let earlier =
            out.join("meta/info.json").is_file() && out.join("meta/simple_bimanual.json").is_file();
        if !(empty || earlier) {
            return Err(bad(ExportInputError::OutExists(out.to_owned())));
        }
    }
    Ok(())
}

/// Bytes of every file below `dir`.
fn folder_bytes(dir: &Path) -> u64 {
    std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| {
            let p = e.path();
            if p.is_dir() {
                folder_bytes(&p)
            } else {
                e.metadata().map_or(0, |m| m.len())
            }
        })
        .sum()
}

/// `simple export lerobot`.
pub fn lerobot(args: LerobotArgs) -> Result<String, CliError> {
    let start = std::time::Instant::now();
    let kinds = args
        .kind
        .iter()
        .map(|k| RunKind::parse(k.trim()).ok_or_else(|| bad(ExportInputError::Kind(k.clone()))))
        .collect::<Result<Vec<_>, _>>()?;
    if args.camera.iter().any(|c| c.trim().is_empty()) && !args.no_video {
        return Err(CliError::from(ArgError::Number {
            value: args.camera.join(","),
            expected: "camera names separated by commas, e.g. front,top",
        }));
    }
    check_out(&args.out)?;
    let mut scenes = Scenes::default();
    let mut sources = Vec::new();
    for dir in run_folders(&args.runs)? {
        let s = read_run(&dir, &mut scenes, args.task.as_deref())?;
        if kinds.is_empty() || kinds.contains(&s.kind) {
            sources.push(s);
        }
    }
    if sources.is_empty() {
        return Err(bad(ExportInputError::NoneOfKind));
    }
    let opts = ExportOptions {
        fps: args.fps,
        cameras: if args.no_video {
            Vec::new()
        } else {
            args.camera.iter().map(|c| c.trim().to_owned()).collect()
        },
        width: args.resolution.0,
        height: args.resolution.1,
        crf: args.crf,
        state: match args.state {
            StateArg::Pose => StateProfile::Pose,
            StateArg::Joints => StateProfile::Joints,
        },
        robot_type: lerobot::ROBOT_TYPE.to_owned(),
        always_gripper: false,
    };
    let prepared =
        lerobot::prepare(sources, &opts).map_err(|e| bad(ExportInputError::Export(e)))?;
    eprintln!(
        "export: {} episodes, {} frames at {} fps{}",
        prepared.len(),
        prepared.frames(),
        opts.fps,
        if opts.cameras.is_empty() {
            String::new()
        } else {
            format!(
                ", rendering {} ({}x{})",
                opts.cameras.join(", "),
                opts.width,
                opts.height
            )
        }
    );
    let report = lerobot::export(&args.out, &prepared, &opts, &|line| eprintln!("{line}"))
        .map_err(|e| {
            if e.is_bad_input() {
                bad(ExportInputError::Export(e))
            } else {
                CliError::failure(e)
            }
        })?;
    Ok(format!(
        "exported {} episodes ({} frames at {} fps, {} video frames) into {} ({:.2} MB) in {:.1} s\n",
        report.episodes,
        report.frames,
        opts.fps,
        report.video_frames,
        args.out.display(),
        folder_bytes(&args.out) as f64 / 1e6,
        start.elapsed().as_secs_f64()
    ))
}
