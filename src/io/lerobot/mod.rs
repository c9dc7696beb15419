//! The LeRobotDataset v3.0 format (Hugging Face `lerobot` 0.4.0 and later), written from typed
//! columns: the frames' Parquet file(s), `meta/info.json`, `meta/stats.json`,
//! `meta/tasks.parquet` and `meta/episodes/…parquet`. Pure file writing: which features a
//! dataset has and where their numbers come from is the caller's (`experiment::lerobot`),
//! and so are the videos, which the caller encodes into [`video_file`] before [`write()`].
//!
//! The rules the loader enforces, each kept here:
//! - `timestamp` is exactly `frame_index / fps` as float32, never a logged time (the video
//!   decoders look frames up by it, 1e-4 s tolerance);
//! - the Parquet columns and the non-video features of `info.json` are the same set;
//! - `tasks.parquet` carries pandas' `pandas` metadata with `index_columns: ["task"]`, or
//!   `item["task"]` silently comes back as the integer 0;
//! - no nulls and no NaN anywhere (the loader's `torch.tensor` fails on a null; NaN poisons
//!   the normalisation statistics);
//! - one row group per episode, snappy, every writer closed (an unclosed Parquet file has no
//!   footer).
//!
//! Feature names must not contain `/` (the episodes table uses it to nest `stats/<key>/…`).

mod dataset;
mod meta;
pub mod stats;
mod tables;

use std::path::Path;

pub use dataset::ImageHistogram;
pub use dataset::{
    data_file, video_file, Column, Dataset, Dtype, Episode, LerobotError, Values, Video,
    CHUNKS_SIZE, CODEBASE_VERSION, DATA_FILE_MB, VIDEO_FILE_MB, VIDEO_GOP,
};
pub use stats::Stats;

/// What [`write()`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Written {
    /// Data files.
    pub data_files: usize,
    /// Frames.
    pub frames: usize,
}

/// Writes the dataset's Parquet files and metadata into `dir` (which the caller stages and
/// renames whole, see `io::replace_dir`); the videos must already be at [`video_file`].
pub fn write(dir: &Path, ds: &Dataset) -> Result<Written, LerobotError> {
    ds.check()?;
    let all = tables::with_defaults(ds);
    let layout = tables::write_data(dir, ds, &all)?;
    let episode_stats = stats::episode_stats(ds, &all);
    let global = stats::global_stats(ds, &all);
    tables::write_tasks(dir, &ds.tasks)?;
    tables::write_episodes(dir, ds, &layout, &episode_stats)?;
    meta::write_info(dir, ds, &all, layout.files)?;
    meta::write_stats(dir, &global)?;
    Ok(Written {
        data_files: layout.files,
        frames: ds.total_frames(),
    })
}
