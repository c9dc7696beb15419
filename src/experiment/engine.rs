//! The batch engine behind `simple reproduce`: every study's units of work, run in parallel,
//! deterministic, crash-safe, resumable and shardable. It knows studies only through
//! [`BoundStudy`].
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
use super::study::{BoundStudy, Plan, Study, StudyError, StudySummary};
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
    /// Its study.
    pub study: &'static str,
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
    /// Studies whose files were written.
    pub finished: Vec<&'static str>,
}

/// Why a batch run could not go on.
#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    /// A file or folder could not be written.
    #[error(transparent)]
    Io(#[from] IoError),
    /// `--resume` into a folder made with another plan.
    #[error("{dir} was made with another plan ({old:?}); resume with the same --quick and --seed")]
    OtherPlan {
        /// The folder.
        dir: PathBuf,
        /// The plan found there.
        old: Option<Plan>,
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
        /// The first one, study/unit.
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
        study: &'static str,
        /// Why.
        #[source]
        source: StudyError,
    },
}

fn plan_path(out: &Path) -> PathBuf {
    units_dir(out).join("plan.json")
}

fn write_plan(out: &Path, plan: &Plan) -> Result<(), IoError> {
    let dir = units_dir(out);
    std::fs::create_dir_all(&dir).map_err(|e| IoError::new(&dir, e))?;
    write_atomic(
        &plan_path(out),
        &serde_json::to_vec(plan).expect("plain data"),
    )
}

/// A unit of the whole plan: its study (index into the bound list) and its index there.
#[derive(Debug, Clone, Copy)]
struct UnitRef {
    study: usize,
    unit: usize,
}

