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
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use super::fragments::{
    clear_failure, fragment_ok, fragment_path, read_failure, read_fragment, units_dir,
    write_failure, write_fragment, FailureRecord,
};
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
    /// The output's filesystem is full (or over quota): the run stopped starting units.
    #[error(
        "{dir}: no space left on its filesystem; the batch stopped, every finished unit is kept \
         whole and no partial file is left: free space, then rerun with --resume"
    )]
    DiskFull {
        /// The output folder.
        dir: PathBuf,
        /// The write that failed.
        #[source]
        source: IoError,
    },
}

impl EngineError {
    /// This error, or [`EngineError::DiskFull`] for `out` if it comes from a full filesystem.
    pub fn or_disk_full(self, out: &Path) -> EngineError {
        let full = match &self {
            EngineError::Io(e) => storage_full(e),
            EngineError::Finish {
                source: StudyError::Io(e),
                ..
            } => storage_full(e),
            _ => false,
        };
        if !full {
            return self;
        }
        match self {
            EngineError::Io(source)
            | EngineError::Finish {
                source: StudyError::Io(source),
                ..
            } => EngineError::DiskFull {
                dir: out.to_owned(),
                source,
            },
            other => other,
        }
    }
}

/// Whether a write failed because the filesystem is full or the quota is used up.
pub fn storage_full(e: &IoError) -> bool {
    use std::io::ErrorKind;
    // ENOSPC and EDQUOT on Linux, for kernels or wrappers that do not map them.
    matches!(
        e.source.kind(),
        ErrorKind::StorageFull | ErrorKind::QuotaExceeded
    ) || matches!(e.source.raw_os_error(), Some(28 | 122))
}

/// Whether a unit failed because its simulation diverged (MuJoCo reported instability).
pub fn diverged(e: &StudyError) -> bool {
    use super::bimanual::TaskError;
    use crate::execution::SessionError;
    use crate::mujoco::MjError;
    use crate::robot::RobotError;
    let unstable = |m: &MjError| matches!(m, MjError::Unstable { .. });
    match e {
        StudyError::Engine(m)
        | StudyError::Task(TaskError::Engine(m))
        | StudyError::Session(SessionError::Robot(RobotError::Engine(m)))
        | StudyError::Task(TaskError::Session(SessionError::Robot(RobotError::Engine(m)))) => {
            unstable(m)
        }
        _ => false,
    }
}

