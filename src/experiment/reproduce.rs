//! `simple reproduce`: every experiment as independent units of work, run in parallel,
//! deterministic, crash-safe, resumable and shardable.
//!
//! Each unit (a controller check, a vector-field study, one rollout) writes its result as a
//! fragment, atomically, into `OUT/.units/<experiment>/<unit>.json` as soon as it is done. When
//! all fragments of an experiment are there, its files are written from them. So:
//! - the bytes do not depend on `--jobs` or on scheduling (every unit draws from its own seed);
//! - a killed run leaves only whole fragments, and `--resume` runs just the missing ones;
//! - `--shard K/N` runs units k with k mod N = K, and `simple merge` joins the shards' fragments
//!   into exactly the files of the full run.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use super::controller_checks::{self as checks, CheckParams, CheckRun};
use super::parallel::map_indexed;
use super::rollouts::{self, RolloutParams, RolloutUnit, Variant, VariantSetup};
use super::vector_fields::{self, FieldParams};
use crate::policy::letters;

/// What a run reproduces, with which sizes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    pub quick: bool,
    pub seed: u64,
}

impl Plan {
    fn checks(&self) -> CheckParams {
        CheckParams::default()
    }
    fn fields(&self) -> FieldParams {
        FieldParams {
            grid: if self.quick { 15 } else { 25 },
            seed: self.seed,
            ..FieldParams::default()
        }
    }
    fn rollouts(&self) -> RolloutParams {
        RolloutParams {
            rollouts: if self.quick { 40 } else { 200 },
            seed: self.seed,
            ..RolloutParams::default()
        }
    }
}

/// The experiments, in output order.
pub const EXPERIMENTS: [&str; 3] = ["controller_checks", "vector_fields", "rollouts"];

/// One unit of work.
#[derive(Debug, Clone, PartialEq)]
pub struct Unit {
    pub experiment: &'static str,
    pub id: String,
}

/// Every unit of the plan, in a fixed order.
pub fn units(plan: &Plan) -> Vec<Unit> {
    let mut out = Vec::new();
    for name in checks::UNITS {
        out.push(Unit {
            experiment: "controller_checks",
            id: name.to_owned(),
        });
    }
    out.push(Unit {
        experiment: "vector_fields",
        id: "fields".to_owned(),
    });
    let n = plan.rollouts().rollouts;
    for v in [Variant::PoseTime, Variant::PoseOnly, Variant::TimeOnly] {
        for r in 0..n {
            out.push(Unit {
                experiment: "rollouts",
                id: format!("{}-{r:04}", v.name()),
            });
        }
    }
    out
}

/// A shard spec K/N (0 ≤ K < N).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let (k, n) = s
            .split_once('/')
            .ok_or_else(|| format!("{s:?}: expected K/N, e.g. 0/4"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| format!("{s:?}: K is not a number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| format!("{s:?}: N is not a number"))?;
        if n == 0 || k >= n {
            return Err(format!("{s:?}: need 0 ≤ K < N"));
        }
        Ok(Shard { index: k, count: n })
    }
}

fn units_dir(out: &Path) -> PathBuf {
    out.join(".units")
}

fn fragment_path(out: &Path, unit: &Unit) -> PathBuf {
    units_dir(out)
        .join(unit.experiment)
        .join(format!("{}.json", unit.id))
}

/// Removes temporary files left by a killed run (`.<name>.tmp-<pid>`), so that no partial
/// file remains.
pub fn remove_stale_temporaries(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let path = e.path();
        let name = e.file_name().to_string_lossy().into_owned();
        if path.is_dir() {
            remove_stale_temporaries(&path);
        } else if name.starts_with('.') && name.contains(".tmp-") || name.contains(".npz.tmp-") {
            let _ = std::fs::remove_file(&path);
        }
    }
}

