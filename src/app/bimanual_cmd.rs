//! The dual-arm study binaries (`crate_async`, `crate_sync`, `handover`): `simple run` for one
//! study, with the protocol's sizes also as flags.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser};

use super::run_cmd::{self, ConfigArgs, RunInputs};
use super::{validate, CliError};
use crate::experiment::bimanual::VideoConfig;
use crate::experiment::parallel::default_jobs;
use crate::experiment::Plan;

/// What every dual-arm binary writes (its long help).
const OUTPUTS: &str = "Protocol (paper §V): per trial, teaching by the simulated teacher from \
the trial's seed (teacher speed and tremor, object pose ± 1 cm), the uncorrected execution (the \
negative control), correction rounds only while an execution fails as the teacher judges it, \
then executions of the final policy. An execution succeeds when the object ends upright within \
protocol.success_radius_m of the task's target and nothing else failed; the paper's reference (where the final \
correction round left it) is reported beside it.\n\nWrites OUT/summary.csv (ours beside the \
paper's), trials.csv, executions.csv (final object positions and errors, m), per trial the \
recordings (trial_K/*.csv, each arm in its base frame) and one time series per execution \
(trial_K/execution_J.csv, world frame, units in the header), the figure (<name>.svg/.png) \
and manifest.json (the complete configuration, seed, versions; give it back as --config to \
rerun exactly). Trial 0's uncorrected execution, first correction round and execution 0 are \
kept for replay (trial_0/runs/<run>/: trajectory.csv, qpos.csv, scene.xml, manifest.json; \
`simple render` takes each) and shown in sequence in <name>.mp4 with a still \
<name>_video.png (the video section, or --video). Every parameter can be set with \
--config/--set (see --print-config). The folder is written as a whole: an interrupted run \
leaves the previous one in place. Exit code 2 for bad input.";

/// The command line of a dual-arm binary.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Output folder [default: results/STUDY].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Seed: trial k draws its teacher and object poses from (seed, k) (protocol.seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Trials, each with its own teaching and corrections (protocol.trials; paper: 5).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1000))]
    trials: Option<u64>,
    /// Executions of the final policy per trial (protocol.executions; paper: 5).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=1000))]
    executions: Option<u64>,
    /// Worker threads over trials (results do not depend on it).
    #[arg(long, default_value_t = default_jobs() as u64, value_parser = clap::value_parser!(u64).range(1..))]
    jobs: u64,
    /// Rate of the per-execution time series, Hz (protocol.log_rate_hz; the control loop
    /// runs at 1 kHz).
    #[arg(long, value_parser = validate::rate_hz)]
    log_rate: Option<f64>,
    /// The video of trial 0: full (640×360, 30 fps, as `simple reproduce`), quick (320×180,
    /// 15 fps, as `simple reproduce --quick`) or none (the video section's keys; without the
    /// flag, the configuration's, full by default).
    #[arg(long, value_parser = ["full", "quick", "none"])]
    video: Option<String>,
    /// --config, --set, --print-config.
    #[command(flatten)]
    config: ConfigArgs,
}

fn run(name: &str, args: Args) -> Result<String, CliError> {
    let study = run_cmd::find_study(name)?;
    let mut sugar = Vec::new();
    if let Some(v) = args.seed {
        sugar.push(format!("protocol.seed={v}"));
    }
    if let Some(v) = args.trials {
        sugar.push(format!("protocol.trials={v}"));
    }
    if let Some(v) = args.executions {
        sugar.push(format!("protocol.executions={v}"));
    }
    if let Some(v) = args.log_rate {
        sugar.push(format!("protocol.log_rate_hz={v:?}"));
    }
    if let Some(v) = &args.video {
        sugar.extend(VideoConfig::preset_keys(v).unwrap_or_default());
    }
    run_cmd::run(RunInputs {
        study,
        plan: Plan {
            quick: false,
            seed: 0,
            log_rate_hz: 50.0,
        },
        layers: args.config.layers(&sugar)?,
        out: args
            .out
            .unwrap_or_else(|| PathBuf::from("results").join(name)),
        jobs: args.jobs as usize,
        print_config: args.config.print_config,
    })
}

/// The `main` of the dual-arm binary of study `name`: `about` is its one-line description.
pub fn main(name: &'static str, about: &'static str) -> ExitCode {
    let command = Args::command()
        .name(name)
        .about(about)
        .long_about(format!("{about}\n\n{OUTPUTS}"));
    let matches = command.get_matches();
    let args = match Args::from_arg_matches(&matches) {
        Ok(a) => a,
        Err(err) => err.exit(),
    };
    super::exit(run(name, args))
}
