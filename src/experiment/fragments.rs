//! The fragment store of a batch run: every finished unit of work is one JSON file,
//! `OUT/.units/<study>/<unit>.json`, written atomically, so that a killed run leaves only
//! whole fragments, `--resume` runs just the missing ones, and shards can be merged.

use std::path::{Path, PathBuf};

use crate::io::{write_atomic, IoError};

/// The folder of the fragments and the plan under a run's output folder.
pub fn units_dir(out: &Path) -> PathBuf {
    out.join(".units")
}

/// Where unit `unit` of `study` keeps its fragment.
pub fn fragment_path(out: &Path, study: &str, unit: &str) -> PathBuf {
    units_dir(out).join(study).join(format!("{unit}.json"))
}

/// Writes a fragment atomically (its folder made as needed).
pub fn write_fragment(out: &Path, study: &str, unit: &str, bytes: &[u8]) -> Result<(), IoError> {
    let path = fragment_path(out, study, unit);
    let dir = path.parent().expect("fragments live in a folder");
    std::fs::create_dir_all(dir).map_err(|e| IoError::new(dir, e))?;
    write_atomic(&path, bytes)
}

/// A fragment's bytes, if it is there and holds valid JSON.
pub fn read_fragment(out: &Path, study: &str, unit: &str) -> Option<Vec<u8>> {
    let bytes = std::fs::read(fragment_path(out, study, unit)).ok()?;
    serde_json::from_slice::<serde::de::IgnoredAny>(&bytes).ok()?;
    Some(bytes)
}

/// Whether a unit's fragment is there and whole.
pub fn fragment_ok(out: &Path, study: &str, unit: &str) -> bool {
    read_fragment(out, study, unit).is_some()
}

/// Why a unit failed, kept beside the fragments (`OUT/.units/<study>/<unit>.failed`) until
/// the unit succeeds: `failures.csv` and the studies' outputs are written from these records,
/// so a `--resume` that runs other units still reports the units that failed before.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FailureRecord {
    /// `diverged` (MuJoCo reported an unstable simulation) or `error` (anything else).
    pub kind: String,
    /// The error, with its causes.
    pub error: String,
    /// Wall time the unit ran before it failed, s.
    pub run_time_s: f64,
}

/// Where unit `unit` of `study` keeps its failure record.
pub fn failure_path(out: &Path, study: &str, unit: &str) -> PathBuf {
    units_dir(out).join(study).join(format!("{unit}.failed"))
}

/// Records that a unit failed (atomically; its folder made as needed).
pub fn write_failure(
    out: &Path,
    study: &str,
    unit: &str,
    record: &FailureRecord,
) -> Result<(), IoError> {
    let path = failure_path(out, study, unit);
    let dir = path.parent().expect("failure records live in a folder");
    std::fs::create_dir_all(dir).map_err(|e| IoError::new(dir, e))?;
    write_atomic(
        &path,
        &serde_json::to_vec(record).expect("plain data serialises"),
    )
}

/// The failure record of a unit that has failed and not succeeded since, if any.
pub fn read_failure(out: &Path, study: &str, unit: &str) -> Option<FailureRecord> {
    let bytes = std::fs::read(failure_path(out, study, unit)).ok()?;
    if fragment_ok(out, study, unit) {
        return None;
    }
    serde_json::from_slice(&bytes).ok()
}

/// Forgets a unit's failure (it has succeeded).
pub fn clear_failure(out: &Path, study: &str, unit: &str) {
    let _ = std::fs::remove_file(failure_path(out, study, unit));
}
