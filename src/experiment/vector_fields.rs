//! The paper's vector fields of the position-only GP and GGP on the letter B (Fig. 3), and of
//! the pose + time-belief GGP for several time beliefs (Fig. 5).
//!
//! For the GGP the field at x is the attractor direction, label(x) − x; for the GP it is the
//! predicted step μ(x) (regressed from x_i to x_{i+1} − x_i), which fades to 0 away from the
//! data.

use std::path::Path;

use super::plot::{Figure, Layer, Panel, BLUE, GREEN, RED};
use super::rollouts::Ggp2d;
use super::study::{FigureLink, Metric, Plan, RunRow, Study, StudyError, StudySummary};
use crate::io::csv;
use crate::policy::gp::{FullGp, GpParams};
use crate::policy::{letters, Demonstration, Ggp, StateKind};

/// Parameters of the fields.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldParams {
    /// Kernel and length scales of the GGP fields; the state is set per field.
    pub policy: Ggp2d,
    /// The GP baseline of Fig. 3.
    pub gp: GpParams,
    /// Grid points per axis.
    #[serde(deserialize_with = "crate::experiment::config::bounded::count::<_, 2000>")]
    pub grid: usize,
    /// Margin around the demonstration's bounding box, demonstration units.
    pub margin: f64,
    /// Time beliefs for Fig. 5, as fractions of the demonstration's duration.
    pub time_beliefs: Vec<f64>,
    /// The run's seed, recorded in the manifest; the fields draw no random numbers.
    pub seed: u64,
}

impl Default for FieldParams {
    fn default() -> FieldParams {
        FieldParams {
            policy: Ggp2d::default(),
            gp: GpParams::default(),
            grid: 25,
            margin: 0.15,
            time_beliefs: vec![0.0, 0.2, 0.4, 0.6, 0.8, 1.0],
            seed: 0,
        }
    }
}

/// One sampled field.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Field {
    /// `gp`, `ggp`, or `ggp_tb_<fraction>`.
    pub name: String,
    /// Time belief, s (None for fields without one).
    pub t_b: Option<f64>,
    /// (x, y, u, v, uncertainty): σ for the GGP, the predictive variance for the GP.
    pub samples: Vec<[f64; 5]>,
    /// The node the time belief points at, for Fig. 5.
    pub highlight: Option<[f64; 2]>,
}

fn bounds(demo: &Demonstration<2>, margin: f64) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in &demo.positions {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (
        [lo[0] - margin, lo[1] - margin],
        [hi[0] + margin, hi[1] + margin],
    )
}

fn grid(demo: &Demonstration<2>, params: &FieldParams) -> Vec<[f64; 2]> {
    let (lo, hi) = bounds(demo, params.margin);
    let n = params.grid.max(2);
    let mut pts = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let fx = i as f64 / (n - 1) as f64;
            let fy = j as f64 / (n - 1) as f64;
            pts.push([lo[0] + fx * (hi[0] - lo[0]), lo[1] + fy * (hi[1] - lo[1])]);
        }
    }
    pts
}

/// All fields: GP, GGP (pose only), and the pose + time GGP at each time belief.
pub fn fields(demo: &Demonstration<2>, params: &FieldParams) -> Result<Vec<Field>, StudyError> {
    let pts = grid(demo, params);
    let gp = FullGp::fit_steps(&demo.positions, params.gp)?;
    let mut out = vec![Field {
        name: "gp".into(),
        t_b: None,
        samples: pts
            .iter()
            .map(|p| {
                let m = gp.mean(p);
                [p[0], p[1], m[0], m[1], gp.variance(p)]
            })
            .collect(),
        highlight: None,
    }];
    let make = |state| {
        Ggp::new(
            demo.positions.clone(),
            demo.times.clone(),
            params.policy.params(state),
        )
    };
    let attractor_field = |ggp: &Ggp<2>, t_b: f64| -> Vec<[f64; 5]> {
        pts.iter()
            .map(|p| {
                let s = ggp.query(p, t_b);
                let g = ggp.label_point(&s);
                [p[0], p[1], g[0] - p[0], g[1] - p[1], s.sigma]
            })
            .collect()
    };
    let pose = make(StateKind::Pose)?;
    out.push(Field {
        name: "ggp".into(),
        t_b: None,
        samples: attractor_field(&pose, 0.0),
        highlight: None,
    });
    let pose_time = make(StateKind::PoseTime)?;
    let t0 = demo.times[0];
    for &f in &params.time_beliefs {
        let t_b = t0 + f * demo.duration();
        // The node at the time belief: the first sample at or after it.
        let idx = demo.times.partition_point(|&t| t < t_b).min(demo.len() - 1);
        out.push(Field {
            name: format!("ggp_tb_{f:.1}"),
            t_b: Some(t_b),
            samples: attractor_field(&pose_time, t_b),
            highlight: Some(demo.positions[idx]),
        });
    }
    Ok(out)
}

