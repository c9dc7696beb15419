//! `controller_checks`: runs the safe-impedance controller checks (speed and force bounds,
//! teaching mode, stiffness regulation, dual-arm coupling, torque limits) in MuJoCo and writes
//! one CSV time series per check, `summary.csv` and `manifest.json`.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use simple_bimanual::experiment::controller_checks::{write_all, CheckParams};

/// Checks of the safe Cartesian impedance controller (paper §IV-C to §IV-E) in the dual-Panda
/// scene. summary.csv has one row per check (name, measured, bound, unit, pass); the process
/// exits 1 if any check fails, 2 on bad arguments.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Output folder (created if missing).
    #[arg(long, default_value = "results/controller_checks")]
    out: PathBuf,
    /// Rate of the time-series CSVs, Hz (the controller itself runs at 1 kHz).
    #[arg(long, default_value_t = 100.0, value_parser = positive)]
    log_rate: f64,
    /// Accepted for uniformity with the other experiments: the checks use no randomness.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a positive number")),
    }
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Err(e) = simple_bimanual::experiment::plot::check_figure_font() {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let _ = args.seed;
    let params = CheckParams {
        log_rate_hz: args.log_rate,
        ..CheckParams::default()
    };
    match write_all(&args.out, &params) {
        Ok(rows) => {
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
            if rows.iter().all(|r| r.pass) {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(match e {
                simple_bimanual::Error::Io { .. } | simple_bimanual::Error::Input(_) => 2,
                _ => 1,
            })
        }
    }
}
