//! SIMPLe's runs as a LeRobotDataset v3.0 (`simple export lerobot`, and the committed example
//! of [`study`]): one episode per run, its execution phase resampled at an integer frame rate
//! ([`episode`]), the features of [`features`], a video per camera rendered from the logged
//! joint positions at exactly one frame per row ([`video`]), the Parquet files and metadata
//! through `io::lerobot`, and `meta/simple_bimanual.json` with each episode's source run,
//! manifest and verdict plus a dataset card `README.md` ([`provenance`]).
//!
//! Everything is checked before anything is written (a log below the frame rate, a camera
//! the scene lacks: [`ExportError::is_bad_input`]), and the dataset folder is written whole
//! or not at all ([`export`] stages it and renames it into place).

pub mod episode;
pub mod error;
pub mod features;
pub mod prepare;
pub mod provenance;
pub mod study;
pub mod video;

use std::path::Path;

use crate::experiment::movie::MovieError;
use crate::io::lerobot::{self as format, Dataset, Episode, Video};
pub use episode::{EpisodeError, Resampled};
pub use error::ExportError;
pub use features::{ActionRule, StateProfile};
pub use prepare::{prepare, EpisodeSource, ExportOptions, ExportReport, Prepared, ROBOT_TYPE};

/// The task text of a study's runs (a dataset holds one task string per episode): its
/// environment's instruction ([`Task::instruction`](crate::experiment::env::Task::instruction),
/// the one place that says what each task asks), None for a study without a dual-arm task.
pub fn study_task(study: &str) -> Option<&'static str> {
    crate::experiment::env::Task::from_name(study).map(crate::experiment::env::Task::instruction)
}

/// Writes the dataset into `dir` (an empty folder the caller stages): the videos, the
/// Parquet files and metadata, `meta/simple_bimanual.json` and `README.md`. `progress`
/// hears one line per rendered video.
pub fn write_into(
    dir: &Path,
    p: &Prepared,
    opts: &ExportOptions,
    progress: &dyn Fn(String),
) -> Result<ExportReport, ExportError> {
    let mut tasks: Vec<String> = Vec::new();
    let mut episodes = Vec::with_capacity(p.episodes.len());
    for (s, (e, _)) in p.sources.iter().zip(&p.episodes) {
        let task_index = match tasks.iter().position(|t| *t == s.task) {
            Some(k) => k,
            None => {
                tasks.push(s.task.clone());
                tasks.len() - 1
            }
        };
        episodes.push(Episode {
            length: e.times.len(),
            task_index,
        });
    }
    let resampled: Vec<&Resampled> = p.episodes.iter().map(|(e, _)| e).collect();
    let mut layout = features::Layout::of(&resampled, opts.state);
    layout.gripper |= opts.always_gripper;
    let pairs: Vec<(&Resampled, ActionRule)> = p.episodes.iter().map(|(e, r)| (e, *r)).collect();
    let columns = features::columns(&pairs, layout);
    let mut videos = Vec::new();
    let mut video_frames = 0;
    if !opts.cameras.is_empty() {
        let ctx = crate::mujoco::render::EglContext::new().map_err(MovieError::from)?;
        let spec = video::VideoSpec {
            width: opts.width,
            height: opts.height,
            fps: opts.fps,
            crf: opts.crf,
        };
        for cam in &opts.cameras {
            let key = format!("observation.images.{cam}");
            let mut histograms = Vec::with_capacity(p.sources.len());
            for (n, (s, (e, _))) in p.sources.iter().zip(&p.episodes).enumerate() {
                let path = dir.join(format::video_file(&key, n));
                let folder = path.parent().expect("a video file is in a folder");
                std::fs::create_dir_all(folder).map_err(|e| crate::io::IoError::new(folder, e))?;
                let h =
                    video::render_episode(&ctx, &s.model, &s.frames, &e.times, cam, &spec, &path)?;
                video_frames += e.times.len();
                progress(format!(
                    "export: {key} episode {}/{} ({} frames)",
                    n + 1,
                    p.sources.len(),
                    e.times.len()
                ));
                histograms.push(h);
            }
            videos.push(Video {
                key,
                width: opts.width,
                height: opts.height,
                crf: opts.crf,
                histograms,
            });
        }
    }
    let ds = Dataset {
        fps: opts.fps,
        robot_type: opts.robot_type.clone(),
        tasks,
        episodes,
        columns,
        videos,
    };
    let written = format::write(dir, &ds)?;
    provenance::write(dir, p, opts, &ds, layout)?;
    Ok(ExportReport {
        episodes: ds.episodes.len(),
        frames: written.frames,
        video_frames,
    })
}

/// Writes the dataset as the folder `out`, whole or not at all: staged beside it and renamed
/// into place (a previous `out` is replaced only once the new one is complete).
pub fn export(
    out: &Path,
    p: &Prepared,
    opts: &ExportOptions,
    progress: &dyn Fn(String),
) -> Result<ExportReport, ExportError> {
    let mut report = None;
    crate::io::replace_dir(out, |dir| -> Result<(), ExportError> {
        report = Some(write_into(dir, p, opts, progress)?);
        Ok(())
    })?;
    Ok(report.expect("written"))
}
