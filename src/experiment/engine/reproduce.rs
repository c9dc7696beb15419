//! `simple reproduce` on the engine: every study of the registry bound to one plan, run as a
//! batch, then each study whose fragments are complete written whole (an incomplete one gets
//! its `missing_units.csv`), the results README once all are; the merge of its shards; and
//! [`run_bound`], one study run in this process (`simple run`).

use std::path::{Path, PathBuf};

use super::super::parallel::map_indexed;
use super::super::registry;
use super::super::results_readme;
use super::super::study::{BoundStudy, Plan, StudySummary};
use super::error::EngineError;
use super::failures::{failed_units, incomplete_summary, write_missing_units};
use super::gather::gather;
use super::plan::{job_fragments, plan_path, read_plan, Batch, Job, Shard};
use super::run::{run_batch, FailedUnit};
use crate::io::profile;

/// Options of a batch run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// What to run.
    pub plan: Plan,
    /// Worker threads.
    pub jobs: usize,
    /// Run only the units whose fragments are missing.
    pub resume: bool,
    /// Run only this shard's units.
    pub shard: Option<Shard>,
}

/// What a run did.
#[derive(Debug)]
pub struct RunReport {
    /// Units run now.
    pub ran: usize,
    /// Units skipped because their fragments were there (`--resume`).
    pub skipped: usize,
    /// Units that failed.
    pub failed: Vec<FailedUnit>,
    /// What was written (the studies' folders, or the sweep's tables).
    pub finished: Vec<String>,
}

/// The batch `simple reproduce` runs: every study of the registry, bound to `plan`.
pub fn reproduce_batch(plan: &Plan) -> Batch<'static> {
    Batch {
        plan: serde_json::json!({"kind": "reproduce", "plan": plan}),
        jobs: registry::all()
            .iter()
            .map(|s| Job {
                label: s.name().to_owned(),
                bound: s.bind(plan),
            })
            .collect(),
    }
}

/// Runs the plan's units (this shard's, and only the missing ones with `resume`), then writes
/// every study whose fragments are complete.
pub fn run(opts: &RunOptions) -> Result<RunReport, EngineError> {
    let batch = reproduce_batch(&opts.plan);
    let r = run_batch(&opts.out, &batch, opts.jobs, opts.resume, opts.shard, true)
        .map_err(|e| e.or_disk_full(&opts.out))?;
    let finished =
        finish_reproduce(&opts.out, &opts.plan, &batch).map_err(|e| e.or_disk_full(&opts.out))?;
    Ok(RunReport {
        ran: r.ran,
        skipped: r.skipped,
        failed: r.failed,
        finished,
    })
}

/// Writes the files of every study whose fragments are all present; a study some of whose
/// units failed gets a folder holding only `missing_units.csv` (unit, kind, error), and its
/// row in the results README says so. The README is written when every study is one or the
/// other.
pub(super) fn finish_reproduce(
    out: &Path,
    plan: &Plan,
    batch: &Batch<'_>,
) -> Result<Vec<String>, EngineError> {
    let mut finished = Vec::new();
    let mut summaries: Vec<(&'static str, StudySummary)> = Vec::new();
    let mut timings = String::new();
    for job in &batch.jobs {
        let b = &job.bound;
        let Some(fragments) = job_fragments(out, job) else {
            let failed = failed_units(out, job);
            if failed.is_empty() {
                continue;
            }
            crate::io::replace_dir(&out.join(&job.label), |dir| {
                write_missing_units(dir, &failed)
            })?;
            finished.push(format!(
                "{} (incomplete: {} of {} units failed)",
                job.label,
                failed.len(),
                b.units().len()
            ));
            summaries.push((b.name(), incomplete_summary(job, &failed)));
            continue;
        };
        // The study's folder is replaced as a whole: no file of an earlier run stays beside
        // the new ones, and a failure leaves the earlier folder as it was.
        let mut summary = StudySummary::default();
        let t0 = std::time::Instant::now();
        let _ = profile::take();
        crate::io::replace_dir(&out.join(&job.label), |dir| -> Result<(), EngineError> {
            summary = b
                .finish(fragments, dir)
                .map_err(|source| EngineError::Finish {
                    study: job.label.clone(),
                    source: Box::new(source),
                })?;
            Ok(())
        })?;
        let secs = t0.elapsed().as_secs_f64();
        timings.push_str(&format!(
            "finish {} {secs:.3} s ({})\n",
            job.label,
            profile::take().describe(secs)
        ));
        finished.push(job.label.clone());
        summaries.push((b.name(), summary));
    }
    // The studies' finishing (tables, figures, videos) after the units' lines of run.log.
    if !timings.is_empty() {
        let path = out.join("run.log");
        let mut log = std::fs::read_to_string(&path).unwrap_or_default();
        log.push_str(&timings);
        let _ = crate::io::write_atomic(&path, log.as_bytes());
    }
    if summaries.len() == batch.jobs.len() {
        results_readme::write(out, plan, &summaries)?;
    }
    Ok(finished)
}

/// The plan the shard folders `dirs` share: refused if they hold different plans, or if there
/// is no folder.
pub fn shared_plan(dirs: &[PathBuf]) -> Result<serde_json::Value, EngineError> {
    let mut plan: Option<serde_json::Value> = None;
    for d in dirs {
        let this = read_plan(d)?;
        if plan.as_ref().is_some_and(|q| *q != this) {
            return Err(EngineError::MixedPlans { dir: d.clone() });
        }
        plan = Some(this);
    }
    plan.ok_or(EngineError::NothingToMerge)
}

/// Joins the shard folders of a `simple reproduce` with `plan` into `out` and writes every
/// file of the full run.
pub fn merge_reproduce(
    plan: &serde_json::Value,
    dirs: &[PathBuf],
    out: &Path,
) -> Result<Vec<String>, EngineError> {
    let reproduce: Plan =
        serde_json::from_value(plan["plan"].clone()).map_err(|source| EngineError::BadPlan {
            path: plan_path(&dirs[0]),
            source,
        })?;
    let batch = reproduce_batch(&reproduce);
    gather(dirs, out, &batch).map_err(|e| e.or_disk_full(out))?;
    finish_reproduce(out, &reproduce, &batch).map_err(|e| e.or_disk_full(out))
}

/// Runs every unit of one bound study in this process (no fragments on disk) on `jobs`
/// threads, then writes its files into `out` as a whole: the previous `out` stays until the
/// new one is complete. `done(k)` is called as unit k finishes. The bytes are those of the
/// same study in a batch run with the same configuration.
pub fn run_bound(
    bound: &dyn BoundStudy,
    jobs: usize,
    out: &Path,
    done: &(dyn Fn(usize) + Sync),
) -> Result<StudySummary, EngineError> {
    let units = bound.units();
    let fragments = map_indexed(units.len(), jobs, |k| {
        let r = bound.run_unit(k);
        done(k);
        r
    });
    let fragments = fragments
        .into_iter()
        .enumerate()
        .map(|(k, r)| {
            r.map_err(|source| EngineError::Unit {
                study: bound.name(),
                unit: units[k].clone(),
                source: Box::new(source),
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut summary = StudySummary::default();
    crate::io::replace_dir(out, |dir| -> Result<(), EngineError> {
        summary = bound
            .finish(fragments, dir)
            .map_err(|source| EngineError::Finish {
                study: bound.name().to_owned(),
                source: Box::new(source),
            })?;
        Ok(())
    })?;
    Ok(summary)
}