fn all_units(bound: &[Box<dyn BoundStudy + '_>]) -> Vec<UnitRef> {
    bound
        .iter()
        .enumerate()
        .flat_map(|(s, b)| (0..b.units().len()).map(move |u| UnitRef { study: s, unit: u }))
        .collect()
}

/// Runs the plan's units (this shard's, and only the missing ones with `resume`), then writes
/// every study whose fragments are complete.
pub fn run(opts: &RunOptions) -> Result<RunReport, EngineError> {
    let out = &opts.out;
    std::fs::create_dir_all(units_dir(out)).map_err(|e| IoError::new(out, e))?;
    remove_stale_temporaries(out);
    if let Ok(bytes) = std::fs::read(plan_path(out)) {
        let old: Option<Plan> = serde_json::from_slice(&bytes).ok();
        if opts.resume && old.as_ref() != Some(&opts.plan) {
            return Err(EngineError::OtherPlan {
                dir: out.clone(),
                old,
            });
        }
    }
    write_plan(out, &opts.plan)?;
    let studies = registry::all();
    let bound: Vec<Box<dyn BoundStudy>> = studies.iter().map(|s| s.bind(&opts.plan)).collect();
    let mine: Vec<UnitRef> = all_units(&bound)
        .into_iter()
        .enumerate()
        .filter(|(k, _)| opts.shard.is_none_or(|s| k % s.count == s.index))
        .map(|(_, u)| u)
        .collect();
    let id = |u: &UnitRef| (bound[u.study].name(), &bound[u.study].units()[u.unit]);
    let mut pending: Vec<UnitRef> = mine
        .iter()
        .filter(|u| {
            let (study, unit) = id(u);
            !(opts.resume && fragment_ok(out, study, unit))
        })
        .copied()
        .collect();
    let skipped = mine.len() - pending.len();
    // Longest first, so that the workers finish together (a stable sort keeps the order
    // within a study).
    pending.sort_by_key(|u| std::cmp::Reverse(bound[u.study].unit_cost()));
    let totals: Vec<(&'static str, usize)> = bound
        .iter()
        .enumerate()
        .map(|(s, b)| (b.name(), pending.iter().filter(|u| u.study == s).count()))
        .collect();
    let progress = Progress::new(&totals);
    let log_start = Instant::now();
    let results = map_indexed(pending.len(), opts.jobs, |i| {
        let u = pending[i];
        let (study, unit) = id(&u);
        progress.start(study);
        let t0 = Instant::now();
        let r = bound[u.study]
            .run_unit(u.unit)
            .and_then(|bytes| Ok(write_fragment(out, study, unit, &bytes)?));
        progress.tick(study);
        (r, t0.elapsed().as_secs_f64())
    });
    let mut failed = Vec::new();
    let mut log = String::new();
    for (u, (r, secs)) in pending.iter().zip(results) {
        let (study, unit) = id(u);
        log.push_str(&format!(
            "{study} {unit} {secs:.3} s{}\n",
            if r.is_ok() { "" } else { " FAILED" }
        ));
        if let Err(error) = r {
            failed.push(FailedUnit {
                study,
                unit: unit.clone(),
                error,
            });
        }
    }
    log.push_str(&format!(
        "units run {} in {:.1} s with {} jobs\n",
        pending.len(),
        log_start.elapsed().as_secs_f64(),
        opts.jobs
    ));
    if let Some(peak) = crate::io::peak_resident_bytes() {
        log.push_str(&format!(
            "peak resident memory {:.1} MB\n",
            peak as f64 / 1e6
        ));
    }
    let _ = write_atomic(&out.join("run.log"), log.as_bytes());
    let finished = finish(out, &opts.plan, &bound)?;
    Ok(RunReport {
        ran: pending.len(),
        skipped,
        failed,
        finished,
    })
}

/// Writes the files of every study whose fragments are all present, and the results README
/// when all are.
fn finish(
    out: &Path,
    plan: &Plan,
    bound: &[Box<dyn BoundStudy + '_>],
) -> Result<Vec<&'static str>, EngineError> {
    let mut finished = Vec::new();
    let mut summaries: Vec<(&'static str, StudySummary)> = Vec::new();
    for b in bound {
        let fragments: Option<Vec<Vec<u8>>> = b
            .units()
            .iter()
            .map(|u| read_fragment(out, b.name(), u))
            .collect();
        let Some(fragments) = fragments else {
            continue;
        };
        // The study's folder is replaced as a whole: no file of an earlier run stays beside
        // the new ones, and a failure leaves the earlier folder as it was.
        let mut summary = StudySummary::default();
        crate::io::replace_dir(&out.join(b.name()), |dir| -> Result<(), EngineError> {
            summary = b
                .finish(fragments, dir)
                .map_err(|source| EngineError::Finish {
                    study: b.name(),
                    source,
                })?;
            Ok(())
        })?;
        finished.push(b.name());
        summaries.push((b.name(), summary));
    }
    if finished.len() == bound.len() {
        results_readme::write(out, plan, &summaries)?;
    }
    Ok(finished)
}

/// Copies the fragments of several shard folders into `out` and writes what is complete.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Vec<&'static str>, EngineError> {
    let mut plan: Option<Plan> = None;
    for d in dirs {
        let path = plan_path(d);
        let bytes = std::fs::read(&path).map_err(|e| IoError::new(&path, e))?;
        let this: Plan = serde_json::from_slice(&bytes)
            .map_err(|source| EngineError::BadPlan { path, source })?;
        if plan.as_ref().is_some_and(|q| *q != this) {
            return Err(EngineError::MixedPlans { dir: d.clone() });
        }
        plan = Some(this);
    }
    let plan = plan.ok_or(EngineError::NothingToMerge)?;
    std::fs::create_dir_all(units_dir(out)).map_err(|e| IoError::new(out, e))?;
    remove_stale_temporaries(out);
    write_plan(out, &plan)?;
    let studies = registry::all();
    let bound: Vec<Box<dyn BoundStudy>> = studies.iter().map(|s| s.bind(&plan)).collect();
    let mut missing = Vec::new();
    for u in all_units(&bound) {
        let (study, unit) = (bound[u.study].name(), &bound[u.study].units()[u.unit]);
        let dest = fragment_path(out, study, unit);
        match dirs
            .iter()
            .map(|d| fragment_path(d, study, unit))
            .find(|p| p.is_file())
        {
            Some(src) if src != dest => {
                let bytes = std::fs::read(&src).map_err(|e| IoError::new(&src, e))?;
                write_fragment(out, study, unit, &bytes)?;
            }
            Some(_) => {}
            None if dest.is_file() => {}
            None => missing.push(format!("{study}/{unit}")),
        }
    }
    if let Some(example) = missing.first() {
        return Err(EngineError::MissingUnits {
            count: missing.len(),
            example: example.clone(),
        });
    }
    finish(out, &plan, &bound)
}

/// Runs every unit of one study in this process (no fragments on disk) on `jobs` threads,
/// then writes its files into `out` as a whole: the previous `out` stays until the new one is
/// complete. `done(k)` is called as unit k finishes. The bytes are those of the same study in
/// a batch run with the same configuration.
pub fn run_whole<S: Study>(
    study: &S,
    config: &S::Config,
    jobs: usize,
    out: &Path,
    done: &(dyn Fn(usize) + Sync),
) -> Result<StudySummary, EngineError> {
    let units = study.units(config);
    let fail = |unit: usize, source| EngineError::Unit {
        study: study.name(),
        unit: units.get(unit).cloned().unwrap_or_default(),
        source,
    };
    let context = study.prepare(config).map_err(|e| fail(0, e))?;
    let fragments = map_indexed(units.len(), jobs, |k| {
        let r = study.run_unit(&context, config, k);
        done(k);
        r
    });
    let fragments = fragments
        .into_iter()
        .enumerate()
        .map(|(k, r)| r.map_err(|e| fail(k, e)))
        .collect::<Result<Vec<_>, _>>()?;
    let mut summary = None;
    crate::io::replace_dir(out, |dir| -> Result<(), EngineError> {
        summary =
            Some(
                study
                    .finish(config, fragments, dir)
                    .map_err(|source| EngineError::Finish {
                        study: study.name(),
                        source,
                    })?,
            );
        Ok(())
    })?;
    Ok(summary.unwrap_or_default())
}
