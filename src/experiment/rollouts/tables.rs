//! The rollout ablation's files: summary.csv, steps.csv and rollouts.csv as typed records,
//! demo.csv, the manifest and the figure.

use std::path::Path;

use super::{figure, run_variant, RolloutParams, Variant, VariantResult, VariantSummary};
use crate::experiment::study::StudyError;
use crate::io::csv;
use crate::policy::Demonstration;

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
    /// Its largest distance from the demonstration after the perturbation (empty without).
    pub max_dist_after_perturbation: Option<f64>,
    /// How far its time belief advanced during a hold, s (empty without).
    pub hold_belief_advance_s: Option<f64>,
}

crate::csv_record!(RolloutRow as r {
    "variant" => r.variant.name(),
    "rollout" => r.rollout,
    "final_err" => r.final_err,
    "path_err" => r.path_err,
    "converged" => r.converged,
    "max_dist_after_perturbation" => r.max_dist_after_perturbation,
    "hold_belief_advance_s" => r.hold_belief_advance_s,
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
                max_dist_after_perturbation: r.max_dist_after_perturbation[i],
                hold_belief_advance_s: r.hold_belief_advance_s[i],
            })
        })
        .collect()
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
    let about = serde_json::json!({
        "demonstration": demo_name,
        "demonstration_samples": demo.len(),
        "units": "lengths in the demonstration's unit (the letters are 1.5 units tall); time in s",
    });
    crate::io::write_manifest_about(out, "rollouts", params, Some(about))?;
    figure(demo, results).write(out, "rollouts")?;
    Ok(())
}
