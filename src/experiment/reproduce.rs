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

use super::bimanual::{self, Experiment, RunSize, Scenes, TrialOutcome};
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
    /// Rate of the dual-arm experiments' time series, Hz.
    pub log_rate_hz: f64,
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
    /// Sizes of the dual-arm experiments: the paper's 5 trials × 5 executions, or 1 × 2.
    pub fn bimanual(&self) -> RunSize {
        RunSize {
            trials: if self.quick { 1 } else { 5 },
            executions: if self.quick { 2 } else { 5 },
            seed: self.seed,
            log_rate_hz: self.log_rate_hz,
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
pub const EXPERIMENTS: [&str; 6] = [
    "controller_checks",
    "vector_fields",
    "rollouts",
    "crate_async",
    "crate_sync",
    "handover",
];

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
    for e in Experiment::ALL {
        for k in 0..plan.bimanual().trials {
            out.push(Unit {
                experiment: e.name(),
                id: format!("trial-{k:02}"),
            });
        }
    }
    out
}

fn parse_trial_id(id: &str) -> Result<usize, String> {
    id.strip_prefix("trial-")
        .and_then(|k| k.parse().ok())
        .ok_or_else(|| format!("bad trial unit {id}"))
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
        other => {
            let e = Experiment::from_name(other)
                .ok_or_else(|| format!("unknown experiment {other}"))?;
            let trial = parse_trial_id(&unit.id)?;
            let scenes = Scenes::build().map_err(|e| e.to_string())?;
            let outcome = bimanual::run_trial(e, &scenes, &plan.bimanual(), trial)
                .map_err(|e| e.to_string())?;
            Ok(json(&outcome))
        }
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

/// Progress on stderr, per experiment: a redrawn bar with the experiment's ETA on a terminal,
/// otherwise a line at every tenth of an experiment's units (and at its end).
struct Progress {
    tty: bool,
    state: std::sync::Mutex<Vec<ExperimentProgress>>,
}

struct ExperimentProgress {
    name: &'static str,
    total: usize,
    done: usize,
    started: Option<Instant>,
    last_decile: usize,
}

impl Progress {
    fn new(units: &[Unit]) -> Progress {
        let state = EXPERIMENTS
            .iter()
            .map(|&name| ExperimentProgress {
                name,
                total: units.iter().filter(|u| u.experiment == name).count(),
                done: 0,
                started: None,
                last_decile: 0,
            })
            .filter(|e| e.total > 0)
            .collect();
        Progress {
            tty: std::io::stderr().is_terminal(),
            state: std::sync::Mutex::new(state),
        }
    }

    fn with<R>(&self, unit: &Unit, f: impl FnOnce(&mut ExperimentProgress) -> R) -> Option<R> {
        let mut state = self.state.lock().unwrap_or_else(|e| e.into_inner());
        state.iter_mut().find(|e| e.name == unit.experiment).map(f)
    }

    fn start(&self, unit: &Unit) {
        self.with(unit, |e| {
            e.started.get_or_insert_with(Instant::now);
        });
    }

    fn tick(&self, unit: &Unit) {
        let tty = self.tty;
        self.with(unit, |e| {
            e.done += 1;
            let elapsed = e.started.map_or(0.0, |s| s.elapsed().as_secs_f64());
            let eta = elapsed / e.done as f64 * (e.total - e.done) as f64;
            if tty {
                let width = 30;
                let filled = width * e.done / e.total.max(1);
                eprint!(
                    "\r{:<18} [{}{}] {}/{}  {elapsed:.0} s, ETA {eta:.0} s      ",
                    e.name,
                    "#".repeat(filled),
                    "-".repeat(width - filled),
                    e.done,
                    e.total
                );
                if e.done == e.total {
                    eprintln!();
                }
            } else {
                let decile = 10 * e.done / e.total.max(1);
                if decile > e.last_decile || e.done == e.total {
                    e.last_decile = decile;
                    eprintln!(
                        "progress: {} {}/{} units, {elapsed:.0} s, ETA {eta:.0} s",
                        e.name, e.done, e.total
                    );
                }
            }
        });
    }
}

/// The relative cost of a unit, to start the long ones first (the order of the results does
/// not depend on it).
fn cost(unit: &Unit) -> u32 {
    match unit.experiment {
        "rollouts" => 1,
        "controller_checks" | "vector_fields" => 100,
        _ => 10_000,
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
    let mut pending: Vec<Unit> = mine
        .iter()
        .filter(|u| !(opts.resume && fragment_ok(out, u)))
        .cloned()
        .collect();
    let skipped = mine.len() - pending.len();
    // Longest first, so that the workers finish together (a stable sort keeps the order
    // within a kind).
    pending.sort_by_key(|u| std::cmp::Reverse(cost(u)));
    let progress = Progress::new(&pending);
    let log_start = Instant::now();
    let results = map_indexed(pending.len(), opts.jobs, |i| {
        let unit = &pending[i];
        progress.start(unit);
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
    if let Some(peak) = crate::io::peak_resident_bytes() {
        log.push_str(&format!(
            "peak resident memory {:.1} MB\n",
            peak as f64 / 1e6
        ));
    }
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
            other if Experiment::from_name(other).is_some() => {
                let e = Experiment::from_name(other).expect("checked");
                let outcomes: Vec<TrialOutcome> = mine
                    .iter()
                    .map(|u| read_fragment(out, u).ok_or_else(|| bad_fragment(u)))
                    .collect::<Result<_, _>>()?;
                let report = bimanual::report(e, &plan.bimanual(), outcomes);
                bimanual::write_experiment(&dir, &report).map_err(crate::Error::Input)?;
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

/// The README row of a dual-arm experiment, from its summary.csv and trials.csv.
fn bimanual_row(read: &dyn Fn(&str) -> String, e: Experiment) -> String {
    let summary = read(&format!("{}/summary.csv", e.name()));
    let Some(line) = summary.lines().nth(1) else {
        return String::new();
    };
    let f: Vec<&str> = line.split(',').collect();
    if f.len() < 8 {
        return String::new();
    }
    let num = |s: &str| s.parse::<f64>().unwrap_or(f64::NAN);
    let trials = read(&format!("{}/trials.csv", e.name()));
    let header: Vec<&str> = trials.lines().next().unwrap_or("").split(',').collect();
    let col = |name: &str| -> Vec<String> {
        let k = header.iter().position(|h| *h == name);
        trials
            .lines()
            .skip(1)
            .filter_map(|l| k.and_then(|k| l.split(',').nth(k)).map(str::to_owned))
            .collect()
    };
    let mut extra = String::new();
    if e == Experiment::CrateAsync {
        let failed = col("uncorrected_success")
            .iter()
            .filter(|v| *v == "false")
            .count();
        let gap = |name: &str| {
            col(name)
                .iter()
                .map(|v| num(v).abs())
                .fold(0.0f64, f64::max)
        };
        extra = format!(
            "; uncorrected execution failed in {failed} of {} trials; plates reach the crate \
             up to {:.2} s apart before the corrections, {:.3} s after",
            col("trial").len(),
            gap("reach_gap_before_s"),
            gap("reach_gap_after_s")
        );
    }
    if e == Experiment::Handover {
        let betas: Vec<f64> = col("drag_beta_min").iter().map(|v| num(v)).collect();
        let b = betas.iter().copied().fold(f64::INFINITY, f64::min);
        extra = format!("; stiffness fell to β = {b:.2} while dragged back");
    }
    format!(
        "| {} | {} of {} executions succeed, final error {:.4} ± {:.4} m, {:.1} correction rounds per trial{extra} | {} ± {} m |\n",
        e.name(),
        f[2],
        f[1],
        num(f[3]),
        num(f[4]),
        num(f[7]),
        f[5],
        f[6]
    )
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
    for e in Experiment::ALL {
        rows.push_str(&bimanual_row(&read, e));
    }
    let mut figures = String::new();
    for e in Experiment::ALL {
        figures.push_str(&format!(
            "\n## {} (paper {})\n\n![{}]({}/{}.png)\n",
            e.name(),
            match e {
                Experiment::CrateAsync => "§V-A, Fig. 7",
                Experiment::CrateSync => "§V-B, Fig. 8",
                Experiment::Handover => "§V-C, Fig. 9",
            },
            e.name(),
            e.name(),
            e.name()
        ));
    }
    let text = format!(
        "# Results\n\nGenerated by `simple reproduce` ({} sizes, seed {}); every folder holds its CSV, figures and `manifest.json` (exact parameters, seed, git revision, MuJoCo and crate versions). Timings are in `run.log`.\n\n| experiment | ours | paper |\n|---|---|---|\n| controller checks | {passed} of {total} checks pass | (bounds of §IV-C to §IV-E) |\n{rows}\n## GP vs GGP (paper Fig. 3)\n\n![GP vs GGP](vector_fields/gp_vs_ggp.png)\n\n## Time-belief fields (paper Fig. 5)\n\n![time belief](vector_fields/time_belief.png)\n\n## Rollouts (paper Fig. 6)\n\n![rollouts](rollouts/rollouts.png)\n{figures}",
        if plan.quick { "quick" } else { "the paper's" },
        plan.seed
    );
    crate::io::write_atomic(&out.join("README.md"), text.as_bytes())
        .map_err(|e| crate::Error::io(out, e))
}
