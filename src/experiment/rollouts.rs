//! The paper's rollout ablation (§III-E, Fig. 6): rollouts of the GGP policy from the
//! demonstration's start, with the attractor perturbed by Gaussian noise to stand in for the
//! tracking error of the impedance controller, with and without the time belief.
//!
//! One step: query the GGP at (x, t_b); the goal is the selected node's label; t_b ← the
//! goal's time; the attractor is x + sat(goal − x, max_step); x ← attractor + N(0, noise²I).

use std::path::Path;

use super::parallel::map_indexed;
use super::study::{FigureLink, Plan, ResultRow, Study, StudyError, StudySummary};
use crate::io::csv;
use crate::policy::{letters, Demonstration, Ggp, GgpError, GgpParams, StateKind};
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

/// One row of summary.csv (errors in the demonstration's units).
pub struct SummaryRow<'a> {
    /// The variant's results.
    pub result: &'a VariantResult,
    /// Its summary.
    pub summary: VariantSummary,
    /// The sizes it ran with.
    pub params: &'a RolloutParams,
}

crate::csv_record!(SummaryRow<'_> as r {
    "variant" => r.result.variant.name(),
    "rollouts" => r.params.rollouts,
    "steps" => r.params.steps,
    "final_err_mean" => r.summary.final_err_mean,
    "final_err_max" => r.summary.final_err_max,
    "path_rmse" => r.summary.path_rmse,
    "converged_fraction" => r.summary.converged_fraction,
});

/// One row of steps.csv: a variant's mean and standard deviation of x and y at one step.
pub struct StepRow {
    /// The variant.
    pub variant: Variant,
    /// The step.
    pub step: usize,
    /// Mean x and y.
    pub mean: [f64; 2],
    /// Standard deviation of x and y.
    pub std: [f64; 2],
}

crate::csv_record!(StepRow as r {
    "variant" => r.variant.name(),
    "step" => r.step,
    "mean_x" => r.mean[0],
    "mean_y" => r.mean[1],
    "std_x" => r.std[0],
    "std_y" => r.std[1],
});

/// One row of rollouts.csv.
pub struct RolloutRow {
    /// The variant.
    pub variant: Variant,
    /// The rollout's index.
    pub rollout: usize,
    /// Distance of its end from the demonstration's end.
    pub final_err: f64,
    /// RMS distance of its path from the demonstration.
    pub path_err: f64,
    /// Whether it converged.
    pub converged: bool,
}

crate::csv_record!(RolloutRow as r {
    "variant" => r.variant.name(),
    "rollout" => r.rollout,
    "final_err" => r.final_err,
    "path_err" => r.path_err,
    "converged" => r.converged,
});

/// The rows of summary.csv.
pub fn summary_rows<'a>(
    results: &'a [VariantResult],
    params: &'a RolloutParams,
) -> Vec<SummaryRow<'a>> {
    results
        .iter()
        .map(|result| SummaryRow {
            result,
            summary: result.summary(),
            params,
        })
        .collect()
}

/// The rows of steps.csv.
pub fn step_rows(results: &[VariantResult]) -> Vec<StepRow> {
    results
        .iter()
        .flat_map(|r| {
            r.step_stats()
                .into_iter()
                .enumerate()
                .map(|(step, (mean, std))| StepRow {
                    variant: r.variant,
                    step,
                    mean,
                    std,
                })
        })
        .collect()
}

/// The rows of rollouts.csv.
pub fn rollout_rows(results: &[VariantResult]) -> Vec<RolloutRow> {
    results
        .iter()
        .flat_map(|r| {
            (0..r.final_err.len()).map(|i| RolloutRow {
                variant: r.variant,
                rollout: i,
                final_err: r.final_err[i],
                path_err: r.path_err[i],
                converged: r.converged[i],
            })
        })
        .collect()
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
    out: &Path,
    demo: &Demonstration<2>,
    demo_name: &str,
    params: &RolloutParams,
    variants: &[Variant],
    jobs: usize,
) -> Result<Vec<VariantResult>, StudyError> {
    let results: Vec<VariantResult> = variants
        .iter()
        .map(|&v| run_variant(demo, v, params, jobs))
        .collect::<Result<_, _>>()?;
    std::fs::create_dir_all(out).map_err(|e| crate::io::IoError::new(out, e))?;
    write_results(out, demo, demo_name, params, &results)?;
    Ok(results)
}

