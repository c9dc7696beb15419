//! The dual-arm study binaries (`crate_async`, `crate_sync`, `handover`): one shared command
//! line over any dual-arm [`Study`].

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser};

use super::{validate, CliError};
use crate::experiment::bimanual::{RunSize, TrialConfig, TrialOutcome, VideoSpec};
use crate::experiment::engine;
use crate::experiment::parallel::default_jobs;
use crate::experiment::Study;

/// What every dual-arm binary writes (its long help).
const OUTPUTS: &str = "Protocol (paper §V): per trial, teaching and correction rounds by the \
simulated teacher from the trial's seed (teacher speed and tremor, object pose ± 1 cm), then \
executions of the final policy. An execution succeeds when the object ends within 5 cm of \
where the final correction round left it.\n\nWrites OUT/summary.csv (ours beside the \
paper's), trials.csv, executions.csv (final object positions and errors, m), per trial the \
recordings (trial_K/*.csv, each arm in its base frame) and one time series per execution \
(trial_K/execution_J.csv, world frame, units in the header), the figure (<name>.svg/.png) \
and manifest.json (exact parameters, seed, versions). The folder is written as a whole: an \
interrupted run leaves the previous one in place. Trial 0's runs are kept for replay \
(trial_0/runs/<run>/: trajectory.csv, qpos.csv, manifest.json; `simple render` takes each) \
and shown in sequence in <name>.mp4 with a still <name>_video.png (--video). Exit code 2 \
for bad input.";

/// The command line of a dual-arm binary.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Output folder [default: results/<study>].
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
    #[arg(long, default_value_t = 50.0, value_parser = validate::rate_hz)]
    log_rate: f64,
    /// The video of trial 0: full (640×360, 30 fps, as `simple reproduce`), quick (320×180,
    /// 15 fps, as `simple reproduce --quick`) or none.
    #[arg(long, default_value = "full", value_parser = ["full", "quick", "none"])]
    video: String,
}

fn run<S, P>(study: &S, args: Args) -> Result<String, CliError>
where
    S: Study<Config = TrialConfig<P>, Fragment = TrialOutcome>,
    P: Default,
{
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("results").join(study.name()));
    super::check_writable(&super::parent_of(&out))?;
    crate::experiment::plot::check_figure_font().map_err(CliError::failure)?;
    let config = TrialConfig {
        size: RunSize {
            trials: args.trials as usize,
            executions: args.executions as usize,
            seed: args.seed,
            log_rate_hz: args.log_rate,
        },
        video: match args.video.as_str() {
            "quick" => Some(VideoSpec::QUICK),
            "none" => None,
            _ => Some(VideoSpec::FULL),
        },
        ..TrialConfig::of_plan(&crate::experiment::Plan {
            quick: false,
            seed: args.seed,
            log_rate_hz: args.log_rate,
        })
    };
    let done = std::sync::atomic::AtomicUsize::new(0);
    let start = std::time::Instant::now();
    let total = config.size.trials;
    let name = study.name();
    let summary = engine::run_whole(study, &config, args.jobs as usize, &out, &|k| {
        let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        let secs = start.elapsed().as_secs_f64();
        eprintln!(
            "{name}: trial {k} done ({n}/{total}), {secs:.0} s, ETA {:.0} s",
            secs / n as f64 * (total - n) as f64
        );
    })?;
    if let Some(peak) = crate::io::peak_resident_bytes() {
        eprintln!(
            "{name}: {:.1} s with {} jobs, peak resident memory {:.1} MB",
            start.elapsed().as_secs_f64(),
            args.jobs,
            peak as f64 / 1e6
        );
    }
    let mut text = String::new();
    for r in &summary.rows {
        text.push_str(&format!("{}: {} (paper {})\n", r.what, r.ours, r.paper));
    }
    text.push_str(&format!("written to {}\n", out.display()));
    Ok(text)
}

/// The `main` of a dual-arm binary: `about` is its one-line description.
pub fn main<S, P>(study: &S, about: &'static str) -> ExitCode
where
    S: Study<Config = TrialConfig<P>, Fragment = TrialOutcome>,
    P: Default,
{
    let command = Args::command()
        .name(study.name())
        .about(about)
        .long_about(format!("{about}\n\n{OUTPUTS}"));
    let matches = command.get_matches();
    let args = match Args::from_arg_matches(&matches) {
        Ok(a) => a,
        Err(err) => err.exit(),
    };
    super::exit(run(study, args))
}
