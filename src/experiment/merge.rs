//! `simple merge`: shard folders joined into the files of the full run, whichever batch made
//! them. It sits above the engine and the sweeps, which both only know the engine: the
//! folders' shared plan says whether they hold a `simple reproduce` or a `simple sweep`.

use std::path::{Path, PathBuf};

use super::engine::{self, EngineError};
use super::sweep::{self, SweepError};

/// Why shard folders could not be merged.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// The folders' plans, or the reproduce batch's fragments.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// The sweep stored in their plan.
    #[error(transparent)]
    Sweep(#[from] SweepError),
}

/// Joins the shard folders `dirs` (made with one plan) into `out` and writes every file of the
/// full run; returns what was finished.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Vec<String>, MergeError> {
    let plan = engine::shared_plan(dirs)?;
    if plan.get("kind").and_then(|k| k.as_str()) == Some("sweep") {
        return Ok(sweep::merge(&plan, dirs, out)?);
    }
    Ok(engine::merge_reproduce(&plan, dirs, out)?)
}
