//! Paper Fig. 6 for the rollout ablation.

use super::VariantResult;
use crate::experiment::plot::{Figure, Layer, Panel, BLACK, GREY, RED};
use crate::policy::Demonstration;

/// Paper Fig. 6: per variant, x and y against the step, the demonstration dashed red and the
/// rollouts' mean ± std in black; and ten rollouts in the plane.
pub fn figure(demo: &Demonstration<2>, results: &[VariantResult]) -> Figure {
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