/// Runs one unit and returns its fragment (JSON bytes).
fn run_unit(plan: &Plan, unit: &Unit) -> Result<Vec<u8>, String> {
    let json = |v: &dyn erased::Json| v.to_json();
    match unit.experiment {
        "controller_checks" => {
            let i = checks::UNITS
                .iter()
                .position(|u| *u == unit.id)
                .ok_or("unknown check")?;
            let runs = checks::run_unit(&plan.checks(), i).map_err(|e| e.to_string())?;
            Ok(json(&runs))
        }
        "vector_fields" => Ok(b"{}".to_vec()),
        "rollouts" => {
            let (variant, r) = parse_rollout_id(&unit.id)?;
            let demo = letters::letter_b();
            let params = plan.rollouts();
            let setup = VariantSetup::new(&demo, variant, &params).map_err(|e| e.to_string())?;
            Ok(json(&setup.run(&demo, variant, &params, r)))
        }
        other => Err(format!("unknown experiment {other}")),
    }
}

/// Serialising a fragment without naming its type at the call site.
mod erased {
    pub trait Json {
        fn to_json(&self) -> Vec<u8>;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> Vec<u8> {
            serde_json::to_vec(self).expect("plain data serialises")
        }
    }
}

fn parse_rollout_id(id: &str) -> Result<(Variant, usize), String> {
    let (v, r) = id
        .rsplit_once('-')
        .ok_or_else(|| format!("bad rollout unit {id}"))?;
    let variant = Variant::ALL
        .into_iter()
        .find(|x| x.name() == v)
        .ok_or_else(|| format!("bad variant in {id}"))?;
    Ok((
        variant,
        r.parse().map_err(|_| format!("bad index in {id}"))?,
    ))
}

fn read_fragment<T: serde::de::DeserializeOwned>(out: &Path, unit: &Unit) -> Option<T> {
    let bytes = std::fs::read(fragment_path(out, unit)).ok()?;
    serde_json::from_slice(&bytes).ok()
}

fn fragment_ok(out: &Path, unit: &Unit) -> bool {
    let p = fragment_path(out, unit);
    std::fs::read(&p).is_ok_and(|b| serde_json::from_slice::<serde_json::Value>(&b).is_ok())
}

/// Progress on stderr: a redrawn line on a terminal, otherwise a line every 10 %.
struct Progress {
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    start: Instant,
    tty: bool,
    last_decile: std::sync::atomic::AtomicUsize,
}

impl Progress {
    fn new(total: usize) -> Progress {
        Progress {
            total,
            done: 0.into(),
            start: Instant::now(),
            tty: std::io::stderr().is_terminal(),
            last_decile: 0.into(),
        }
    }

    fn tick(&self, unit: &Unit) {
        use std::sync::atomic::Ordering::Relaxed;
        let done = self.done.fetch_add(1, Relaxed) + 1;
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = elapsed / done as f64 * (self.total - done) as f64;
        if self.tty {
            let width = 30;
            let filled = width * done / self.total.max(1);
            eprint!(
                "\r[{}{}] {done}/{} units  {}  ETA {eta:.0} s   ",
                "#".repeat(filled),
                "-".repeat(width - filled),
                self.total,
                unit.experiment
            );
            if done == self.total {
                eprintln!();
            }
        } else {
            let decile = 10 * done / self.total.max(1);
            if decile > self.last_decile.swap(decile, Relaxed) || done == self.total {
                eprintln!(
                    "progress: {done}/{} units ({}), ETA {eta:.0} s",
                    self.total, unit.experiment
                );
            }
        }
    }
}

/// Options of a reproduce run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    pub out: PathBuf,
    pub plan: Plan,
    pub jobs: usize,
    pub resume: bool,
    pub shard: Option<Shard>,
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct RunReport {
    pub ran: usize,
    pub skipped: usize,
    pub failed: Vec<(String, String)>,
    pub finished: Vec<&'static str>,
}

