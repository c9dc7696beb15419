//! [`run_batch`]: the batch's units (this shard's, the missing ones with `--resume`) run on
//! worker threads into fragments, longest first, each written atomically as it is done; a
//! failed unit is recorded and the others go on; a full disk stops new units; `run.log`.
//! Units of different studies that simulate the same thing (equal
//! [`super::super::study::BoundStudy::shared_key`]s) run once, in one shard, and each takes
//! its fragment from that run.

use std::collections::HashMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

use super::super::fragments::{
    clear_failure, fragment_ok, fragment_path, units_dir, write_failure, write_fragment,
    FailureRecord,
};
use super::super::parallel::map_indexed;
use super::super::progress::Progress;
use super::super::study::StudyError;
use super::error::{diverged, error_chain, storage_full, EngineError};
use super::failures::write_failures_csv;
use super::plan::{all_units, plan_path, read_plan, write_plan, Batch, Shard, UnitRef};
use crate::io::profile::{self, Spent};
use crate::io::{remove_stale_temporaries, write_atomic, IoError};

/// A unit that failed.
#[derive(Debug)]
pub struct FailedUnit {
    /// Its job's label (the study, or the sweep's variant and seed).
    pub study: String,
    /// Its id.
    pub unit: String,
    /// Why.
    pub error: StudyError,
}

/// What became of one pending unit of a batch run.
enum Outcome {
    /// Its fragment is written.
    Done,
    /// It failed (recorded in `failures.csv`).
    Failed(StudyError),
    /// It ran, but the disk was full when its fragment was written.
    DiskFull(IoError),
    /// Not started: the disk was full.
    NotRun,
}

/// What [`run_batch`] did.
pub struct BatchReport {
    /// Units run now.
    pub ran: usize,
    /// Units whose fragments were there.
    pub skipped: usize,
    /// Units that failed.
    pub failed: Vec<FailedUnit>,
}

