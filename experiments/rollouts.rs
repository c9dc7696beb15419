//! `rollouts`: the paper's rollout ablation (Fig. 6) — rollouts of the GGP policy with the
//! attractor perturbed by Gaussian noise, with and without the time belief.
#![forbid(unsafe_code)]

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use simple_bimanual::experiment::parallel::default_jobs;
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
    #[arg(long, default_value_t = 0.01, value_parser = non_negative)]
    noise: f64,
    /// Spatial length scale λ_x of the GGP kernel.
    #[arg(long, default_value_t = 0.05, value_parser = positive)]
    lambda_pose: f64,
    /// Time length scale λ_t of the GGP kernel, s.
    #[arg(long, default_value_t = 0.05, value_parser = positive)]
    lambda_time: f64,
    /// Kernel: neg-exp (the paper's) or sq-exp.
    #[arg(long, default_value = "neg-exp")]
    kernel: Kernel,
    /// Worker threads (results do not depend on it).
    #[arg(long, default_value_t = default_jobs() as u64, value_parser = clap::value_parser!(u64).range(1..))]
    jobs: u64,
}

fn positive(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a positive number")),
    }
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a non-negative number")),
    }
}

fn main() -> ExitCode {
    let args = Args::parse();
    if let Err(e) = simple_bimanual::experiment::plot::check_figure_font() {
        eprintln!("error: {e}");
        return ExitCode::from(1);
    }
    let (demo, name) = match letters::demo_or_builtin_b(args.demo.as_deref()) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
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
    match write_all(
        &args.out,
        &demo,
        &name,
        &params,
        &Variant::ALL,
        args.jobs as usize,
    ) {
        Ok(results) => {
            for r in &results {
                let s = r.summary();
                println!(
                    "{:<10} converged {:>6.1} %  final error mean {:.4} max {:.4}  path rmse {:.4}",
                    r.variant.name(),
                    100.0 * s.converged_fraction,
                    s.final_err_mean,
                    s.final_err_max,
                    s.path_rmse
                );
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(match e {
                simple_bimanual::Error::Mujoco(_) => 1,
                _ => 2,
            })
        }
    }
}
