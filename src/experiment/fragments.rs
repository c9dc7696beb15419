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
