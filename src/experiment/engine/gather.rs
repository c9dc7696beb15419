//! [`gather`]: the fragments of a batch copied from several shard folders into one, failures
//! carried as failures, units that no folder has reported.

use std::path::{Path, PathBuf};

use super::super::fragments::{fragment_path, read_failure, units_dir, write_failure, write_fragment};
use super::error::EngineError;
use super::failures::write_failures_csv;
use super::plan::{all_units, plan_path, read_plan, write_plan, Batch};
use crate::io::{remove_stale_temporaries, IoError};

/// Copies the fragments of `batch` from several shard folders into `out` (made with the same
/// plan); returns the labels of jobs that are complete.
pub fn gather(dirs: &[PathBuf], out: &Path, batch: &Batch<'_>) -> Result<(), EngineError> {
    std::fs::create_dir_all(units_dir(out)).map_err(|e| IoError::new(out, e))?;
    remove_stale_temporaries(out);
    if plan_path(out).exists() && read_plan(out).ok().as_ref() != Some(&batch.plan) {
        return Err(EngineError::Occupied {
            dir: out.to_owned(),
        });
    }
    write_plan(out, &batch.plan)?;
    let mut missing = Vec::new();
    for u in all_units(&batch.jobs) {
        let job = &batch.jobs[u.job];
        let (label, unit) = (job.label.as_str(), &job.bound.units()[u.unit]);
        let dest = fragment_path(out, label, unit);
        match dirs
            .iter()
            .map(|d| fragment_path(d, label, unit))
            .find(|p| p.is_file())
        {
            Some(src) if src != dest => {
                let bytes = std::fs::read(&src).map_err(|e| IoError::new(&src, e))?;
                write_fragment(out, label, unit, &bytes)?;
            }
            Some(_) => {}
            None if dest.is_file() => {}
            None => match dirs.iter().find_map(|d| read_failure(d, label, unit)) {
                // Failed in its shard: recorded here too, reported as a failed unit.
                Some(record) => write_failure(out, label, unit, &record)?,
                None => missing.push(format!("{label}/{unit}")),
            },
        }
    }
    write_failures_csv(out, batch)?;
    if let Some(example) = missing.first() {
        return Err(EngineError::MissingUnits {
            count: missing.len(),
            example: example.clone(),
        });
    }
    Ok(())
}