/// Runs the plan's units (this shard's, and only the missing ones with `resume`), then writes
/// every experiment whose fragments are complete.
pub fn run(opts: &RunOptions) -> Result<RunReport, crate::Error> {
    let out = &opts.out;
    std::fs::create_dir_all(units_dir(out)).map_err(|e| crate::Error::io(out, e))?;
    remove_stale_temporaries(out);
    let plan_path = units_dir(out).join("plan.json");
    if let Ok(bytes) = std::fs::read(&plan_path) {
        let old: Option<Plan> = serde_json::from_slice(&bytes).ok();
        if opts.resume && old.as_ref() != Some(&opts.plan) {
            return Err(crate::Error::Input(format!(
                "{} was made with another plan ({old:?}); resume with the same --quick and --seed",
                out.display()
            )));
        }
    }
    crate::io::write_atomic(
        &plan_path,
        &serde_json::to_vec(&opts.plan).expect("plain data"),
    )
    .map_err(|e| crate::Error::io(&plan_path, e))?;
    let all = units(&opts.plan);
    let mine: Vec<Unit> = all
        .iter()
        .enumerate()
        .filter(|(k, _)| opts.shard.is_none_or(|s| k % s.count == s.index))
        .map(|(_, u)| u.clone())
        .collect();
    let pending: Vec<Unit> = mine
        .iter()
        .filter(|u| !(opts.resume && fragment_ok(out, u)))
        .cloned()
        .collect();
    let skipped = mine.len() - pending.len();
    let progress = Progress::new(pending.len());
    let log_start = Instant::now();
    let results = map_indexed(pending.len(), opts.jobs, |i| {
        let unit = &pending[i];
        let t0 = Instant::now();
        let r = run_unit(&opts.plan, unit).and_then(|bytes| {
            let path = fragment_path(out, unit);
            std::fs::create_dir_all(path.parent().expect("fragments live in a folder"))
                .and_then(|()| crate::io::write_atomic(&path, &bytes))
                .map_err(|e| format!("{}: {e}", path.display()))
        });
        progress.tick(unit);
        (r, t0.elapsed().as_secs_f64())
    });
    let mut failed = Vec::new();
    let mut log = String::new();
    for (unit, (r, secs)) in pending.iter().zip(&results) {
        log.push_str(&format!(
            "{} {} {:.3} s{}\n",
            unit.experiment,
            unit.id,
            secs,
            if r.is_ok() { "" } else { " FAILED" }
        ));
        if let Err(e) = r {
            failed.push((
                format!("{}/{} (seed {})", unit.experiment, unit.id, opts.plan.seed),
                e.clone(),
            ));
        }
    }
    log.push_str(&format!(
        "units run {} in {:.1} s with {} jobs\n",
        pending.len(),
        log_start.elapsed().as_secs_f64(),
        opts.jobs
    ));
    let _ = crate::io::write_atomic(&out.join("run.log"), log.as_bytes());
    let finished = finish(out, &opts.plan)?;
    Ok(RunReport {
        ran: pending.len(),
        skipped,
        failed,
        finished,
    })
}

/// Writes the files of every experiment whose fragments are all present, and the results
/// README when all are.
pub fn finish(out: &Path, plan: &Plan) -> Result<Vec<&'static str>, crate::Error> {
    let all = units(plan);
    let mut finished = Vec::new();
    for name in EXPERIMENTS {
        let mine: Vec<&Unit> = all.iter().filter(|u| u.experiment == name).collect();
        if !mine.iter().all(|u| fragment_ok(out, u)) {
            continue;
        }
        let dir = out.join(name);
        match name {
            "controller_checks" => {
                let mut runs: Vec<CheckRun> = Vec::new();
                for u in &mine {
                    runs.extend(
                        read_fragment::<Vec<CheckRun>>(out, u).ok_or_else(|| bad_fragment(u))?,
                    );
                }
                checks::write_runs(&dir, &plan.checks(), &runs)?;
            }
            "vector_fields" => {
                vector_fields::write_all(&dir, &letters::letter_b(), "builtin:B", &plan.fields())?;
            }
            _ => {
                let demo = letters::letter_b();
                let params = plan.rollouts();
                let mut results = Vec::new();
                for v in [Variant::PoseTime, Variant::PoseOnly, Variant::TimeOnly] {
                    let prefix = format!("{}-", v.name());
                    let units: Vec<RolloutUnit> = mine
                        .iter()
                        .filter(|u| u.id.starts_with(&prefix))
                        .map(|u| read_fragment(out, u).ok_or_else(|| bad_fragment(u)))
                        .collect::<Result<_, _>>()?;
                    results.push(rollouts::assemble(&demo, v, &params, units));
                }
                rollouts::write_results(&dir, &demo, "builtin:B", &params, &results)?;
            }
        }
        finished.push(name);
    }
    if finished.len() == EXPERIMENTS.len() {
        write_readme(out, plan)?;
    }
    Ok(finished)
}

fn bad_fragment(u: &Unit) -> crate::Error {
    crate::Error::Input(format!("fragment {}/{} cannot be read", u.experiment, u.id))
}

