//! The batch engine behind `simple reproduce` and `simple sweep`: the units of work of a list
//! of bound studies (jobs), run in parallel, deterministic, crash-safe, resumable and
//! shardable. It knows studies only through [`BoundStudy`].
//!
//! Each unit writes its result as a fragment, atomically, as soon as it is done (see
//! [`super::fragments`]). When all fragments of a study are there, its files are written
//! from them. So:
//! - the bytes do not depend on `--jobs` or on scheduling (every unit draws from its own seed);
//! - a killed run leaves only whole fragments, and `--resume` runs just the missing ones;
//! - `--shard K/N` runs units k with k mod N = K (over the whole plan), and `simple merge`
//!   joins the shards' fragments into exactly the files of the full run.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::fragments::{fragment_ok, fragment_path, read_fragment, units_dir, write_fragment};
use super::parallel::map_indexed;
use super::progress::Progress;
use super::registry;
use super::results_readme;
use super::study::{BoundStudy, Plan, StudyError, StudySummary};
use super::sweep;
use crate::io::{remove_stale_temporaries, write_atomic, IoError};

/// A shard K/N (0 ≤ K < N): the units k with k mod N = K.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K.
    pub index: usize,
    /// N.
    pub count: usize,
}

/// A malformed `--shard`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{text:?}: expected K/N with 0 ≤ K < N, e.g. 0/4")]
pub struct BadShard {
    /// What was given.
    pub text: String,
}

impl std::str::FromStr for Shard {
    type Err = BadShard;
    fn from_str(s: &str) -> Result<Shard, BadShard> {
        let bad = || BadShard { text: s.to_owned() };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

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

/// Why a batch run could not go on.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// A file or folder could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// `--resume` into a folder made with another plan.
    #[error(
        "{dir} was made with another plan; resume with the same arguments, or use another --out"
    )]
    OtherPlan {
        /// The folder.
        dir: PathBuf,
    },
    /// A folder that holds another batch, written over without `--resume`.
    #[error(
        "{dir} holds another batch's fragments; give --resume to continue it, or use another --out"
    )]
    Occupied {
        /// The folder.
        dir: PathBuf,
    },
    /// A shard folder's plan cannot be read.
    #[error("{path}: {source}")]
    BadPlan {
        /// plan.json.
        path: PathBuf,
        /// What serde said.
        #[source]
        source: serde_json::Error,
    },
    /// Merged shard folders of different plans.
    #[error("{dir} was made with another plan than the first folder")]
    MixedPlans {
        /// The odd folder.
        dir: PathBuf,
    },
    /// `simple merge` with no folder.
    #[error("give at least one folder to merge")]
    NothingToMerge,
    /// Units missing from every merged folder.
    #[error("{count} units are in none of the folders, e.g. {example}")]
    MissingUnits {
        /// How many.
        count: usize,
        /// The first one, label/unit.
        example: String,
    },
    /// A unit of a study run whole failed.
    #[error("{study}/{unit}: {source}")]
    Unit {
        /// The study.
        study: &'static str,
        /// The unit.
        unit: String,
        /// Why.
        #[source]
        source: StudyError,
    },
    /// A study could not be finished from its fragments.
    #[error("{study}: {source}")]
    Finish {
        /// The study.
        study: String,
        /// Why.
        #[source]
        source: StudyError,
    },
    /// A sweep's plan could not be rebuilt.
    #[error(transparent)]
    Sweep(#[from] Box<sweep::SweepError>),
}

/// One job of a batch: a bound study and the label of its fragments' folder.
pub struct Job<'a> {
    /// The fragments' folder under `.units/`.
    pub label: String,
    /// The study and its configuration.
    pub bound: Box<dyn BoundStudy + 'a>,
}

/// What a batch is: the plan (stored as `.units/plan.json`, compared on `--resume` and
/// merge) and its jobs.
pub struct Batch<'a> {
    /// The plan, as JSON: `{"kind": "reproduce", ...}` or `{"kind": "sweep", ...}`.
    pub plan: serde_json::Value,
    /// The jobs, in output order.
    pub jobs: Vec<Job<'a>>,
}

fn plan_path(out: &Path) -> PathBuf {
    units_dir(out).join("plan.json")
}

fn write_plan(out: &Path, plan: &serde_json::Value) -> Result<(), IoError> {
    let dir = units_dir(out);
    std::fs::create_dir_all(&dir).map_err(|e| IoError::new(&dir, e))?;
    write_atomic(
        &plan_path(out),
        &serde_json::to_vec(plan).expect("plain data"),
    )
}

/// The plan stored in a batch folder, if any.
pub fn read_plan(dir: &Path) -> Result<serde_json::Value, EngineError> {
    let path = plan_path(dir);
    let bytes = std::fs::read(&path).map_err(|e| IoError::new(&path, e))?;
    serde_json::from_slice(&bytes).map_err(|source| EngineError::BadPlan { path, source })
}

/// A unit of the whole batch: its job and its index there.
#[derive(Debug, Clone, Copy)]
struct UnitRef {
    job: usize,
    unit: usize,
}

