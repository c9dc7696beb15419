//! `meta/info.json` (the schema, fps, path templates and totals; nothing of ours, since
//! lerobot 0.6 warns about unknown keys) and `meta/stats.json` (the global statistics).

use std::path::Path;

use super::dataset::{
    Column, Dataset, LerobotError, CHUNKS_SIZE, CODEBASE_VERSION, DATA_FILE_MB, VIDEO_FILE_MB,
    VIDEO_GOP,
};
use super::stats::Stats;

/// The data files' path template (lerobot's `DEFAULT_DATA_PATH`).
const DATA_PATH: &str = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet";
/// The videos' path template (lerobot's `DEFAULT_VIDEO_PATH`).
const VIDEO_PATH: &str = "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4";

fn write_json(dir: &Path, rel: &str, value: &serde_json::Value) -> Result<(), LerobotError> {
    let path = dir.join(rel);
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(|e| crate::io::IoError::new(parent, e))?;
    }
    let text = crate::io::json::to_pretty(value);
    Ok(crate::io::write_atomic(&path, text.as_bytes())?)
}

/// A non-video feature's entry: dtype, shape `[len]`, names.
fn feature(c: &Column) -> serde_json::Value {
    serde_json::json!({
        "dtype": c.values.dtype().name(),
        "shape": [c.len],
        "names": c.names,
    })
}

/// Writes `meta/info.json`; `all` are the columns with the default ones.
pub(super) fn write_info(
    dir: &Path,
    ds: &Dataset,
    all: &[Column],
    data_files: usize,
) -> Result<(), LerobotError> {
    let mut features = serde_json::Map::new();
    let user = &all[..ds.columns.len()];
    let defaults = &all[ds.columns.len()..];
    for c in user {
        features.insert(c.key.clone(), feature(c));
    }
    for v in &ds.videos {
        features.insert(
            v.key.clone(),
            serde_json::json!({
                "dtype": "video",
                "shape": [v.height, v.width, 3],
                "names": ["height", "width", "channels"],
                "info": {
                    "video.height": v.height,
                    "video.width": v.width,
                    "video.codec": "h264",
                    "video.pix_fmt": "yuv420p",
                    "video.is_depth_map": false,
                    "video.fps": ds.fps,
                    "video.channels": 3,
                    "has_audio": false,
                    "video.g": VIDEO_GOP,
                    "video.crf": v.crf,
                    "is_depth_map": false,
                },
            }),
        );
    }
    for c in defaults {
        features.insert(c.key.clone(), feature(c));
    }
    let n = ds.episodes.len();
    let info = serde_json::json!({
        "codebase_version": CODEBASE_VERSION,
        "robot_type": ds.robot_type,
        "total_episodes": n,
        "total_frames": ds.total_frames(),
        "total_tasks": ds.tasks.len(),
        "chunks_size": CHUNKS_SIZE,
        "data_files_size_in_mb": DATA_FILE_MB,
        "video_files_size_in_mb": VIDEO_FILE_MB,
        "fps": ds.fps,
        "splits": {"train": format!("0:{n}")},
        "data_path": DATA_PATH,
        "video_path": if ds.videos.is_empty() { None } else { Some(VIDEO_PATH) },
        "features": features,
    });
    debug_assert!(data_files >= 1 || n == 0);
    write_json(dir, "meta/info.json", &info)
}

/// Writes `meta/stats.json`: every feature's global statistics.
pub(super) fn write_stats(dir: &Path, global: &[(String, Stats)]) -> Result<(), LerobotError> {
    let map: serde_json::Map<String, serde_json::Value> = global
        .iter()
        .map(|(k, s)| (k.clone(), s.to_json()))
        .collect();
    write_json(dir, "meta/stats.json", &serde_json::Value::Object(map))
}
