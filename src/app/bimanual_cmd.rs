//! The dual-arm experiment binaries (`crate_async`, `crate_sync`, `handover`): one shared
//! command line.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser};

use super::CliError;
use crate::experiment::bimanual::{self, Experiment, RunSize, Scenes};
use crate::experiment::parallel::default_jobs;

/// What every experiment binary writes (its long help).
const OUTPUTS: &str = "Protocol (paper §V): per trial, teaching and correction rounds by the \
simulated teacher from the trial's seed (teacher speed and tremor, object pose ± 1 cm), then \
executions of the final policy. An execution succeeds when the object ends within 5 cm of \
where the final correction round left it.\n\nWrites OUT/summary.csv (ours beside the \
paper's), trials.csv, executions.csv (final object positions and errors, m), per trial the \
recordings (trial_K/*.csv, each arm in its base frame) and one time series per execution \
(trial_K/execution_J.csv, world frame, units in the header), the figure (<name>.svg/.png) \
and manifest.json (exact parameters, seed, versions). The folder is written as a whole: an \
interrupted run leaves the previous one in place. Exit code 2 for bad input.";

/// The command line of an experiment binary.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Output folder [default: results/<experiment>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seed: trial k draws its teacher and object poses from (seed, k).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Trials, each with its own teaching and corrections (paper: 5).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    trials: u64,
    /// Executions of the final policy per trial (paper: 5).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=1000))]
    executions: u64,
    /// Worker threads over trials (results do not depend on it).
    #[arg(long, default_value_t = default_jobs() as u64, value_parser = clap::value_parser!(u64).range(1..))]
    jobs: u64,
    /// Rate of the per-execution time series, Hz (the control loop runs at 1 kHz).
    #[arg(long, default_value_t = 50.0, value_parser = log_rate)]
    log_rate: f64,
}

fn log_rate(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 && v <= 1000.0 => Ok(v),
        _ => Err(format!("{s:?}: expected a rate in (0, 1000] Hz")),
    }
}

fn about(e: Experiment) -> &'static str {
    match e {
        Experiment::CrateAsync => {
            "Asynchronous crate picking (paper §V-A, Fig. 7): right arm alone (slower), left arm \
             alone, the failing uncorrected execution, synchronisation and pressing rounds, \
             then executions."
        }
        Experiment::CrateSync => {
            "Synchronous crate picking (paper §V-B, Fig. 8): one bimanual demonstration, \
             coupled execution, then reshaping the start of the motion for a higher crate."
        }
        Experiment::Handover => {
            "Object hand-over (paper §V-C, Fig. 9): each arm demonstrated alone with the \
             gripper, the left arm held until the right has placed the box, and repetitions \
             by dragging the arms back to the start."
        }
    }
}

/// The folder that holds `out` (the output folder is staged beside it).
fn parent_of(out: &Path) -> &Path {
    out.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Writes the report into a fresh sibling folder, then swaps it in for `out`.
fn write_whole(out: &Path, report: &bimanual::ExperimentReport) -> Result<(), CliError> {
    let parent = parent_of(out);
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let staging = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&staging);
    bimanual::write_experiment(&staging, report).map_err(|e| {
        let _ = std::fs::remove_dir_all(&staging);
        CliError::bad_input(format!("cannot write {}: {e}", out.display()))
    })?;
    let had_old = out.exists();
    if had_old {
        std::fs::rename(out, &old)
            .map_err(|e| CliError::bad_input(format!("cannot replace {}: {e}", out.display())))?;
    }
    std::fs::rename(&staging, out)
        .map_err(|e| CliError::bad_input(format!("cannot write {}: {e}", out.display())))?;
    if had_old {
        let _ = std::fs::remove_dir_all(&old);
    }
    Ok(())
}

fn run(e: Experiment, args: Args) -> Result<String, CliError> {
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(e.name()));
    super::check_writable(parent_of(&out))?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    let size = RunSize {
        trials: args.trials as usize,
        executions: args.executions as usize,
        seed: args.seed,
        log_rate_hz: args.log_rate,
    };
    let scenes = Scenes::build().map_err(|e| CliError::failure(e.to_string()))?;
    let done = std::sync::atomic::AtomicUsize::new(0);
    let start = std::time::Instant::now();
    let total = size.trials;
    let report = bimanual::run(e, &scenes, &size, args.jobs as usize, &|k| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let secs = start.elapsed().as_secs_f64();
        eprintln!(
            "{}: trial {k} done ({n}/{total}), {secs:.0} s, ETA {:.0} s",
            e.name(),
            secs / n as f64 * (total - n) as f64
        );
    })
    .map_err(|err| CliError::failure(format!("{} (seed {}): {err}", e.name(), size.seed)))?;
    write_whole(&out, &report)?;
    if let Some(peak) = crate::io::peak_resident_bytes() {
        eprintln!(
            "{}: {:.1} s with {} jobs, peak resident memory {:.1} MB",
            e.name(),
            start.elapsed().as_secs_f64(),
            args.jobs,
            peak as f64 / 1e6
        );
    }
    let (n, ok, m, s, rounds) = report.headline();
    let (pm, ps) = e.paper();
    Ok(format!(
        "{}: {ok}/{n} executions succeeded; final error {m:.4} ± {s:.4} m (paper {pm} ± {ps} m); \
         {rounds:.1} correction rounds per trial; written to {}",
        e.name(),
        out.display()
    ))
}

/// The `main` of an experiment binary.
pub fn main(e: Experiment) -> ExitCode {
    let command = Args::command()
        .name(e.name())
        .about(about(e))
        .long_about(format!("{}\n\n{OUTPUTS}", about(e)));
    let matches = command.get_matches();
    let args = match Args::from_arg_matches(&matches) {
        Ok(a) => a,
        Err(err) => err.exit(),
    };
    match run(e, args) {
        Ok(msg) => {
            println!("{msg}");
            ExitCode::SUCCESS
        }
        Err(err) => {
            eprintln!("error: {err}");
            ExitCode::from(err.code)
        }
    }
}
