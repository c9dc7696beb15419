//! The rollout ablation as a [`Study`]: one unit per rollout of each variant on the built-in
//! letter B, the variants' GGPs built once per process.

use std::path::Path;

use super::{
    assemble, write_results, RolloutParams, RolloutUnit, Variant, VariantResult, VariantSetup,
};
use crate::experiment::study::{FigureLink, Plan, ResultRow, Study, StudyError, StudySummary};
use crate::policy::letters;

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
