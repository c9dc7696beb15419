//! `controller_checks`: runs the safe-impedance controller checks (speed and force bounds,
//! teaching mode, stiffness regulation, dual-arm coupling, torque limits) in MuJoCo and writes
//! one CSV time series per check, `summary.csv` and `manifest.json`.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use simple_bimanual::app::run_cmd::ConfigArgs;
use simple_bimanual::app::{self, validate, CliError};
use simple_bimanual::experiment::controller_checks::{
    run_all, write_runs, CheckParams, ControllerChecks,
};
use simple_bimanual::experiment::plot::check_figure_font;
use simple_bimanual::experiment::{Plan, Study};

/// Checks of the safe Cartesian impedance controller (paper §IV-C to §IV-E) in the dual-Panda
/// scene. summary.csv has one row per check (name, measured, bound, unit, pass); the process
/// exits 1 if any check fails, 2 on bad arguments.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Output folder (created if missing).
    #[arg(long, default_value = "results/controller_checks")]
    out: PathBuf,
    /// Rate of the time-series CSVs, Hz (log_rate_hz; the controller itself runs at 1 kHz).
    #[arg(long, value_parser = validate::rate_hz)]
    log_rate: Option<f64>,
    /// Accepted for uniformity with the other experiments: the checks use no randomness.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// --config, --set, --print-config.
    #[command(flatten)]
    config: ConfigArgs,
}

/// Some checks failed (exit code 1, after the table is printed).
#[derive(Debug, thiserror::Error)]
#[error("{failed} of {total} checks failed")]
struct ChecksFailed {
    failed: usize,
    total: usize,
}

fn run(args: Args) -> Result<String, CliError> {
    let sugar: Vec<String> = args
        .log_rate
        .map(|v| format!("log_rate_hz={v:?}"))
        .into_iter()
        .collect();
    let plan = Plan {
        quick: false,
        seed: args.seed,
        log_rate_hz: 50.0,
    };
    let params: CheckParams = args
        .config
        .layers(&sugar)?
        .resolve(&ControllerChecks.config(&plan))?;
    if args.config.print_config {
        return Ok(simple_bimanual::io::layered::to_toml(&params));
    }
    check_figure_font().map_err(CliError::failure)?;
    let runs = run_all(&params).map_err(CliError::failure)?;
    std::fs::create_dir_all(&args.out).map_err(CliError::bad_input)?;
    let rows = write_runs(&args.out, &params, &runs).map_err(CliError::bad_input)?;
    for r in &rows {
        println!(
            "{:<6} {:<40} {:>14.6} (bound {:.6} {})",
            if r.pass { "pass" } else { "FAIL" },
            r.name,
            r.measured,
            r.bound,
            r.unit
        );
    }
    let failed = rows.iter().filter(|r| !r.pass).count();
    if failed > 0 {
        return Err(CliError::failure(ChecksFailed {
            failed,
            total: rows.len(),
        }));
    }
    Ok(String::new())
}

fn main() -> ExitCode {
    app::exit(run(Args::parse()))
}
