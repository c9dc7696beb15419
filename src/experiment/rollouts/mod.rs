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
    rollout_rows, step_rows, summary_rows, write_all, write_results, RolloutRow, StepRow,
    SummaryRow,
};

use super::parallel::map_indexed;
use crate::policy::{Demonstration, Ggp, GgpError, GgpParams, Kernel, StateKind};
use crate::rng::Rng;

/// The policies compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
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

/// The 2-D GGP's kernel and length scales (the `policy` section; lengths in the
/// demonstration's unit, the letters being 1.5 units tall; the state is each variant's).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ggp2d {
    /// "neg-exp" (the paper's) or "sq-exp".
    pub kernel: Kernel,
    /// λ_x, demonstration units (0.05).
    pub lambda_pose: f64,
    /// λ_t, s (paper: 0.05 s).
    pub lambda_time_s: f64,
    /// Whether the time part of the cost is capped.
    pub time_cost_capped: bool,
    /// The cap on −ln k_t (ours 2).
    pub time_cost_cap: f64,
    /// Goal look-ahead, nodes (paper: 1).
    #[serde(deserialize_with = "crate::experiment::config::bounded::count::<_, 1000>")]
    pub goal_lookahead: usize,
    /// How the time belief moves: "goal_time" (the paper's) or "one_sample" (the authors'
    /// code).
    #[serde(default)]
    pub belief_update: crate::policy::BeliefUpdate,
}

impl Default for Ggp2d {
    fn default() -> Ggp2d {
        let g = GgpParams::default();
        Ggp2d {
            kernel: g.kernel_pose,
            lambda_pose: g.lambda_pose,
            lambda_time_s: g.lambda_time,
            time_cost_capped: g.time_cost_cap.is_some(),
            time_cost_cap: g.time_cost_cap.unwrap_or(2.0),
            goal_lookahead: g.lookahead,
            belief_update: g.belief_update,
        }
    }
}

impl Ggp2d {
    /// The GGP's parameters for `state`.
    pub fn params(&self, state: StateKind) -> GgpParams {
        GgpParams {
            state,
            kernel_pose: self.kernel,
            kernel_time: self.kernel,
            lambda_pose: self.lambda_pose,
            lambda_time: self.lambda_time_s,
            time_cost_cap: self.time_cost_capped.then_some(self.time_cost_cap),
            sigma_threshold: None,
            lookahead: self.goal_lookahead,
            belief_update: self.belief_update,
        }
    }
}

/// What a person does to the point during a rollout (2-D stand-ins for holding and pushing
/// the arm).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PerturbationKind {
    /// Nothing.
    None,
    /// The point is pinned where it is for `hold_steps` steps from `at_step` (a person holding
    /// the arm): the policy still runs, its attractor is ignored.
    Hold,
    /// The point is displaced by `push` at step `at_step` (a person's shove).
    Push,
}

/// A perturbation of every rollout.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// What is done.
    pub kind: PerturbationKind,
    /// The step it starts at (mid-letter: 60 of the B's 190 samples, our choice).
    #[serde(deserialize_with = "crate::experiment::config::bounded::count::<_, 100000>")]
    pub at_step: usize,
    /// How many steps a hold lasts (30: 1 s of the demonstration at 30 Hz).
    #[serde(deserialize_with = "crate::experiment::config::bounded::count::<_, 100000>")]
    pub hold_steps: usize,
    /// A push's displacement, demonstration units (0.2 to the right: 4 λ_x, well off the
    /// letter).
    pub push: [f64; 2],
}

impl Default for Perturbation {
    fn default() -> Perturbation {
        Perturbation {
            kind: PerturbationKind::None,
            at_step: 60,
            hold_steps: 30,
            push: [0.2, 0.0],
        }
    }
}

impl Perturbation {
    /// The step after which the perturbation is over (None: there is none).
    pub fn end_step(&self) -> Option<usize> {
        match self.kind {
            PerturbationKind::None => None,
            PerturbationKind::Hold => Some(self.at_step + self.hold_steps),
            PerturbationKind::Push => Some(self.at_step + 1),
        }
    }
}

/// Parameters of the ablation (defaults: the paper's 200 × 200, noise std 0.01): the
/// rollouts study's configuration.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RolloutParams {
    /// Kernel and length scales; the state is each variant's.
    pub policy: Ggp2d,
    /// The policies rolled out (all three by default).
    pub variants: Vec<Variant>,
    /// Rollouts per variant: 200 (paper §III-E).
    #[serde(deserialize_with = "crate::experiment::config::bounded::count::<_, 100000>")]
    pub rollouts: usize,
    /// Steps per rollout: 200 (paper §III-E).
    #[serde(deserialize_with = "crate::experiment::config::bounded::count::<_, 100000>")]
    pub steps: usize,
    /// Std of the noise added to the attractor, demonstration units.
    pub noise_std: f64,
    /// Saturation of the attractor distance, demonstration units (the authors' clip, 0.1).
    pub max_step: f64,
    /// "Converged": ending within this fraction of the demonstration's extent from its end.
    pub converged_fraction_of_extent: f64,
    /// A hold or push of every rollout.
    pub perturbation: Perturbation,
    /// Root of every rollout's random stream.
    pub seed: u64,
    /// Whether each rollout's path is kept (for the figure and the per-step table; off in
    /// sweeps, which need only the metrics).
    pub time_series: bool,
}