/// Writes the files of finished variants (see [`write_all`]).
pub fn write_results(
    out: &Path,
    demo: &Demonstration<2>,
    demo_name: &str,
    params: &RolloutParams,
    results: &[VariantResult],
) -> Result<(), StudyError> {
    csv::write(&out.join("summary.csv"), &summary_rows(results, params))?;
    csv::write(&out.join("steps.csv"), &step_rows(results))?;
    csv::write(&out.join("rollouts.csv"), &rollout_rows(results))?;
    demo.write_csv(&out.join("demo.csv"))?;
    let manifest = RolloutManifest {
        demonstration: demo_name,
        demonstration_samples: demo.len(),
        units: "lengths in the demonstration's unit (the letters are 1.5 units tall); time in s",
        variants: results.iter().map(|r| r.variant.name()).collect(),
        parameters: params,
    };
    crate::io::write_manifest(out, "rollouts", &manifest)?;
    figure(demo, results).write(out, "rollouts")?;
    Ok(())
}

/// What the paper says of each variant (Fig. 6).
fn paper_says(variant: Variant) -> &'static str {
    match variant {
        Variant::PoseTime => "always converges, bounded fluctuations",
        Variant::PoseOnly => "degrades after the junction (divergent rollouts)",
        Variant::TimeOnly => "(not in the paper)",
    }
}

/// The study: every rollout of every variant on the built-in letter B, one unit each.
pub struct Rollouts;

impl Study for Rollouts {
    type Config = RolloutParams;
    /// Per variant: its GGP and the demonstration's k-d tree.
    type Context = Vec<VariantSetup>;
    type Fragment = RolloutUnit;

    fn name(&self) -> &'static str {
        "rollouts"
    }

    fn config(&self, plan: &Plan) -> RolloutParams {
        RolloutParams {
            rollouts: if plan.quick { 40 } else { 200 },
            seed: plan.seed,
            ..RolloutParams::default()
        }
    }

    fn units(&self, config: &RolloutParams) -> Vec<String> {
        Variant::ALL
            .iter()
            .flat_map(|v| (0..config.rollouts).map(move |r| format!("{}-{r:04}", v.name())))
            .collect()
    }

    fn unit_cost(&self) -> u32 {
        1
    }

    fn prepare(&self, config: &RolloutParams) -> Result<Vec<VariantSetup>, StudyError> {
        let demo = letters::letter_b();
        Ok(Variant::ALL
            .iter()
            .map(|&v| VariantSetup::new(&demo, v, config))
            .collect::<Result<_, _>>()?)
    }

    fn run_unit(
        &self,
        context: &Vec<VariantSetup>,
        config: &RolloutParams,
        index: usize,
    ) -> Result<RolloutUnit, StudyError> {
        let (v, r) = (index / config.rollouts, index % config.rollouts);
        Ok(context[v].run(&letters::letter_b(), Variant::ALL[v], config, r))
    }

    fn finish(
        &self,
        config: &RolloutParams,
        fragments: Vec<RolloutUnit>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        let demo = letters::letter_b();
        let mut fragments = fragments.into_iter();
        let results: Vec<VariantResult> = Variant::ALL
            .iter()
            .map(|&v| {
                let units: Vec<RolloutUnit> = fragments.by_ref().take(config.rollouts).collect();
                assemble(&demo, v, config, units)
            })
            .collect();
        write_results(dir, &demo, "builtin:B", config, &results)?;
        let rows = results
            .iter()
            .map(|r| {
                let s = r.summary();
                ResultRow {
                    what: format!("rollouts `{}`", r.variant.name()),
                    ours: format!(
                        "converged {:.1} %, final error mean {:.4} / max {:.4}",
                        100.0 * s.converged_fraction,
                        s.final_err_mean,
                        s.final_err_max
                    ),
                    paper: paper_says(r.variant).to_owned(),
                }
            })
            .collect();
        Ok(StudySummary {
            rows,
            figures: vec![FigureLink {
                heading: "Rollouts (paper Fig. 6)".to_owned(),
                alt: "rollouts".to_owned(),
                path: "rollouts/rollouts.png".to_owned(),
            }],
        })
    }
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