/// One row of field.csv: a grid point of one field.
pub struct FieldSample<'a> {
    /// The field.
    pub field: &'a Field,
    /// (x, y, u, v, uncertainty).
    pub sample: &'a [f64; 5],
}

crate::csv_record!(FieldSample<'_> as r {
    "field" => &r.field.name,
    "t_b_s" => r.field.t_b,
    "x" => r.sample[0],
    "y" => r.sample[1],
    "u" => r.sample[2],
    "v" => r.sample[3],
    "uncertainty" => r.sample[4],
});

/// The rows of field.csv: every sample of every field.
pub fn field_samples(fields: &[Field]) -> Vec<FieldSample<'_>> {
    fields
        .iter()
        .flat_map(|field| {
            field
                .samples
                .iter()
                .map(move |sample| FieldSample { field, sample })
        })
        .collect()
}

/// A figure of some fields over the demonstration. GGP arrows have a fixed length (the field's
/// direction); GP arrows are scaled by |μ| relative to the largest, since its magnitude fading
/// away from the data is the point of the comparison.
pub fn figure(
    demo: &Demonstration<2>,
    fields: &[&Field],
    params: &FieldParams,
    columns: usize,
) -> Figure {
    let (lo, hi) = bounds(demo, params.margin);
    let spacing = ((hi[0] - lo[0]).max(hi[1] - lo[1])) / params.grid.max(2) as f64;
    let panels = fields
        .iter()
        .map(|f| {
            // GP arrows are scaled by the 95th percentile of |μ|, so that a few extrapolated
            // values do not shrink all others (longer ones are capped).
            let mut norms: Vec<f64> = f.samples.iter().map(|s| s[2].hypot(s[3])).collect();
            norms.sort_by(f64::total_cmp);
            let max = norms
                .get(norms.len() * 95 / 100)
                .copied()
                .unwrap_or(0.0)
                .max(1e-12);
            let arrows = f
                .samples
                .iter()
                .map(|s| {
                    let n = s[2].hypot(s[3]);
                    let len = if f.name == "gp" {
                        0.8 * spacing * (n / max).min(1.0)
                    } else {
                        0.8 * spacing
                    };
                    let k = if n > 0.0 { len / n } else { 0.0 };
                    (s[0], s[1], s[2] * k, s[3] * k)
                })
                .collect();
            let mut layers = vec![
                Layer::Points {
                    points: demo.positions.iter().map(|p| (p[0], p[1])).collect(),
                    color: RED,
                    size: 2,
                    label: None,
                },
                Layer::Arrows {
                    arrows,
                    color: BLUE,
                },
            ];
            if let Some(h) = f.highlight {
                layers.push(Layer::Points {
                    points: vec![(h[0], h[1])],
                    color: GREEN,
                    size: 7,
                    label: None,
                });
            }
            let title = match (f.name.as_str(), f.t_b) {
                ("gp", _) => "GP (position)".to_owned(),
                (_, None) => "GGP (position)".to_owned(),
                (_, Some(t_b)) => format!(
                    "GGP, t_b = {:.1}",
                    (t_b - demo.times[0]) / demo.duration().max(1e-12)
                ),
            };
            Panel {
                title,
                x_label: "x (units)".into(),
                y_label: "y (units)".into(),
                x_range: (lo[0], hi[0]),
                y_range: (lo[1], hi[1]),
                layers,
            }
        })
        .collect();
    Figure {
        columns,
        panel_size: (420, 520),
        panels,
    }
}