/// Copies the fragments of several shard folders into `out` and writes what is complete.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Vec<&'static str>, crate::Error> {
    let mut plan: Option<Plan> = None;
    for d in dirs {
        let p = units_dir(d).join("plan.json");
        let bytes = std::fs::read(&p).map_err(|e| crate::Error::io(&p, e))?;
        let this: Plan = serde_json::from_slice(&bytes)
            .map_err(|e| crate::Error::Input(format!("{}: {e}", p.display())))?;
        if plan.as_ref().is_some_and(|q| *q != this) {
            return Err(crate::Error::Input(format!(
                "{} was made with another plan",
                d.display()
            )));
        }
        plan = Some(this);
    }
    let plan =
        plan.ok_or_else(|| crate::Error::Input("give at least one folder to merge".into()))?;
    std::fs::create_dir_all(units_dir(out)).map_err(|e| crate::Error::io(out, e))?;
    remove_stale_temporaries(out);
    let plan_path = units_dir(out).join("plan.json");
    crate::io::write_atomic(&plan_path, &serde_json::to_vec(&plan).expect("plain data"))
        .map_err(|e| crate::Error::io(&plan_path, e))?;
    let all = units(&plan);
    let mut missing = Vec::new();
    for u in &all {
        let dest = fragment_path(out, u);
        if let Some(src) = dirs
            .iter()
            .map(|d| fragment_path(d, u))
            .find(|p| p.is_file())
        {
            if src != dest {
                let bytes = std::fs::read(&src).map_err(|e| crate::Error::io(&src, e))?;
                std::fs::create_dir_all(dest.parent().expect("in a folder"))
                    .map_err(|e| crate::Error::io(&dest, e))?;
                crate::io::write_atomic(&dest, &bytes).map_err(|e| crate::Error::io(&dest, e))?;
            }
        } else if !dest.is_file() {
            missing.push(format!("{}/{}", u.experiment, u.id));
        }
    }
    if !missing.is_empty() {
        return Err(crate::Error::Input(format!(
            "{} units are in none of the folders, e.g. {}",
            missing.len(),
            missing[0]
        )));
    }
    finish(out, &plan)
}

/// results/README.md: the headline metrics beside the paper's, with the figures.
fn write_readme(out: &Path, plan: &Plan) -> Result<(), crate::Error> {
    let read = |p: &str| std::fs::read_to_string(out.join(p)).unwrap_or_default();
    let checks_csv = read("controller_checks/summary.csv");
    let passed = checks_csv
        .lines()
        .skip(1)
        .filter(|l| l.ends_with(",true"))
        .count();
    let total = checks_csv.lines().skip(1).count();
    let rollouts_csv = read("rollouts/summary.csv");
    let mut rows = String::new();
    for line in rollouts_csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() == 7 {
            let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
            let paper = match f[0] {
                "pose_time" => "always converges, bounded fluctuations",
                "pose_only" => "degrades after the junction (divergent rollouts)",
                _ => "(not in the paper)",
            };
            rows.push_str(&format!(
                "| rollouts `{}` | converged {:.1} %, final error mean {:.4} / max {:.4} | {paper} |\n",
                f[0],
                100.0 * num(f[6]),
                num(f[3]),
                num(f[4])
            ));
        }
    }
    let text = format!(
        "# Results\n\nGenerated by `simple reproduce` ({} sizes, seed {}); every folder holds its CSV, figures and `manifest.json` (exact parameters, seed, git revision, MuJoCo and crate versions). Timings are in `run.log`.\n\n| experiment | ours | paper |\n|---|---|---|\n| controller checks | {passed} of {total} checks pass | (bounds of §IV-C to §IV-E) |\n{rows}\n## GP vs GGP (paper Fig. 3)\n\n![GP vs GGP](vector_fields/gp_vs_ggp.png)\n\n## Time-belief fields (paper Fig. 5)\n\n![time belief](vector_fields/time_belief.png)\n\n## Rollouts (paper Fig. 6)\n\n![rollouts](rollouts/rollouts.png)\n",
        if plan.quick { "quick" } else { "the paper's" },
        plan.seed
    );
    crate::io::write_atomic(&out.join("README.md"), text.as_bytes())
        .map_err(|e| crate::Error::io(out, e))
}
