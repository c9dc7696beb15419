//! `simple run STUDY` and the study binaries: one study, configured from its defaults (the
//! paper's, or `--quick` sizes), files (`--config`, TOML or an earlier run's manifest.json)
//! and `--set key.path=VALUE` overrides (later wins), run in this process and written into one
//! folder as a whole.

use std::path::PathBuf;

use super::CliError;
use crate::experiment::engine;
use crate::experiment::{registry, DynStudy, Plan};
use crate::io::layered::{ConfigError, Layers};

/// The configuration flags every study command takes.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ConfigArgs {
    /// A configuration file: TOML with the study's sections (see --print-config), or the
    /// manifest.json of an earlier run, which reruns it exactly. Repeatable; later wins.
    #[arg(long = "config", value_name = "FILE")]
    pub configs: Vec<PathBuf>,
    /// Sets one key: KEY.PATH=VALUE, the value in TOML syntax (a bare word for a text key),
    /// e.g. --set controller.stiffness_linear_n_per_m=400. Repeatable; applied after the
    /// files, later wins.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Print the resolved configuration as TOML and exit (nothing is run).
    #[arg(long)]
    pub print_config: bool,
}

impl From<ConfigError> for CliError {
    /// Every configuration problem is the user's: exit code 2.
    fn from(e: ConfigError) -> CliError {
        CliError::bad_input(e)
    }
}

impl ConfigArgs {
    /// The layers: the files, then `extra` (flags that stand for keys), then the `--set`s.
    pub fn layers(&self, extra: &[String]) -> Result<Layers, CliError> {
        let mut layers = Layers::new();
        for f in &self.configs {
            layers.file(f)?;
        }
        for s in extra.iter().chain(&self.sets) {
            layers.set(s)?;
        }
        Ok(layers)
    }
}

/// A study run, validated.
pub struct RunInputs {
    /// The study.
    pub study: &'static dyn DynStudy,
    /// Its preset (the paper's sizes or quick ones) before the layers.
    pub plan: Plan,
    /// Files and overrides.
    pub layers: Layers,
    /// The output folder.
    pub out: PathBuf,
    /// Worker threads (results do not depend on it).
    pub jobs: usize,
    /// Print the configuration instead of running.
    pub print_config: bool,
}

/// The study named `name`, or a bad-input error listing the studies.
pub fn find_study(name: &str) -> Result<&'static dyn DynStudy, CliError> {
    registry::find(name).ok_or_else(|| {
        CliError::bad_input(UnknownStudy {
            name: name.to_owned(),
            known: registry::names().join(", "),
        })
    })
}

/// A study name that is not in the registry.
#[derive(Debug, thiserror::Error)]
#[error("unknown study {name:?}: expected one of {known}")]
pub struct UnknownStudy {
    /// The name given.
    pub name: String,
    /// The studies there are.
    pub known: String,
}

/// `simple run STUDY`: the resolved configuration, or the study run into `out`.
pub fn run(inputs: RunInputs) -> Result<String, CliError> {
    if inputs.print_config {
        return Ok(inputs.study.config_toml(&inputs.plan, &inputs.layers)?);
    }
    // The configuration is checked before anything is created.
    let bound = inputs.study.bind_with(&inputs.plan, &inputs.layers)?;
    super::check_writable(&super::parent_of(&inputs.out))?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    let name = bound.name();
    let total = bound.units().len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let start = std::time::Instant::now();
    let summary = engine::run_bound(bound.as_ref(), inputs.jobs, &inputs.out, &|_| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let secs = start.elapsed().as_secs_f64();
        if total >= 10 && !n.is_multiple_of((total / 10).max(1)) && n != total {
            return;
        }
        eprintln!(
            "{name}: {n}/{total} units, {secs:.0} s, ETA {:.0} s",
            secs / n as f64 * (total - n) as f64
        );
    })?;
    let mut text = String::new();
    for r in &summary.rows {
        text.push_str(&format!("{}: {} (paper: {})\n", r.what, r.ours, r.paper));
    }
    text.push_str(&format!("written to {}\n", inputs.out.display()));
    Ok(text)
}