/// Computes the fields and writes them (see [`write_fields`]).
pub fn write_all(
    out: &Path,
    demo: &Demonstration<2>,
    demo_name: &str,
    params: &FieldParams,
) -> Result<Vec<Field>, StudyError> {
    let f = fields(demo, params)?;
    std::fs::create_dir_all(out).map_err(|e| crate::io::IoError::new(out, e))?;
    write_fields(out, demo, demo_name, params, &f)?;
    Ok(f)
}

/// Writes field.csv, demo.csv, manifest.json, and the figures gp_vs_ggp (Fig. 3) and
/// time_belief (Fig. 5) as SVG and PNG into `out`.
pub fn write_fields(
    out: &Path,
    demo: &Demonstration<2>,
    demo_name: &str,
    params: &FieldParams,
    fields: &[Field],
) -> Result<(), StudyError> {
    csv::write(&out.join("field.csv"), &field_samples(fields))?;
    demo.write_csv(&out.join("demo.csv"))?;
    let about = serde_json::json!({
        "demonstration": demo_name,
        "demonstration_samples": demo.len(),
        "units": "lengths in the demonstration's unit; t_b in s; uncertainty is σ for GGP fields and the predictive variance for the GP",
    });
    crate::io::write_manifest_about(out, "vector_fields", params, Some(about))?;
    let fig3: Vec<&Field> = fields.iter().take(2).collect();
    figure(demo, &fig3, params, 2).write(out, "gp_vs_ggp")?;
    let fig5: Vec<&Field> = fields.iter().skip(2).collect();
    figure(demo, &fig5, params, 3).write(out, "time_belief")?;
    Ok(())
}

/// The study: the fields on the built-in letter B, in one unit.
pub struct VectorFields;

impl Study for VectorFields {
    type Config = FieldParams;
    type Context = ();
    type Fragment = Vec<Field>;

    fn name(&self) -> &'static str {
        "vector_fields"
    }

    fn config(&self, plan: &Plan) -> FieldParams {
        FieldParams {
            grid: if plan.quick { 15 } else { 25 },
            seed: plan.seed,
            ..FieldParams::default()
        }
    }

    fn units(&self, _config: &FieldParams) -> Vec<String> {
        vec!["fields".to_owned()]
    }

    fn unit_cost(&self) -> u32 {
        100
    }

    fn prepare(&self, _config: &FieldParams) -> Result<(), StudyError> {
        Ok(())
    }

    fn run_unit(
        &self,
        _context: &(),
        config: &FieldParams,
        _index: usize,
    ) -> Result<Vec<Field>, StudyError> {
        fields(&letters::letter_b(), config)
    }

    fn finish(
        &self,
        config: &FieldParams,
        fragments: Vec<Vec<Field>>,
        dir: &Path,
    ) -> Result<StudySummary, StudyError> {
        let fields: Vec<Field> = fragments.into_iter().flatten().collect();
        write_fields(dir, &letters::letter_b(), "builtin:B", config, &fields)?;
        Ok(StudySummary {
            rows: Vec::new(),
            figures: vec![
                FigureLink {
                    heading: "GP vs GGP (paper Fig. 3)".to_owned(),
                    alt: "GP vs GGP".to_owned(),
                    path: "vector_fields/gp_vs_ggp.png".to_owned(),
                },
                FigureLink {
                    heading: "Time-belief fields (paper Fig. 5)".to_owned(),
                    alt: "time belief".to_owned(),
                    path: "vector_fields/time_belief.png".to_owned(),
                },
            ],
        })
    }

    fn runs(&self, _config: &FieldParams, fragments: &[Vec<Field>]) -> Vec<RunRow> {
        fragments
            .iter()
            .flatten()
            .map(|f| {
                let n = f.samples.len().max(1) as f64;
                RunRow {
                    trial: None,
                    item: None,
                    label: f.name.clone(),
                    metrics: vec![(
                        "mean_uncertainty",
                        Metric::from(f.samples.iter().map(|s| s[4]).sum::<f64>() / n),
                    )],
                }
            })
            .collect()
    }

    fn headline(&self) -> &'static [&'static str] {
        &["mean_uncertainty"]
    }
}
