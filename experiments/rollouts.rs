//! `rollouts`: the paper's rollout ablation (Fig. 6) — rollouts of the GGP policy with the
//! attractor perturbed by Gaussian noise, with and without the time belief.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use simple_bimanual::app::run_cmd::{self, ConfigArgs, RunInputs};
use simple_bimanual::app::{self, validate, CliError};
use simple_bimanual::experiment::parallel::default_jobs;
use simple_bimanual::experiment::plot::check_figure_font;
use simple_bimanual::experiment::rollouts::{write_all, RolloutParams, Rollouts};
use simple_bimanual::experiment::{Plan, Study};
use simple_bimanual::policy::{letters, Kernel};

/// Rollouts of a GGP from the demonstration's start (paper §III-E, Fig. 6). Writes
/// summary.csv (variant, rollouts, steps, final_err_mean, final_err_max, path_rmse,
/// converged_fraction), steps.csv (per-step mean and std), rollouts.csv (per rollout),
/// demo.csv, manifest.json and rollouts.svg/.png. Lengths are in the demonstration's unit.
/// Every parameter (also a hold or push of the point: perturbation.kind) can be set with
/// --config/--set; see --print-config.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Output folder (written as a whole).
    #[arg(long, default_value = "results/rollouts")]
    out: PathBuf,
    /// Seed of the noise; rollout r of each variant draws from its own stream (seed).
    #[arg(long)]
    seed: Option<u64>,
    /// A 2-D demonstration CSV with columns t,x,y (default: the built-in letter B).
    #[arg(long)]
    demo: Option<PathBuf>,
    /// Number of rollouts per variant (rollouts).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    rollouts: Option<u64>,
    /// Steps per rollout (steps).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    steps: Option<u64>,
    /// Std of the attractor noise, in the demonstration's unit (noise_std).
    #[arg(long, value_parser = validate::non_negative)]
    noise: Option<f64>,
    /// Spatial length scale λ_x of the GGP kernel (policy.lambda_pose).
    #[arg(long, value_parser = validate::positive)]
    lambda_pose: Option<f64>,
    /// Time length scale λ_t of the GGP kernel, s (policy.lambda_time_s).
    #[arg(long, value_parser = validate::positive)]
    lambda_time: Option<f64>,
    /// Kernel: neg-exp (the paper's) or sq-exp (policy.kernel).
    #[arg(long)]
    kernel: Option<Kernel>,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = default_jobs() as u64, value_parser = clap::value_parser!(u64).range(1..))]
    jobs: u64,
    /// --config, --set, --print-config.
    #[command(flatten)]
    config: ConfigArgs,
}

/// The flags that stand for configuration keys, as `--set`s.
fn sugar(args: &Args) -> Vec<String> {
    let mut out = Vec::new();
    let mut push = |key: &str, value: Option<String>| {
        if let Some(v) = value {
            out.push(format!("{key}={v}"));
        }
    };
    push("seed", args.seed.map(|v| v.to_string()));
    push("rollouts", args.rollouts.map(|v| v.to_string()));
    push("steps", args.steps.map(|v| v.to_string()));
    push("noise_std", args.noise.map(|v| format!("{v:?}")));
    push(
        "policy.lambda_pose",
        args.lambda_pose.map(|v| format!("{v:?}")),
    );
    push(
        "policy.lambda_time_s",
        args.lambda_time.map(|v| format!("{v:?}")),
    );
    push(
        "policy.kernel",
        args.kernel.map(|k| {
            match k {
                Kernel::NegExp => "\"neg-exp\"",
                Kernel::SqExp => "\"sq-exp\"",
            }
            .to_owned()
        }),
    );
    out
}

fn run(args: Args) -> Result<String, CliError> {
    let layers = args.config.layers(&sugar(&args))?;
    let plan = Plan {
        quick: false,
        seed: 0,
        log_rate_hz: 50.0,
    };
    let Some(path) = args.demo.as_deref() else {
        return run_cmd::run(RunInputs {
            study: run_cmd::find_study("rollouts")?,
            plan,
            layers,
            out: args.out,
            jobs: args.jobs as usize,
            print_config: args.config.print_config,
        });
    };
    // Another demonstration than the built-in B: the same configuration, rolled out on it.
    let params: RolloutParams = layers.resolve(&Rollouts.config(&plan))?;
    if args.config.print_config {
        return Ok(simple_bimanual::io::layered::to_toml(&params));
    }
    check_figure_font().map_err(CliError::failure)?;
    let (demo, name) = letters::demo_or_builtin_b(Some(path))?;
    let variants = params.variants.clone();
    let results = write_all(
        &args.out,
        &demo,
        &name,
        &params,
        &variants,
        args.jobs as usize,
    )
    .map_err(CliError::failure)?;
    let mut text = String::new();
    for r in &results {
        let s = r.summary();
        text.push_str(&format!(
            "{:<10} converged {:>6.1} %  final error mean {:.4} max {:.4}  path rmse {:.4}\n",
            r.variant.name(),
            100.0 * s.converged_fraction,
            s.final_err_mean,
            s.final_err_max,
            s.path_rmse
        ));
    }
    Ok(text)
}

fn main() -> ExitCode {
    app::exit(run(Args::parse()))
}
