//! Running a sweep on the engine (this shard's units, the missing ones with `--resume`), the
//! merge of its shards, and its files once every unit is there: tables, figures, manifest,
//! README.

use std::path::{Path, PathBuf};

use super::super::engine::{self, Batch, EngineError, RunReport, Shard};
use super::spec::{Sweep, SweepError};
use super::{figure, tables};

/// Options of a sweep run.
pub struct SweepOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads.
    pub jobs: usize,
    /// Run only the missing units.
    pub resume: bool,
    /// Run only this shard.
    pub shard: Option<Shard>,
}

/// Runs a sweep (this shard's units, the missing ones with `resume`) and writes its tables
/// when every unit is there.
pub fn run(sweep: &Sweep, opts: &SweepOptions) -> Result<RunReport, SweepError> {
    let batch = sweep.batch()?;
    let r = engine::run_batch(&opts.out, &batch, opts.jobs, opts.resume, opts.shard, false)
        .map_err(|e| e.or_disk_full(&opts.out))?;
    let finished = finish(sweep, &batch, &opts.out).map_err(|e| e.or_disk_full(&opts.out))?;
    Ok(RunReport {
        ran: r.ran,
        skipped: r.skipped,
        failed: r.failed,
        finished,
    })
}

/// Joins a sweep's shard folders into `out` (the spec is in their plan).
pub fn merge(
    plan: &serde_json::Value,
    dirs: &[PathBuf],
    out: &Path,
) -> Result<Vec<String>, SweepError> {
    let text = plan["spec"].as_str().unwrap_or_default().to_owned();
    let path = PathBuf::from(plan["spec_file"].as_str().unwrap_or("sweep.toml"));
    let sweep = Sweep::parse(&path, text)?;
    let batch = sweep.batch()?;
    engine::gather(dirs, out, &batch).map_err(|e| e.or_disk_full(out))?;
    Ok(finish(&sweep, &batch, out).map_err(|e| e.or_disk_full(out))?)
}

/// Writes the sweep's tables, figures, manifest and README when every fragment is there.
fn finish(sweep: &Sweep, batch: &Batch<'_>, out: &Path) -> Result<Vec<String>, EngineError> {
    let mut runs = Vec::new();
    let mut missing = Vec::new();
    for (k, job) in batch.jobs.iter().enumerate() {
        let (v, seed) = (
            &sweep.variants[k / sweep.spec.seeds.len()],
            sweep.spec.seeds[k % sweep.spec.seeds.len()],
        );
        let Some(fragments) = engine::job_fragments(out, job) else {
            let failed = engine::failed_units(out, job);
            if failed.is_empty() {
                // Not run here (another shard's): nothing to write yet.
                return Ok(Vec::new());
            }
            missing.extend(failed.into_iter().map(|(unit, r)| tables::Missing {
                variant: v,
                seed,
                unit,
                kind: r.kind,
                error: r.error,
            }));
            continue;
        };
        let rows = job
            .bound
            .runs(&fragments)
            .map_err(|source| EngineError::Finish {
                study: job.label.clone(),
                source: Box::new(source),
            })?;
        runs.push((v, seed, rows));
        if sweep.spec.keep_runs {
            let dir = out.join("runs").join(&job.label);
            crate::io::replace_dir(&dir, |d| -> Result<(), EngineError> {
                job.bound
                    .finish(fragments, d)
                    .map_err(|source| EngineError::Finish {
                        study: job.label.clone(),
                        source: Box::new(source),
                    })?;
                Ok(())
            })?;
        }
    }
    let headline = batch.jobs.first().map_or(&[][..], |j| j.bound.headline());
    tables::write(sweep, &runs, &missing, headline, out).map_err(EngineError::Io)?;
    figure::write(sweep, &runs, headline, out)
        .and_then(|()| figure::write_maps(sweep, &runs, headline, out))
        .map_err(|e| EngineError::Finish {
            study: sweep.spec.study.clone(),
            source: Box::new(e.into()),
        })?;
    let configs: Vec<serde_json::Value> = batch
        .jobs
        .iter()
        .map(|j| serde_json::json!({"run": j.label, "config": j.bound.config_json()}))
        .collect();
    let spec_json = serde_json::to_value(&sweep.spec).unwrap_or(serde_json::Value::Null);
    crate::io::write_manifest_about(
        out,
        &format!("sweep of {}", sweep.spec.study),
        &spec_json,
        Some(serde_json::json!({"runs": configs})),
    )
    .map_err(EngineError::Io)?;
    Ok(vec![if missing.is_empty() {
        format!("sweep of {}", sweep.spec.study)
    } else {
        format!(
            "sweep of {} (incomplete: {} units failed, see missing_units.csv)",
            sweep.spec.study,
            missing.len()
        )
    }])
}
