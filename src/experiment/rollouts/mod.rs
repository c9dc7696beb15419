//! The paper's rollout ablation (§III-E, Fig. 6): rollouts of the GGP policy from the
//! demonstration's start, with the attractor perturbed by Gaussian noise to stand in for the
//! tracking error of the impedance controller, with and without the time belief.
//!
//! One step: query the GGP at (x, t_b); the goal is the selected node's label; t_b ← the
//! goal's time; the attractor is x + sat(goal − x, max_step); x ← attractor + N(0, noise²I).

mod figure;
mod study;
mod tables;

pub use figure::figure;
pub use study::Rollouts;
pub use tables::{
    rollout_rows, step_rows, summary_rows, write_all, write_results, RolloutManifest, RolloutRow,
    StepRow, SummaryRow,
};

use super::parallel::map_indexed;
use crate::policy::{Demonstration, Ggp, GgpError, GgpParams, StateKind};
use crate::rng::Rng;

/// The policies compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Variant {
    /// Pose + time belief (SIMPLe).
    PoseTime,
    /// Pose only.
    PoseOnly,
    /// Time only (feed-forward).
    TimeOnly,
}

impl Variant {
    /// Every variant, in the order of the tables and the figure.
    pub const ALL: [Variant; 3] = [Variant::PoseTime, Variant::PoseOnly, Variant::TimeOnly];

    /// The name in file names, CSV rows and random stream labels.
    pub fn name(self) -> &'static str {
        match self {
            Variant::PoseTime => "pose_time",
            Variant::PoseOnly => "pose_only",
            Variant::TimeOnly => "time_only",
        }
    }

    /// The GGP state this variant uses.
    pub fn state(self) -> StateKind {
        match self {
            Variant::PoseTime => StateKind::PoseTime,
            Variant::PoseOnly => StateKind::Pose,
            Variant::TimeOnly => StateKind::Time,
        }
    }
}

/// Parameters of the ablation (defaults: the paper's 200 × 200, noise std 0.01).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RolloutParams {
    /// Kernel and length scales; the state is set per variant.
    pub ggp: GgpParams,
    /// Rollouts per variant: 200 (paper §III-E).
    pub rollouts: usize,
    /// Steps per rollout: 200 (paper §III-E).
    pub steps: usize,
    /// Std of the noise added to the attractor, demonstration units.
    pub noise_std: f64,
    /// Saturation of the attractor distance, demonstration units (the authors' clip, 0.1).
    pub max_step: f64,
    /// "Converged": ending within this fraction of the demonstration's extent from its end.
    pub converged_fraction_of_extent: f64,
    /// Root of every rollout's random stream.
    pub seed: u64,
}

impl Default for RolloutParams {
    fn default() -> RolloutParams {
        RolloutParams {
            ggp: GgpParams::default(),
            rollouts: 200,
            steps: 200,
            noise_std: 0.01,
            max_step: 0.1,
            converged_fraction_of_extent: 0.05,
            seed: 0,
        }
    }
}

/// All rollouts of one variant.
#[derive(Debug, Clone)]
pub struct VariantResult {
    /// Which policy.
    pub variant: Variant,
    /// rollouts × (steps + 1) positions, the start included.
    pub paths: Vec<Vec<[f64; 2]>>,
    /// Distance from each rollout's last position to the demonstration's end.
    pub final_err: Vec<f64>,
    /// RMS over each rollout's positions of the distance to the nearest demonstration sample.
    pub path_err: Vec<f64>,
    /// Whether each rollout ended within the convergence tolerance.
    pub converged: Vec<bool>,
}

/// One rollout. Allocates only its own path.
pub fn rollout(
    ggp: &Ggp<2>,
    demo: &Demonstration<2>,
    params: &RolloutParams,
    rng: &mut Rng,
) -> Vec<[f64; 2]> {
    let mut x = demo.positions[0];
    let mut t_b = demo.times[0];
    let mut path = Vec::with_capacity(params.steps + 1);
    path.push(x);
    for _ in 0..params.steps {
        let sel = ggp.step(&x, &mut t_b);
        let goal = ggp.label_point(&sel);
        let d = [goal[0] - x[0], goal[1] - x[1]];
        let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let s = if n > params.max_step {
            params.max_step / n
        } else {
            1.0
        };
        x = [
            x[0] + s * d[0] + params.noise_std * rng.normal(),
            x[1] + s * d[1] + params.noise_std * rng.normal(),
        ];
        path.push(x);
    }
    path
}

/// Builds the variant's GGP over the demonstration.
pub fn variant_ggp(
    demo: &Demonstration<2>,
    variant: Variant,
    params: &RolloutParams,
) -> Result<Ggp<2>, GgpError> {
    let ggp_params = GgpParams {
        state: variant.state(),
        ..params.ggp
    };
    Ggp::new(demo.positions.clone(), demo.times.clone(), ggp_params)
}

