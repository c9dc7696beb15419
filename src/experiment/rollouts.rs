//! The paper's rollout ablation (§III-E, Fig. 6): rollouts of the GGP policy from the
//! demonstration's start, with the attractor perturbed by Gaussian noise to stand in for the
//! tracking error of the impedance controller, with and without the time belief.
//!
//! One step: query the GGP at (x, t_b); the goal is the selected node's label; t_b ← the
//! goal's time; the attractor is x + sat(goal − x, max_step); x ← attractor + N(0, noise²I).

use super::output::{exact, CsvTable};
use super::parallel::map_indexed;
use super::seed::Rng;
use crate::policy::{Demonstration, Ggp, GgpError, GgpParams, StateKind};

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
    pub const ALL: [Variant; 3] = [Variant::PoseTime, Variant::PoseOnly, Variant::TimeOnly];

    pub fn name(self) -> &'static str {
        match self {
            Variant::PoseTime => "pose_time",
            Variant::PoseOnly => "pose_only",
            Variant::TimeOnly => "time_only",
        }
    }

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
    pub rollouts: usize,
    pub steps: usize,
    /// Std of the noise added to the attractor, demonstration units.
    pub noise_std: f64,
    /// Saturation of the attractor distance, demonstration units (the authors' clip, 0.1).
    pub max_step: f64,
    /// "Converged": ending within this fraction of the demonstration's extent from its end.
    pub converged_fraction_of_extent: f64,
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
    pub variant: Variant,
    /// rollouts × (steps + 1) positions, the start included.
    pub paths: Vec<Vec<[f64; 2]>>,
    /// Distance from each rollout's last position to the demonstration's end.
    pub final_err: Vec<f64>,
    /// RMS over each rollout's positions of the distance to the nearest demonstration sample.
    pub path_err: Vec<f64>,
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
        let sel = ggp.query(&x, t_b);
        let goal = ggp.label_point(&sel);
        t_b = ggp.label_time(&sel);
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
    pub path: Vec<[f64; 2]>,
    pub final_err: f64,
    pub path_err: f64,
}

/// What every rollout of a variant shares: its GGP and a k-d tree of the samples.
pub struct VariantSetup {
    ggp: Ggp<2>,
    samples: crate::policy::kdtree::KdTree<2>,
}

impl VariantSetup {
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
    pub final_err_mean: f64,
    pub final_err_max: f64,
    pub path_rmse: f64,
    pub converged_fraction: f64,
}

impl VariantResult {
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

/// summary.csv: variant, rollouts, steps, final_err_mean, final_err_max, path_rmse,
/// converged_fraction (errors in the demonstration's units).
pub fn summary_table(results: &[VariantResult], params: &RolloutParams) -> CsvTable {
    let mut t = CsvTable::new(&[
        "variant",
        "rollouts",
        "steps",
        "final_err_mean",
        "final_err_max",
        "path_rmse",
        "converged_fraction",
    ]);
    for r in results {
        let s = r.summary();
        t.push(vec![
            r.variant.name().to_owned(),
            params.rollouts.to_string(),
            params.steps.to_string(),
            exact(s.final_err_mean),
            exact(s.final_err_max),
            exact(s.path_rmse),
            exact(s.converged_fraction),
        ]);
    }
    t
}

/// steps.csv: variant, step, mean_x, mean_y, std_x, std_y.
pub fn steps_table(results: &[VariantResult]) -> CsvTable {
    let mut t = CsvTable::new(&["variant", "step", "mean_x", "mean_y", "std_x", "std_y"]);
    for r in results {
        for (k, (m, s)) in r.step_stats().iter().enumerate() {
            t.push(vec![
                r.variant.name().to_owned(),
                k.to_string(),
                exact(m[0]),
                exact(m[1]),
                exact(s[0]),
                exact(s[1]),
            ]);
        }
    }
    t
}

/// rollouts.csv: variant, rollout, final_err, path_err, converged.
pub fn rollouts_table(results: &[VariantResult]) -> CsvTable {
    let mut t = CsvTable::new(&["variant", "rollout", "final_err", "path_err", "converged"]);
    for r in results {
        for i in 0..r.final_err.len() {
            t.push(vec![
                r.variant.name().to_owned(),
                i.to_string(),
                exact(r.final_err[i]),
                exact(r.path_err[i]),
                r.converged[i].to_string(),
            ]);
        }
    }
    t
}

/// Everything written beside the rollout results.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RolloutManifest<'a> {
    pub demonstration: &'a str,
    pub demonstration_samples: usize,
    pub units: &'static str,
    pub variants: Vec<&'static str>,
    pub parameters: &'a RolloutParams,
}

