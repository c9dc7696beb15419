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
        if total >= 10 && n % (total / 10).max(1) != 0 && n != total {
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

/// `simple check-safety`.
pub fn check_safety(dirs: &[std::path::PathBuf]) -> Result<String, CliError> {
    use crate::experiment::safety;
    let c = safety::check(dirs).map_err(CliError::bad_input)?;
    let line = |what: &str, w: &Option<safety::Worst>, unit: &str| match w {
        Some(w) => format!(
            "  {what}: worst {:.4}{unit} (bound {}{unit}) at {}\n",
            w.value, w.bound, w.at
        ),
        None => String::new(),
    };
    let mut report = format!(
        "checked {} runs × arms in {} safety.csv files\n",
        c.rows,
        c.files.len()
    );
    report.push_str(&line("|τ|/τ_max", &c.torque_ratio, ""));
    report.push_str(&line("torque rate", &c.torque_rate, " Nm/ms"));
    report.push_str(&line("end-effector speed / v_max", &c.speed, ""));
    report.push_str(&line("policy force / F_max", &c.force, ""));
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