/// Runs the batch's units (this shard's, and only the missing ones with `resume`) into
/// fragments under `out`, and writes `run.log`. Nothing is finished here. A folder holding
/// another plan's fragments is refused with `resume`; without it, it is refused too unless
/// `overwrite` (`simple reproduce` rewrites its folder; a sweep never writes over another).
pub fn run_batch(
    out: &Path,
    batch: &Batch<'_>,
    jobs: usize,
    resume: bool,
    shard: Option<Shard>,
    overwrite: bool,
) -> Result<BatchReport, EngineError> {
    if plan_path(out).exists() {
        let old = read_plan(out).ok();
        if old.as_ref() != Some(&batch.plan) {
            if resume {
                return Err(EngineError::OtherPlan {
                    dir: out.to_owned(),
                });
            }
            if !overwrite {
                return Err(EngineError::Occupied {
                    dir: out.to_owned(),
                });
            }
            let units = units_dir(out);
            std::fs::remove_dir_all(&units).map_err(|e| IoError::new(&units, e))?;
        }
    }
    std::fs::create_dir_all(units_dir(out)).map_err(|e| IoError::new(out, e))?;
    remove_stale_temporaries(out);
    write_plan(out, &batch.plan)?;
    let units = all_units(&batch.jobs);
    let keys: Vec<Option<String>> = units
        .iter()
        .map(|u| batch.jobs[u.job].bound.shared_key(u.unit))
        .collect();
    // A unit that shares its simulation with an earlier one belongs to that one's shard, so
    // that a shard runs it once for both.
    let mut first_with: HashMap<&str, usize> = HashMap::new();
    let owner: Vec<usize> = keys
        .iter()
        .enumerate()
        .map(|(k, key)| {
            key.as_deref()
                .map_or(k, |key| *first_with.entry(key).or_insert(k))
        })
        .collect();
    let mine: Vec<usize> = (0..units.len())
        .filter(|&k| shard.is_none_or(|s| owner[k] % s.count == s.index))
        .collect();
    let id = |u: &UnitRef| {
        let j = &batch.jobs[u.job];
        (j.label.as_str(), &j.bound.units()[u.unit])
    };
    let mut pending: Vec<usize> = mine
        .iter()
        .filter(|&&k| {
            let (label, unit) = id(&units[k]);
            !(resume && fragment_ok(out, label, unit))
        })
        .copied()
        .collect();
    let skipped = mine.len() - pending.len();
    // Longest first, so that the workers finish together (a stable sort keeps the order
    // within a study).
    pending.sort_by_key(|&k| std::cmp::Reverse(batch.jobs[units[k].job].bound.unit_cost()));
    // The pending units, grouped by what they simulate: a group's units share one run.
    let mut groups: Vec<Vec<UnitRef>> = Vec::new();
    let mut group_of: HashMap<&str, usize> = HashMap::new();
    for &k in &pending {
        match keys[k].as_deref() {
            Some(key) if group_of.contains_key(key) => groups[group_of[key]].push(units[k]),
            key => {
                if let Some(key) = key {
                    group_of.insert(key, groups.len());
                }
                groups.push(vec![units[k]]);
            }
        }
    }
    // Progress per study (a sweep's variants of one study share a line).
    let mut totals: Vec<(&'static str, usize)> = Vec::new();
    for u in groups.iter().flatten() {
        let name = batch.jobs[u.job].bound.name();
        match totals.iter_mut().find(|(n, _)| *n == name) {
            Some((_, c)) => *c += 1,
            None => totals.push((name, 1)),
        }
    }
    let progress = Progress::new(&totals);
    let log_start = Instant::now();
    // Set when the disk is full: the units not yet started are left for `--resume`.
    let stop = AtomicBool::new(false);
    let write = |u: &UnitRef, fragment: Result<Vec<u8>, StudyError>| {
        let (label, unit) = id(u);
        let outcome = match fragment {
            Ok(bytes) => match write_fragment(out, label, unit, &bytes) {
                Ok(()) => Outcome::Done,
                Err(e) if storage_full(&e) => Outcome::DiskFull(e),
                Err(e) => Outcome::Failed(e.into()),
            },
            Err(StudyError::Io(e)) if storage_full(&e) => Outcome::DiskFull(e),
            Err(e) => Outcome::Failed(e),
        };
        if matches!(outcome, Outcome::DiskFull(_)) {
            stop.store(true, Ordering::Relaxed);
        }
        outcome
    };
    let results = map_indexed(groups.len(), jobs, |g| {
        let group = &groups[g];
        if stop.load(Ordering::Relaxed) {
            let none = group.iter().map(|_| Outcome::NotRun).collect();
            return (none, 0.0, Spent::default());
        }
        let bound = |u: &UnitRef| &batch.jobs[u.job].bound;
        let (leader, name) = (&group[0], bound(&group[0]).name());
        progress.start(name);
        let t0 = Instant::now();
        // The split of this unit alone (a worker runs one unit at a time).
        let _ = profile::take();
        let mut outcomes = Vec::with_capacity(group.len());
        if group.len() == 1 {
            outcomes.push(write(leader, bound(leader).run_unit(leader.unit)));
        } else {
            // One run, each unit's fragment from it (the first unit's study runs it).
            let shared = bound(leader).run_shared(leader.unit).map_err(Arc::new);
            for u in group {
                let fragment = match &shared {
                    Ok(bytes) => bound(u).shared_fragment(u.unit, bytes),
                    Err(e) => Err(StudyError::Shared(e.clone())),
                };
                outcomes.push(write(u, fragment));
            }
        }
        let (secs, spent) = (t0.elapsed().as_secs_f64(), profile::take());
        for u in group {
            if !std::ptr::eq(u, leader) {
                progress.start(bound(u).name());
            }
            progress.tick(bound(u).name());
        }
        (outcomes, secs, spent)
    });
    let mut failed = Vec::new();
    let mut disk_full = None;
    let (mut ran, mut not_run) = (0, 0);
    let mut log = String::new();
    // Per study: units, seconds and their split, in the order the studies first appear.
    let mut by_study: Vec<(&str, usize, f64, Spent)> = Vec::new();
    // A group's time is its first unit's; the others took their fragments from its run.
    let units_run = groups
        .iter()
        .zip(results)
        .flat_map(|(group, (outcomes, secs, spent))| {
            let leader = &group[0];
            group.iter().zip(outcomes).map(move |(u, outcome)| {
                if std::ptr::eq(u, leader) {
                    (u, outcome, secs, spent, None)
                } else {
                    (u, outcome, 0.0, Spent::default(), Some(leader))
                }
            })
        });
    for (u, outcome, secs, spent, took) in units_run {
        let (label, unit) = id(u);
        let status = match &outcome {
            Outcome::Done => "",
            Outcome::Failed(e) if diverged(e) => " FAILED (diverged)",
            Outcome::Failed(_) => " FAILED",
            Outcome::DiskFull(_) => " NOT WRITTEN (disk full)",
            Outcome::NotRun => {
                not_run += 1;
                continue;
            }
        };
        ran += 1;
        let shared = took.map_or(String::new(), |l| {
            let (label, unit) = id(l);
            format!(" (the run of {label}/{unit})")
        });
        log.push_str(&format!(
            "{label} {unit} {secs:.3} s ({}){status}{shared}\n",
            spent.describe(secs)
        ));
        match by_study.iter_mut().find(|(l, ..)| *l == label) {
            Some((_, n, s, sp)) => {
                *n += 1;
                *s += secs;
                *sp = sp.add(&spent);
            }
            None => by_study.push((label, 1, secs, spent)),
        }
        match outcome {
            Outcome::Done => clear_failure(out, label, unit),
            Outcome::Failed(error) => {
                // A fragment of an earlier run of the same plan must not stand in for it.
                let _ = std::fs::remove_file(fragment_path(out, label, unit));
                let record = FailureRecord {
                    kind: if diverged(&error) {
                        "diverged"
                    } else {
                        "error"
                    }
                    .to_owned(),
                    error: error_chain(&error),
                    run_time_s: secs,
                };
                if let Err(e) = write_failure(out, label, unit, &record) {
                    log.push_str(&format!("  (its failure record was not written: {e})\n"));
                    if storage_full(&e) {
                        disk_full.get_or_insert(e);
                    }
                }
                failed.push(FailedUnit {
                    study: label.to_owned(),
                    unit: unit.clone(),
                    error,
                });
            }
            Outcome::DiskFull(e) => {
                disk_full.get_or_insert(e);
            }
            Outcome::NotRun => {}
        }
    }
    for (label, n, secs, spent) in &by_study {
        log.push_str(&format!(
            "study {label}: {n} units, {secs:.1} s ({})\n",
            spent.describe(*secs)
        ));
    }
    log.push_str(&format!(
        "units run {ran} in {:.1} s with {jobs} jobs{}\n",
        log_start.elapsed().as_secs_f64(),
        if not_run > 0 {
            format!("; {not_run} not started (disk full)")
        } else {
            String::new()
        }
    ));
    if let Some(peak) = crate::io::peak_resident_bytes() {
        log.push_str(&format!(
            "peak resident memory {:.1} MB\n",
            peak as f64 / 1e6
        ));
    }
    let _ = write_atomic(&out.join("run.log"), log.as_bytes());
    match write_failures_csv(out, batch) {
        Err(e) if storage_full(&e) => {
            disk_full.get_or_insert(e);
        }
        Err(e) => return Err(e.into()),
        Ok(()) => {}
    }
    if let Some(source) = disk_full {
        return Err(EngineError::DiskFull {
            dir: out.to_owned(),
            source,
        });
    }
    Ok(BatchReport {
        ran,
        skipped,
        failed,
    })
}