/// Over a bound: some run of the checked folders broke a safety bound.
#[derive(Debug, thiserror::Error)]
#[error("{report}{} runs over a safety bound", count)]
pub struct OverBound {
    /// The check's report.
    pub report: String,
    /// How many rows.
    pub count: usize,
}

/// How many clamp warnings `check-safety` lists (the rest are counted).
const WARNINGS_SHOWN: usize = 10;

/// `simple check-safety`.
pub fn check_safety(dirs: &[std::path::PathBuf]) -> Result<String, CliError> {
    use crate::experiment::safety;
    let c = safety::check(dirs).map_err(CliError::bad_input)?;
    let mut report = format!(
        "checked {} runs × arms in {} safety.csv files\n",
        c.rows,
        c.files.len()
    );
    for (name, w) in safety::CHECKS.iter().zip(&c.worst) {
        match w {
            Some(w) => report.push_str(&format!(
                "  {name}: worst {:.4} {} = {:.4} of its bound {:.4} {}, at {}\n",
                w.value,
                w.unit,
                w.ratio(),
                w.bound,
                w.unit,
                w.at
            )),
            None => report.push_str(&format!("  {name}: no run measures it\n")),
        }
    }
    if let Some(t) = &c.total_force {
        let share = if t.value > 0.0 {
            c.total_damping_n / t.value
        } else {
            0.0
        };
        report.push_str(&format!(
            "  reported, not bounded: total force |KΔx − Dẋ| up to {:.2} N ({:.2} N of it \
             damping, a share of {:.2}), at {}\n",
            t.value, c.total_damping_n, share, t.at
        ));
    }
    if let Some(d) = &c.torque_demand {
        report.push_str(&format!(
            "  reported: joint-torque demand before the clamp up to {:.4} τ_max, at {}\n",
            d.value, d.at
        ));
    }
    if !c.warnings.is_empty() {
        let sum = |f: fn(&safety::ClampWarning) -> u64| c.warnings.iter().map(f).sum::<u64>();
        let runs =
            |f: fn(&safety::ClampWarning) -> u64| c.warnings.iter().filter(|w| f(w) > 0).count();
        report.push_str(&format!(
            "  warning: the law demanded more than the Panda gives in {} runs: the torque clamp \
             acted in {} runs ({} cycles), the rate limiter in {} runs ({} cycles); the most \
             clamped:\n",
            c.warnings.len(),
            runs(|w| w.torque_cycles),
            sum(|w| w.torque_cycles),
            runs(|w| w.rate_cycles),
            sum(|w| w.rate_cycles),
        ));
        let mut worst: Vec<_> = c.warnings.iter().collect();
        worst.sort_by_key(|w| std::cmp::Reverse(w.torque_cycles + w.rate_cycles));
        for w in worst.iter().take(WARNINGS_SHOWN) {
            report.push_str(&format!(
                "    {}: clamp {} cycles (demand up to {:.3} τ_max), rate limiter {} cycles \
                 (demand up to {:.3} Nm/ms)\n",
                w.at, w.torque_cycles, w.demand_ratio, w.rate_cycles, w.demand_rate_nm_per_ms
            ));
        }
        if worst.len() > WARNINGS_SHOWN {
            report.push_str(&format!(
                "    … and {} more (every run's counts are in its safety.csv)\n",
                worst.len() - WARNINGS_SHOWN
            ));
        }
    }
    if c.violations.is_empty() {
        report.push_str("every run within every bound\n");
        return Ok(report);
    }
    for v in &c.violations {
        report.push_str(&format!("  over: {v}\n"));
    }
    Err(CliError::failure(OverBound {
        report,
        count: c.violations.len(),
    }))
}
