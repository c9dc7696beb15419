//! `rollouts`: the paper's rollout ablation (Fig. 6) — rollouts of the GGP policy with the
//! attractor perturbed by Gaussian noise, with and without the time belief.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use simple_bimanual::app::{self, validate, CliError};
use simple_bimanual::experiment::parallel::default_jobs;
use simple_bimanual::experiment::plot::check_figure_font;
use simple_bimanual::experiment::rollouts::{write_all, RolloutParams, Variant};
use simple_bimanual::policy::{letters, Kernel};

/// Rollouts of a GGP from the demonstration's start (paper §III-E, Fig. 6). Writes
/// summary.csv (variant, rollouts, steps, final_err_mean, final_err_max, path_rmse,
/// converged_fraction), steps.csv (per-step mean and std), rollouts.csv (per rollout),
/// demo.csv, manifest.json and rollouts.svg/.png. Lengths are in the demonstration's unit.
#[derive(Parser, Debug)]
#[command(version)]
struct Args {
    /// Output folder (created if missing).
    #[arg(long, default_value = "results/rollouts")]
    out: PathBuf,
    /// Seed of the noise; rollout r of each variant draws from its own stream.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// A 2-D demonstration CSV with columns t,x,y (default: the built-in letter B).
    #[arg(long)]
    demo: Option<PathBuf>,
    /// Number of rollouts per variant.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..))]
    rollouts: u64,
    /// Steps per rollout.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..))]
    steps: u64,
    /// Std of the attractor noise, in the demonstration's unit.
    #[arg(long, default_value_t = 0.01, value_parser = validate::non_negative)]
    noise: f64,
    /// Spatial length scale λ_x of the GGP kernel.
    #[arg(long, default_value_t = 0.05, value_parser = validate::positive)]
    lambda_pose: f64,
    /// Time length scale λ_t of the GGP kernel, s.
    #[arg(long, default_value_t = 0.05, value_parser = validate::positive)]
    lambda_time: f64,
    /// Kernel: neg-exp (the paper's) or sq-exp.
    #[arg(long, default_value = "neg-exp")]
    kernel: Kernel,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = default_jobs() as u64, value_parser = clap::value_parser!(u64).range(1..))]
    jobs: u64,
}

fn run(args: Args) -> Result<String, CliError> {
    check_figure_font().map_err(CliError::failure)?;
    let (demo, name) = letters::demo_or_builtin_b(args.demo.as_deref())?;
    let mut params = RolloutParams {
        rollouts: args.rollouts as usize,
        steps: args.steps as usize,
        noise_std: args.noise,
        seed: args.seed,
        ..RolloutParams::default()
    };
    params.ggp.lambda_pose = args.lambda_pose;
    params.ggp.lambda_time = args.lambda_time;
    params.ggp.kernel_pose = args.kernel;
    params.ggp.kernel_time = args.kernel;
    let results = write_all(
        &args.out,
        &demo,
        &name,
        &params,
        &Variant::ALL,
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