fn all_units(jobs: &[Job<'_>]) -> Vec<UnitRef> {
    jobs.iter()
        .enumerate()
        .flat_map(|(j, b)| (0..b.bound.units().len()).map(move |u| UnitRef { job: j, unit: u }))
        .collect()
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
    let mine: Vec<UnitRef> = all_units(&batch.jobs)
        .into_iter()
        .enumerate()
        .filter(|(k, _)| shard.is_none_or(|s| k % s.count == s.index))
        .map(|(_, u)| u)
        .collect();
    let id = |u: &UnitRef| {
        let j = &batch.jobs[u.job];
        (j.label.as_str(), &j.bound.units()[u.unit])
    };
    let mut pending: Vec<UnitRef> = mine
        .iter()
        .filter(|u| {
            let (label, unit) = id(u);
            !(resume && fragment_ok(out, label, unit))
        })
        .copied()
        .collect();
    let skipped = mine.len() - pending.len();
    // Longest first, so that the workers finish together (a stable sort keeps the order
    // within a study).
    pending.sort_by_key(|u| std::cmp::Reverse(batch.jobs[u.job].bound.unit_cost()));
    // Progress per study (a sweep's variants of one study share a line).
    let mut totals: Vec<(&'static str, usize)> = Vec::new();
    for u in &pending {
        let name = batch.jobs[u.job].bound.name();
        match totals.iter_mut().find(|(n, _)| *n == name) {
            Some((_, c)) => *c += 1,
            None => totals.push((name, 1)),
        }
    }
    let progress = Progress::new(&totals);
    let log_start = Instant::now();
    let results = map_indexed(pending.len(), jobs, |i| {
        let u = pending[i];
        let (label, unit) = id(&u);
        let name = batch.jobs[u.job].bound.name();
        progress.start(name);
        let t0 = Instant::now();
        let r = batch.jobs[u.job]
            .bound
            .run_unit(u.unit)
            .and_then(|bytes| Ok(write_fragment(out, label, unit, &bytes)?));
        progress.tick(name);
        (r, t0.elapsed().as_secs_f64())
    });
    let mut failed = Vec::new();
    let mut log = String::new();
    for (u, (r, secs)) in pending.iter().zip(results) {
        let (label, unit) = id(u);
        log.push_str(&format!(
            "{label} {unit} {secs:.3} s{}\n",
            if r.is_ok() { "" } else { " FAILED" }
        ));
        if let Err(error) = r {
            failed.push(FailedUnit {
                study: label.to_owned(),
                unit: unit.clone(),
                error,
            });
        }
    }
    log.push_str(&format!(
        "units run {} in {:.1} s with {} jobs\n",
        pending.len(),
        log_start.elapsed().as_secs_f64(),
        jobs
    ));
    if let Some(peak) = crate::io::peak_resident_bytes() {
        log.push_str(&format!(
            "peak resident memory {:.1} MB\n",
            peak as f64 / 1e6
        ));
    }
    let _ = write_atomic(&out.join("run.log"), log.as_bytes());
    Ok(BatchReport {
        ran: pending.len(),
        skipped,
        failed,
    })
}

/// A job's fragments in unit order, if every one is there.
pub fn job_fragments(out: &Path, job: &Job<'_>) -> Option<Vec<Vec<u8>>> {
    job.bound
        .units()
        .iter()
        .map(|u| read_fragment(out, &job.label, u))
        .collect()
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
    let r = run_batch(&opts.out, &batch, opts.jobs, opts.resume, opts.shard, true)?;
    let finished = finish_reproduce(&opts.out, &opts.plan, &batch)?;
    Ok(RunReport {
        ran: r.ran,
        skipped: r.skipped,
        failed: r.failed,
        finished,
    })
}

/// Writes the files of every study whose fragments are all present, and the results README
/// when all are.
fn finish_reproduce(
    out: &Path,
    plan: &Plan,
    batch: &Batch<'_>,
) -> Result<Vec<String>, EngineError> {
    let mut finished = Vec::new();
    let mut summaries: Vec<(&'static str, StudySummary)> = Vec::new();
    for job in &batch.jobs {
        let Some(fragments) = job_fragments(out, job) else {
            continue;
        };
        let b = &job.bound;
        // The study's folder is replaced as a whole: no file of an earlier run stays beside
        // the new ones, and a failure leaves the earlier folder as it was.
        let mut summary = StudySummary::default();
        crate::io::replace_dir(&out.join(&job.label), |dir| -> Result<(), EngineError> {
            summary = b
                .finish(fragments, dir)
                .map_err(|source| EngineError::Finish {
                    study: job.label.clone(),
                    source,
                })?;
            Ok(())
        })?;
        finished.push(job.label.clone());
        summaries.push((b.name(), summary));
    }
    if finished.len() == batch.jobs.len() {
        results_readme::write(out, plan, &summaries)?;
    }
    Ok(finished)
}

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
            None => missing.push(format!("{label}/{unit}")),
        }
    }
    if let Some(example) = missing.first() {
        return Err(EngineError::MissingUnits {
            count: missing.len(),
            example: example.clone(),
        });
    }
    Ok(())
}

/// Joins shard folders (of `simple reproduce` or of `simple sweep`) into `out` and writes
/// every file of the full run.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Vec<String>, EngineError> {
    let mut plan: Option<serde_json::Value> = None;
    for d in dirs {
        let this = read_plan(d)?;
        if plan.as_ref().is_some_and(|q| *q != this) {
            return Err(EngineError::MixedPlans { dir: d.clone() });
        }
        plan = Some(this);
    }
    let plan = plan.ok_or(EngineError::NothingToMerge)?;
    if plan.get("kind").and_then(|k| k.as_str()) == Some("sweep") {
        return sweep::merge(&plan, dirs, out);
    }
    let reproduce: Plan =
        serde_json::from_value(plan["plan"].clone()).map_err(|source| EngineError::BadPlan {
            path: plan_path(&dirs[0]),
            source,
        })?;
    let batch = reproduce_batch(&reproduce);
    gather(dirs, out, &batch)?;
    finish_reproduce(out, &reproduce, &batch)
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
                source,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut summary = StudySummary::default();
    crate::io::replace_dir(out, |dir| -> Result<(), EngineError> {
        summary = bound
            .finish(fragments, dir)
            .map_err(|source| EngineError::Finish {
                study: bound.name().to_owned(),
                source,
            })?;
        Ok(())
    })?;
    Ok(summary)
}