/// Runs every variant and writes summary.csv, steps.csv, rollouts.csv, demo.csv,
/// manifest.json and rollouts.svg/png into `out`.
pub fn write_all(
    out: &std::path::Path,
    demo: &Demonstration<2>,
    demo_name: &str,
    params: &RolloutParams,
    variants: &[Variant],
    jobs: usize,
) -> Result<Vec<VariantResult>, crate::Error> {
    let results: Vec<VariantResult> = variants
        .iter()
        .map(|&v| run_variant(demo, v, params, jobs))
        .collect::<Result<_, _>>()
        .map_err(|e| crate::Error::Input(e.to_string()))?;
    write_results(out, demo, demo_name, params, &results)?;
    Ok(results)
}

/// Writes the files of finished variants (see [`write_all`]).
pub fn write_results(
    out: &std::path::Path,
    demo: &Demonstration<2>,
    demo_name: &str,
    params: &RolloutParams,
    results: &[VariantResult],
) -> Result<(), crate::Error> {
    std::fs::create_dir_all(out).map_err(|e| crate::Error::io(out, e))?;
    let io =
        |name: &str, r: std::io::Result<()>| r.map_err(|e| crate::Error::io(&out.join(name), e));
    io(
        "summary.csv",
        summary_table(results, params).write(&out.join("summary.csv")),
    )?;
    io(
        "steps.csv",
        steps_table(results).write(&out.join("steps.csv")),
    )?;
    io(
        "rollouts.csv",
        rollouts_table(results).write(&out.join("rollouts.csv")),
    )?;
    io("demo.csv", demo.write_csv(&out.join("demo.csv")))?;
    let manifest = RolloutManifest {
        demonstration: demo_name,
        demonstration_samples: demo.len(),
        units: "lengths in the demonstration's unit (the letters are 1.5 units tall); time in s",
        variants: results.iter().map(|r| r.variant.name()).collect(),
        parameters: params,
    };
    io(
        "manifest.json",
        super::write_manifest(out, "rollouts", &manifest),
    )?;
    figure(demo, results)
        .write(out, "rollouts")
        .map_err(crate::Error::Input)
}

/// Paper Fig. 6: per variant, x and y against the step, the demonstration dashed red and the
/// rollouts' mean ± std in black; and ten rollouts in the plane.
pub fn figure(demo: &Demonstration<2>, results: &[VariantResult]) -> super::plot::Figure {
    use super::plot::{Figure, Layer, Panel, BLACK, GREY, RED};
    let pad = |lo: f64, hi: f64| {
        let m = 0.1 * (hi - lo).max(1e-9);
        (lo - m, hi + m)
    };
    let range = |k: usize| {
        let vals = demo.positions.iter().map(|p| p[k]);
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(v), h.max(v))
        });
        pad(lo, hi)
    };
    let mut panels = Vec::new();
    for (k, axis) in ["x", "y"].iter().enumerate() {
        for r in results {
            let stats = r.step_stats();
            let xs: Vec<f64> = (0..stats.len()).map(|i| i as f64).collect();
            let mean: Vec<(f64, f64)> = stats
                .iter()
                .enumerate()
                .map(|(i, s)| (i as f64, s.0[k]))
                .collect();
            panels.push(Panel {
                title: format!("{}: {axis}", r.variant.name()),
                x_label: "step".into(),
                y_label: format!("{axis} (units)"),
                x_range: (0.0, stats.len().max(demo.len()) as f64),
                y_range: range(k),
                layers: vec![
                    Layer::Band {
                        x: xs.clone(),
                        lower: stats.iter().map(|s| s.0[k] - s.1[k]).collect(),
                        upper: stats.iter().map(|s| s.0[k] + s.1[k]).collect(),
                        color: GREY,
                    },
                    Layer::Line {
                        points: demo
                            .positions
                            .iter()
                            .enumerate()
                            .map(|(i, p)| (i as f64, p[k]))
                            .collect(),
                        color: RED,
                        width: 2,
                        dashed: true,
                        label: Some("demonstration".into()),
                    },
                    Layer::Line {
                        points: mean,
                        color: BLACK,
                        width: 2,
                        dashed: false,
                        label: Some("mean ± std".into()),
                    },
                ],
            });
        }
    }
    for r in results {
        let mut layers = vec![Layer::Points {
            points: demo.positions.iter().map(|p| (p[0], p[1])).collect(),
            color: RED,
            size: 2,
            label: None,
        }];
        // The ten rollouts that end farthest from the goal: where a policy fails, if it does.
        let mut order: Vec<usize> = (0..r.paths.len()).collect();
        order.sort_by(|&a, &b| r.final_err[b].total_cmp(&r.final_err[a]).then(a.cmp(&b)));
        for path in order.iter().take(10).map(|&i| &r.paths[i]) {
            layers.push(Layer::Line {
                points: path.iter().map(|p| (p[0], p[1])).collect(),
                color: BLACK,
                width: 1,
                dashed: false,
                label: None,
            });
        }
        panels.push(Panel {
            title: format!("{}: 10 worst rollouts", r.variant.name()),
            x_label: "x (units)".into(),
            y_label: "y (units)".into(),
            x_range: range(0),
            y_range: range(1),
            layers,
        });
    }
    Figure {
        columns: results.len().max(1),
        panel_size: (420, 320),
        panels,
    }
}
