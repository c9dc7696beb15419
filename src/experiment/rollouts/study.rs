//! The rollout ablation as a [`Study`]: one unit per rollout of each variant on the built-in
//! letter B, the variants' GGPs built once per process.

use std::path::Path;

use super::{
    assemble, write_results, RolloutParams, RolloutUnit, Variant, VariantResult, VariantSetup,
};
use crate::experiment::study::{
    FigureLink, Metric, Plan, ResultRow, RunRow, Study, StudyError, StudySummary,
};
use crate::policy::letters;

/// What the paper says of each variant (Fig. 6).
fn paper_says(variant: Variant) -> &'static str {
    match variant {
        Variant::PoseTime => "always converges, bounded fluctuations",
        Variant::PoseOnly => "degrades after the junction (divergent rollouts)",
        Variant::TimeOnly => "(not in the paper)",
    }
}

/// Rollouts per unit of work: enough that a unit is worth its fragment file (a rollout of
/// 200 steps takes tens of microseconds), few enough that the work spreads over the workers.
pub const ROLLOUTS_PER_UNIT: usize = 20;

/// The study: every rollout of every variant on the built-in letter B, in chunks.
pub struct Rollouts;

impl Study for Rollouts {
    type Config = RolloutParams;
    /// Per variant: its GGP and the demonstration's k-d tree.
    type Context = Vec<VariantSetup>;
    /// A chunk of `ROLLOUTS_PER_UNIT` consecutive rollouts of one variant.
    type Fragment = Vec<RolloutUnit>;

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
        config
            .variants
            .iter()
            .flat_map(|v| {
                (0..config.rollouts)
                    .step_by(ROLLOUTS_PER_UNIT)
                    .map(move |r| format!("{}-{r:04}", v.name()))
            })
            .collect()
    }

    fn unit_cost(&self) -> u32 {
        1
    }

    fn prepare(&self, config: &RolloutParams) -> Result<Vec<VariantSetup>, StudyError> {
        let demo = letters::letter_b();
        Ok(config
            .variants
            .iter()
            .map(|&v| VariantSetup::new(&demo, v, config))
            .collect::<Result<_, _>>()?)
    }

    fn run_unit(
        &self,
        context: &Vec<VariantSetup>,
        config: &RolloutParams,
        index: usize,
    ) -> Result<Vec<RolloutUnit>, StudyError> {
        let chunks = config.rollouts.div_ceil(ROLLOUTS_PER_UNIT);
        let (v, c) = (index / chunks, index % chunks);
        let first = c * ROLLOUTS_PER_UNIT;
        let last = (first + ROLLOUTS_PER_UNIT).min(config.rollouts);
        let demo = letters::letter_b();
        Ok((first..last)
            .map(|r| context[v].run(&demo, config, r))
            .collect())
    }

    fn finish(
        &self,
        config: &RolloutParams,
        fragments: Vec<Vec<RolloutUnit>>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        let demo = letters::letter_b();
        let mut fragments = fragments.into_iter().flatten();
        let results: Vec<VariantResult> = config
            .variants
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

    fn runs(&self, config: &RolloutParams, fragments: &[Vec<RolloutUnit>]) -> Vec<RunRow> {
        let tolerance = config.converged_fraction_of_extent * letters::letter_b().extent();
        let chunks = config.rollouts.div_ceil(ROLLOUTS_PER_UNIT).max(1);
        fragments
            .iter()
            .enumerate()
            .flat_map(|(k, chunk)| {
                let variant = config.variants[k / chunks];
                let first = (k % chunks) * ROLLOUTS_PER_UNIT;
                chunk.iter().enumerate().map(move |(i, u)| RunRow {
                    trial: None,
                    item: Some(first + i),
                    label: variant.name().to_owned(),
                    metrics: vec![
                        ("final_err", Metric::from(u.final_err)),
                        ("converged", Metric::Flag(u.final_err <= tolerance)),
                        ("path_err", Metric::from(u.path_err)),
                        (
                            "max_dist_after_perturbation",
                            Metric::from(u.max_dist_after_perturbation),
                        ),
                        (
                            "hold_belief_advance_s",
                            Metric::from(u.hold_belief_advance_s),
                        ),
                    ],
                })
            })
            .collect()
    }

    fn headline(&self) -> &'static [&'static str] {
        &[
            "final_err",
            "converged",
            "max_dist_after_perturbation",
            "hold_belief_advance_s",
        ]
    }
}