impl Default for RolloutParams {
    fn default() -> RolloutParams {
        RolloutParams {
            policy: Ggp2d::default(),
            variants: Variant::ALL.to_vec(),
            rollouts: 200,
            steps: 200,
            noise_std: 0.01,
            max_step: 0.1,
            converged_fraction_of_extent: 0.05,
            perturbation: Perturbation::default(),
            seed: 0,
            time_series: true,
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
    /// Each rollout's largest distance from the demonstration after the perturbation.
    pub max_dist_after_perturbation: Vec<Option<f64>>,
    /// How far each rollout's time belief advanced during a hold, s.
    pub hold_belief_advance_s: Vec<Option<f64>>,
}

/// One rollout: its path, and how far its time belief advanced during a hold (s).
/// Allocates only its own path.
pub fn rollout(
    ggp: &Ggp<2>,
    demo: &Demonstration<2>,
    params: &RolloutParams,
    rng: &mut Rng,
) -> (Vec<[f64; 2]>, Option<f64>) {
    let mut x = demo.positions[0];
    let mut t_b = demo.times[0];
    let mut path = Vec::with_capacity(params.steps + 1);
    path.push(x);
    let p = &params.perturbation;
    let hold = |k: usize| {
        p.kind == PerturbationKind::Hold && k >= p.at_step && k < p.at_step + p.hold_steps
    };
    let mut belief_at_hold = None;
    let mut belief_advance = None;
    for k in 0..params.steps {
        if hold(k) && belief_at_hold.is_none() {
            belief_at_hold = Some(t_b);
        }
        let sel = ggp.step(&x, &mut t_b);
        let goal = ggp.label_point(&sel);
        let d = [goal[0] - x[0], goal[1] - x[1]];
        let n = (d[0] * d[0] + d[1] * d[1]).sqrt();
        let s = if n > params.max_step {
            params.max_step / n
        } else {
            1.0
        };
        let (nx, ny) = (
            params.noise_std * rng.normal(),
            params.noise_std * rng.normal(),
        );
        if hold(k) {
            // Pinned: the policy ran and its time belief moved, the point did not.
            if !hold(k + 1) {
                belief_advance = belief_at_hold.map(|b| t_b - b);
            }
        } else {
            x = [x[0] + s * d[0] + nx, x[1] + s * d[1] + ny];
        }
        if p.kind == PerturbationKind::Push && k == p.at_step {
            x = [x[0] + p.push[0], x[1] + p.push[1]];
        }
        path.push(x);
    }
    (path, belief_advance)
}

/// Builds the variant's GGP over the demonstration.
pub fn variant_ggp(
    demo: &Demonstration<2>,
    variant: Variant,
    params: &RolloutParams,
) -> Result<Ggp<2>, GgpError> {
    Ggp::new(
        demo.positions.clone(),
        demo.times.clone(),
        params.policy.params(variant.state()),
    )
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
    /// The largest distance from the demonstration after the perturbation ended (None
    /// without one).
    pub max_dist_after_perturbation: Option<f64>,
    /// How far the time belief advanced while the point was held, s (None without a hold).
    pub hold_belief_advance_s: Option<f64>,
}

/// What every rollout of a variant shares: its GGP and a k-d tree of the samples.
pub struct VariantSetup {
    variant: Variant,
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
            variant,
            ggp: variant_ggp(demo, variant, params)?,
            samples: crate::policy::kdtree::KdTree::new(&demo.positions),
        })
    }

    /// Rollout r of the variant, drawing from the stream (seed, variant, r).
    pub fn run(&self, demo: &Demonstration<2>, params: &RolloutParams, r: usize) -> RolloutUnit {
        let end = *demo.positions.last().expect("a GGP needs samples");
        let mut rng = Rng::for_unit(params.seed, self.variant.name(), r as u64);
        let (path, hold_belief_advance_s) = rollout(&self.ggp, demo, params, &mut rng);
        let last = *path.last().expect("the start is in the path");
        let final_err = ((last[0] - end[0]).powi(2) + (last[1] - end[1]).powi(2)).sqrt();
        let d2: Vec<f64> = path
            .iter()
            .map(|p| self.samples.nearest_dist2(p).map_or(0.0, |(_, d2)| d2))
            .collect();
        let mse = d2.iter().sum::<f64>() / path.len() as f64;
        // path[k] is the position after step k − 1: the perturbation is over from path[end].
        let max_dist_after_perturbation = params
            .perturbation
            .end_step()
            .map(|e| d2.iter().skip(e).fold(0.0f64, |m, &v| m.max(v)).sqrt());
        RolloutUnit {
            path: if params.time_series { path } else { Vec::new() },
            final_err,
            path_err: mse.sqrt(),
            max_dist_after_perturbation,
            hold_belief_advance_s,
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
        max_dist_after_perturbation: Vec::with_capacity(units.len()),
        hold_belief_advance_s: Vec::with_capacity(units.len()),
    };
    for u in units {
        result.converged.push(u.final_err <= tolerance);
        result.paths.push(u.path);
        result.final_err.push(u.final_err);
        result.path_err.push(u.path_err);
        result
            .max_dist_after_perturbation
            .push(u.max_dist_after_perturbation);
        result.hold_belief_advance_s.push(u.hold_belief_advance_s);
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
    let units = map_indexed(params.rollouts, jobs, |r| setup.run(demo, params, r));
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