/// An error and the causes it does not already say, joined by ": ".
fn error_chain(e: &dyn std::error::Error) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let t = s.to_string();
        if !text.contains(&t) {
            text.push_str(": ");
            text.push_str(&t);
        }
        source = s.source();
    }
    text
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
fn write_failures_csv(out: &Path, batch: &Batch<'_>) -> Result<(), IoError> {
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
    // Set when the disk is full: the units not yet started are left for `--resume`.
    let stop = AtomicBool::new(false);
    let results = map_indexed(pending.len(), jobs, |i| {
        if stop.load(Ordering::Relaxed) {
            return (Outcome::NotRun, 0.0);
        }
        let u = pending[i];
        let (label, unit) = id(&u);
        let name = batch.jobs[u.job].bound.name();
        progress.start(name);
        let t0 = Instant::now();
        let outcome = match batch.jobs[u.job].bound.run_unit(u.unit) {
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
        progress.tick(name);
        (outcome, t0.elapsed().as_secs_f64())
    });
    let mut failed = Vec::new();
    let mut disk_full = None;
    let (mut ran, mut not_run) = (0, 0);
    let mut log = String::new();
    for (u, (outcome, secs)) in pending.iter().zip(results) {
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
        log.push_str(&format!("{label} {unit} {secs:.3} s{status}\n"));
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
fn finish_reproduce(
    out: &Path,
    plan: &Plan,
    batch: &Batch<'_>,
) -> Result<Vec<String>, EngineError> {
    let mut finished = Vec::new();
    let mut summaries: Vec<(&'static str, StudySummary)> = Vec::new();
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
    if summaries.len() == batch.jobs.len() {
        results_readme::write(out, plan, &summaries)?;
    }
    Ok(finished)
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
fn incomplete_summary(job: &Job<'_>, failed: &[(String, FailureRecord)]) -> StudySummary {
    let units: Vec<&str> = failed.iter().map(|(u, _)| u.as_str()).collect();
    StudySummary {
        rows: vec![super::study::ResultRow {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mujoco::{MjError, Warning};

    /// Three units; the one named in `diverges` fails as an unstable simulation would.
    struct Fake {
        units: Vec<String>,
        diverges: Option<usize>,
    }

    impl BoundStudy for Fake {
        fn name(&self) -> &'static str {
            "fake"
        }
        fn config_json(&self) -> serde_json::Value {
            serde_json::Value::Null
        }
        fn units(&self) -> &[String] {
            &self.units
        }
        fn unit_cost(&self) -> u32 {
            1
        }
        fn run_unit(&self, index: usize) -> Result<Vec<u8>, StudyError> {
            if self.diverges == Some(index) {
                return Err(StudyError::Engine(MjError::Unstable {
                    time: 1.5,
                    warning: Warning::BadQacc,
                    index: 3,
                }));
            }
            Ok(format!("{index}").into_bytes())
        }
        fn finish(&self, fragments: Vec<Vec<u8>>, dir: &Path) -> Result<StudySummary, StudyError> {
            write_atomic(&dir.join("all.txt"), &fragments.concat())?;
            Ok(StudySummary::default())
        }
        fn runs(&self, _: &[Vec<u8>]) -> Result<Vec<super::super::RunRow>, StudyError> {
            Ok(Vec::new())
        }
        fn headline(&self) -> &'static [&'static str] {
            &[]
        }
    }

    fn batch(diverges: Option<usize>) -> Batch<'static> {
        let jobs = ["a", "b"]
            .iter()
            .map(|label| Job {
                label: label.to_string(),
                bound: Box::new(Fake {
                    units: (0..3).map(|k| format!("u{k}")).collect(),
                    // Only job b has the failing unit.
                    diverges: if *label == "b" { diverges } else { None },
                }),
            })
            .collect();
        Batch {
            plan: serde_json::json!({"kind": "test"}),
            jobs,
        }
    }

    #[test]
    fn a_failed_unit_leaves_its_study_marked_incomplete_and_resume_reruns_only_it() {
        let out = std::env::temp_dir().join(format!("simple-engine-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        let plan = Plan {
            quick: true,
            seed: 0,
            log_rate_hz: 10.0,
        };
        let b = batch(Some(1));
        let r = run_batch(&out, &b, 2, false, None, true).unwrap();
        assert_eq!((r.ran, r.failed.len()), (6, 1));
        assert!(diverged(&r.failed[0].error));
        let finished = finish_reproduce(&out, &plan, &b).unwrap();
        assert_eq!(finished, ["a", "b (incomplete: 1 of 3 units failed)"]);
        assert_eq!(
            std::fs::read_to_string(out.join("a/all.txt")).unwrap(),
            "012"
        );
        assert!(!out.join("b/all.txt").exists());
        let missing = std::fs::read_to_string(out.join("b/missing_units.csv")).unwrap();
        assert!(
            missing.starts_with(
                "unit,kind,error\nu1,diverged,\"simulation became unstable at t = 1.500 s"
            ),
            "{missing}"
        );
        let failures = std::fs::read_to_string(out.join("failures.csv")).unwrap();
        assert_eq!(failures.lines().count(), 2, "{failures}");
        assert!(failures.contains("\nb,u1,diverged,"), "{failures}");
        let readme = std::fs::read_to_string(out.join("README.md")).unwrap();
        assert!(
            readme.contains("| b | **incomplete**: 1 of 3 units failed (u1)"),
            "{readme}"
        );

        // The unit succeeds when rerun: only it runs, the study is written, failures.csv goes.
        let fixed = batch(None);
        let r = run_batch(&out, &fixed, 2, true, None, true).unwrap();
        assert_eq!((r.ran, r.skipped, r.failed.len()), (1, 5, 0));
        finish_reproduce(&out, &plan, &fixed).unwrap();
        assert_eq!(
            std::fs::read_to_string(out.join("b/all.txt")).unwrap(),
            "012"
        );
        assert!(!out.join("b/missing_units.csv").exists());
        assert!(!out.join("failures.csv").exists());

        // Rerun without --resume, the unit failing again: its old fragment does not stand in.
        let r = run_batch(&out, &b, 2, false, None, true).unwrap();
        assert_eq!(r.failed.len(), 1);
        let finished = finish_reproduce(&out, &plan, &b).unwrap();
        assert_eq!(finished[1], "b (incomplete: 1 of 3 units failed)");
        assert!(out.join("failures.csv").is_file());

        // Shards: the failure recorded in its shard is merged as a failure, not as a unit
        // that no folder has.
        let shards: Vec<PathBuf> = (0..2).map(|k| out.join(format!("shard{k}"))).collect();
        for (k, d) in shards.iter().enumerate() {
            let shard = Some(Shard { index: k, count: 2 });
            run_batch(d, &b, 1, false, shard, true).unwrap();
        }
        let merged = out.join("merged");
        gather(&shards, &merged, &b).unwrap();
        let failures = std::fs::read_to_string(merged.join("failures.csv")).unwrap();
        assert!(failures.contains("\nb,u1,diverged,"), "{failures}");
        let finished = finish_reproduce(&merged, &plan, &b).unwrap();
        assert_eq!(finished, ["a", "b (incomplete: 1 of 3 units failed)"]);
        let _ = std::fs::remove_dir_all(&out);
    }
}