/// One rollout's outcome: its path, its final error and its path error.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RolloutUnit {
    /// Positions, the start included, demonstration units.
    pub path: Vec<[f64; 2]>,
    /// Distance from the last position to the demonstration's end.
    pub final_err: f64,
    /// RMS distance of the positions to the nearest demonstration sample.
    pub path_err: f64,
}

/// What every rollout of a variant shares: its GGP and a k-d tree of the samples.
pub struct VariantSetup {
    ggp: Ggp<2>,
    samples: crate::policy::kdtree::KdTree<2>,
}

impl VariantSetup {
    /// Builds the variant's GGP and the sample tree once, for all its rollouts.
    pub fn new(
        demo: &Demonstration<2>,
        variant: Variant,
        params: &RolloutParams,
    ) -> Result<Self, GgpError> {
        Ok(VariantSetup {
            ggp: variant_ggp(demo, variant, params)?,
            samples: crate::policy::kdtree::KdTree::new(&demo.positions),
        })
    }

    /// Rollout r of the variant, drawing from the stream (seed, variant, r).
    pub fn run(
        &self,
        demo: &Demonstration<2>,
        variant: Variant,
        params: &RolloutParams,
        r: usize,
    ) -> RolloutUnit {
        let end = *demo.positions.last().expect("a GGP needs samples");
        let mut rng = Rng::for_unit(params.seed, variant.name(), r as u64);
        let path = rollout(&self.ggp, demo, params, &mut rng);
        let last = *path.last().expect("the start is in the path");
        let final_err = ((last[0] - end[0]).powi(2) + (last[1] - end[1]).powi(2)).sqrt();
        let mse = path
            .iter()
            .map(|p| self.samples.nearest_dist2(p).map_or(0.0, |(_, d2)| d2))
            .sum::<f64>()
            / path.len() as f64;
        RolloutUnit {
            path,
            final_err,
            path_err: mse.sqrt(),
        }
    }
}

/// Gathers a variant's rollouts (in rollout order) into its result.
pub fn assemble(
    demo: &Demonstration<2>,
    variant: Variant,
    params: &RolloutParams,
    units: Vec<RolloutUnit>,
) -> VariantResult {
    let tolerance = params.converged_fraction_of_extent * demo.extent();
    let mut result = VariantResult {
        variant,
        paths: Vec::with_capacity(units.len()),
        final_err: Vec::with_capacity(units.len()),
        path_err: Vec::with_capacity(units.len()),
        converged: Vec::with_capacity(units.len()),
    };
    for u in units {
        result.converged.push(u.final_err <= tolerance);
        result.paths.push(u.path);
        result.final_err.push(u.final_err);
        result.path_err.push(u.path_err);
    }
    result
}

/// Runs every rollout of one variant on up to `jobs` threads. Rollout r of variant v draws from
/// the stream (seed, v, r), so the result does not depend on `jobs`.
pub fn run_variant(
    demo: &Demonstration<2>,
    variant: Variant,
    params: &RolloutParams,
    jobs: usize,
) -> Result<VariantResult, GgpError> {
    let setup = VariantSetup::new(demo, variant, params)?;
    let units = map_indexed(params.rollouts, jobs, |r| {
        setup.run(demo, variant, params, r)
    });
    Ok(assemble(demo, variant, params, units))
}

/// The numbers of summary.csv for one variant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VariantSummary {
    /// Mean over rollouts of the final error, demonstration units.
    pub final_err_mean: f64,
    /// Largest final error, demonstration units.
    pub final_err_max: f64,
    /// RMS over rollouts of each rollout's path error, demonstration units.
    pub path_rmse: f64,
    /// Fraction of rollouts that converged, in [0, 1].
    pub converged_fraction: f64,
}

impl VariantResult {
    /// The variant's row of summary.csv.
    pub fn summary(&self) -> VariantSummary {
        let n = self.final_err.len().max(1) as f64;
        VariantSummary {
            final_err_mean: self.final_err.iter().sum::<f64>() / n,
            final_err_max: self.final_err.iter().copied().fold(0.0, f64::max),
            path_rmse: (self.path_err.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            converged_fraction: self.converged.iter().filter(|&&c| c).count() as f64 / n,
        }
    }

    /// Per-step mean and standard deviation of x and y over the rollouts.
    pub fn step_stats(&self) -> Vec<([f64; 2], [f64; 2])> {
        let steps = self.paths.first().map_or(0, Vec::len);
        let n = self.paths.len().max(1) as f64;
        (0..steps)
            .map(|k| {
                let mut mean = [0.0; 2];
                for p in &self.paths {
                    mean[0] += p[k][0] / n;
                    mean[1] += p[k][1] / n;
                }
                let mut var = [0.0; 2];
                for p in &self.paths {
                    var[0] += (p[k][0] - mean[0]).powi(2) / n;
                    var[1] += (p[k][1] - mean[1]).powi(2) / n;
                }
                (mean, [var[0].sqrt(), var[1].sqrt()])
            })
            .collect()
    }
}
