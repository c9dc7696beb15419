//! The record of units that failed: `OUT/failures.csv` over the whole batch, a study's
//! `missing_units.csv`, and the results-README row of a study left incomplete.

use std::path::Path;

use super::super::fragments::{read_failure, FailureRecord};
use super::super::study::{ResultRow, StudySummary};
use super::plan::{Batch, Job};
use crate::io::{write_atomic, IoError};

/// One row of `failures.csv`.
struct FailureRow<'a> {
    job: &'a str,
    unit: String,
    record: FailureRecord,
}

crate::csv_record!(FailureRow<'_> as r {
    "job" => r.job,
    "unit" => r.unit.as_str(),
    "kind" => r.record.kind.as_str(),
    "run_time_s" => crate::io::csv::Fixed(r.record.run_time_s, 3),
    "error" => r.record.error.as_str(),
});

/// The units of `job` that failed and have not succeeded since, with why.
pub fn failed_units(out: &Path, job: &Job<'_>) -> Vec<(String, FailureRecord)> {
    job.bound
        .units()
        .iter()
        .filter_map(|u| read_failure(out, &job.label, u).map(|r| (u.clone(), r)))
        .collect()
}

/// Writes `OUT/failures.csv` (every unit of the plan that failed and has not succeeded since:
/// job, unit, kind, run time, error), or removes it when there is none.
pub(super) fn write_failures_csv(out: &Path, batch: &Batch<'_>) -> Result<(), IoError> {
    let mut rows = Vec::new();
    for job in &batch.jobs {
        rows.extend(
            failed_units(out, job)
                .into_iter()
                .map(|(unit, record)| FailureRow {
                    job: &job.label,
                    unit,
                    record,
                }),
        );
    }
    let path = out.join("failures.csv");
    if rows.is_empty() {
        return match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(IoError::new(&path, e)),
            _ => Ok(()),
        };
    }
    write_atomic(&path, &crate::io::csv::to_bytes(&rows))
}

/// One row of a study's `missing_units.csv`.
struct MissingRow<'a> {
    unit: &'a str,
    record: &'a FailureRecord,
}

crate::csv_record!(MissingRow<'_> as r {
    "unit" => r.unit,
    "kind" => r.record.kind.as_str(),
    "error" => r.record.error.as_str(),
});

/// Writes `missing_units.csv` into `dir`: the units of a study that failed.
pub fn write_missing_units(dir: &Path, failed: &[(String, FailureRecord)]) -> Result<(), IoError> {
    let rows: Vec<MissingRow<'_>> = failed
        .iter()
        .map(|(unit, record)| MissingRow { unit, record })
        .collect();
    write_atomic(
        &dir.join("missing_units.csv"),
        &crate::io::csv::to_bytes(&rows),
    )
}

/// The results-README row of a study some of whose units failed.
pub(super) fn incomplete_summary(job: &Job<'_>, failed: &[(String, FailureRecord)]) -> StudySummary {
    let units: Vec<&str> = failed.iter().map(|(u, _)| u.as_str()).collect();
    StudySummary {
        rows: vec![ResultRow {
            what: job.label.clone(),
            ours: format!(
                "**incomplete**: {} of {} units failed ({}); see `failures.csv` and \
                 `{}/missing_units.csv`, rerun with --resume",
                failed.len(),
                job.bound.units().len(),
                units.join(", "),
                job.label
            ),
            paper: String::new(),
        }],
        figures: Vec::new(),
    }
}

