//! A sweep's figures: per headline metric, one panel per swept axis with the metric's mean
//! (or rate) and its 95 % interval against the axis, one line per level of a second axis,
//! pooled over the other axes and the seeds.

use std::path::Path;

use super::spec::{cell, Sweep};
use super::tables::{stat, Runs};
use crate::experiment::plot::{
    rate_color, Figure, FigureError, Layer, Panel, Rgb, BLACK, BLUE, GREEN, GREY, RED,
};

/// Line colours for the levels of the second axis.
const COLORS: [Rgb; 6] = [BLUE, RED, GREEN, BLACK, GREY, (200, 120, 20)];

/// The edges of the cells centred on `xs` (sorted or not): halfway to each neighbour, the
/// outer ones as far out as the nearest inner edge is in (a single value: ± 0.5).
fn cell_edges(xs: &[f64]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<f64> = xs.to_vec();
    sorted.sort_by(f64::total_cmp);
    xs.iter()
        .map(|&x| {
            let i = sorted.partition_point(|&v| v < x);
            let below = (i > 0).then(|| (x - sorted[i - 1]) / 2.0);
            let above = sorted.get(i + 1).map(|&v| (v - x) / 2.0);
            let (lo, hi) = match (below, above) {
                (Some(b), Some(a)) => (b, a),
                (Some(b), None) => (b, b),
                (None, Some(a)) => (a, a),
                (None, None) => (0.5, 0.5),
            };
            (x - lo, x + hi)
        })
        .collect()
}

/// The numbers of an axis's values, or their positions when they are not all numbers.
fn positions(values: &[toml::Value]) -> (Vec<f64>, bool) {
    let numeric: Option<Vec<f64>> = values
        .iter()
        .map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .collect();
    match numeric {
        Some(xs) => (xs, true),
        None => ((0..values.len()).map(|i| i as f64).collect(), false),
    }
}

/// For a sweep of exactly two axes, writes `<metric>_map.svg` and `.png` for every headline
/// rate: a heat map of the two axes, each cell coloured by its rate pooled over the seeds and
/// captioned with successes / executions and the Wilson 95 % interval.
pub fn write_maps(
    sweep: &Sweep,
    runs: &Runs<'_>,
    headline: &[&'static str],
    out: &Path,
) -> Result<(), FigureError> {
    // The two dimensions of the map: two grid axes, or one grid axis (the ordinate) and the
    // zipped axes, shown by the first of them (the abscissa; its values must tell the zipped
    // positions apart).
    let (a, b) = match (sweep.grid_axes, sweep.axes.len()) {
        (2, 2) => (0, 1),
        (1, n) if n >= 2 => (1, 0),
        _ => return Ok(()),
    };
    let (ax, ay) = (&sweep.axes[a], &sweep.axes[b]);
    let distinct = |vs: &[toml::Value]| vs.iter().enumerate().all(|(i, v)| !vs[..i].contains(v));
    if !distinct(&ax.values) || !distinct(&ay.values) {
        return Ok(());
    }
    let ((xs, x_num), (ys, y_num)) = (positions(&ax.values), positions(&ay.values));
    let (x_edges, y_edges) = (cell_edges(&xs), cell_edges(&ys));
    for metric in headline {
        let mut cells = Vec::new();
        for (i, xv) in ax.values.iter().enumerate() {
            for (j, yv) in ay.values.iter().enumerate() {
                let rows = runs
                    .iter()
                    .filter(|(v, _, _)| v.values[a].1 == *xv && v.values[b].1 == *yv)
                    .flat_map(|(_, _, r)| r);
                let Some(s) = stat(rows, metric) else {
                    continue;
                };
                if s.kind != "rate" {
                    continue;
                }
                let k = (s.mean * s.n as f64).round() as usize;
                let ci = s.ci.map_or(String::new(), |(lo, hi)| {
                    format!("\n[{:.0}–{:.0} %]", lo * 100.0, hi * 100.0)
                });
                let (x0, x1) = x_edges[i];
                let (y0, y1) = y_edges[j];
                cells.push((
                    (x0, x1, y0, y1),
                    rate_color(s.mean),
                    format!("{k}/{}{ci}", s.n),
                ));
            }
        }
        if cells.is_empty() {
            continue;
        }
        let span = |e: &[(f64, f64)]| {
            (
                e.iter().map(|p| p.0).fold(f64::INFINITY, f64::min),
                e.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max),
            )
        };
        let names = |axis: &super::spec::Axis, numeric: bool| {
            if numeric {
                axis.key.clone()
            } else {
                format!(
                    "{} (0…{}: {})",
                    axis.key,
                    axis.values.len() - 1,
                    axis.values.iter().map(cell).collect::<Vec<_>>().join(", ")
                )
            }
        };
        Figure {
            columns: 1,
            panel_size: (760, 520),
            panels: vec![Panel {
                title: format!(
                    "{metric}: successes / executions, Wilson 95 %, pooled over seeds {:?}",
                    sweep.spec.seeds
                ),
                x_label: names(ax, x_num),
                y_label: names(ay, y_num),
                x_range: span(&x_edges),
                y_range: span(&y_edges),
                layers: vec![Layer::Cells { cells }],
            }],
        }
        .write(out, &format!("{metric}_map"))?;
    }
    Ok(())
}

/// Writes `<metric>.svg` and `<metric>.png` for every headline metric into `out`.
pub fn write(
    sweep: &Sweep,
    runs: &Runs<'_>,
    headline: &[&'static str],
    out: &Path,
) -> Result<(), FigureError> {
    if sweep.axes.is_empty() {
        return Ok(());
    }
    for metric in headline {
        let mut panels = Vec::new();
        for (a, axis) in sweep.axes.iter().enumerate() {
            let (xs, numeric) = positions(&axis.values);
            let second = (0..sweep.axes.len()).find(|&b| b != a);
            let levels: Vec<Option<&toml::Value>> = match second {
                Some(b) => sweep.axes[b].values.iter().map(Some).collect(),
                None => vec![None],
            };
            let mut layers = Vec::new();
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for (l, level) in levels.iter().enumerate() {
                let mut mean = Vec::new();
                let (mut band_x, mut band_lo, mut band_hi) = (Vec::new(), Vec::new(), Vec::new());
                for (i, value) in axis.values.iter().enumerate() {
                    let rows = runs
                        .iter()
                        .filter(|(v, _, _)| {
                            v.values[a].1 == *value
                                && level
                                    .is_none_or(|lv| second.is_some_and(|b| v.values[b].1 == *lv))
                        })
                        .flat_map(|(_, _, r)| r);
                    let Some(s) = stat(rows, metric) else {
                        continue;
                    };
                    mean.push((xs[i], s.mean));
                    lo = lo.min(s.mean);
                    hi = hi.max(s.mean);
                    if let Some((a_lo, a_hi)) = s.ci {
                        band_x.push(xs[i]);
                        band_lo.push(a_lo);
                        band_hi.push(a_hi);
                        lo = lo.min(a_lo);
                        hi = hi.max(a_hi);
                    }
                }
                let color = COLORS[l % COLORS.len()];
                if band_x.len() > 1 {
                    layers.push(Layer::Band {
                        x: band_x,
                        lower: band_lo,
                        upper: band_hi,
                        color: (
                            (color.0 as u16 / 3 + 170) as u8,
                            (color.1 as u16 / 3 + 170) as u8,
                            (color.2 as u16 / 3 + 170) as u8,
                        ),
                    });
                }
                let label = match (second, level) {
                    (Some(b), Some(lv)) => Some(format!("{} = {}", sweep.axes[b].key, cell(lv))),
                    _ => None,
                };
                layers.push(Layer::Points {
                    points: mean.clone(),
                    color,
                    size: 3,
                    label: None,
                });
                layers.push(Layer::Line {
                    points: mean,
                    color,
                    width: 2,
                    dashed: false,
                    label,
                });
            }
            if !lo.is_finite() {
                (lo, hi) = (0.0, 1.0);
            }
            let pad = ((hi - lo) * 0.1).max(1e-6);
            let (x0, x1) = (
                xs.iter().copied().fold(f64::INFINITY, f64::min),
                xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            );
            let xpad = ((x1 - x0) * 0.05).max(0.5 * f64::from(u8::from(x1 == x0)));
            let names = if numeric {
                String::new()
            } else {
                format!(
                    " (0…{}: {})",
                    axis.values.len() - 1,
                    axis.values.iter().map(cell).collect::<Vec<_>>().join(", ")
                )
            };
            panels.push(Panel {
                title: format!("{metric} vs {}{names}", axis.key),
                x_label: axis.key.clone(),
                y_label: metric.to_string(),
                x_range: (x0 - xpad, x1 + xpad),
                y_range: (lo - pad, hi + pad),
                layers,
            });
        }
        Figure {
            columns: 1,
            panel_size: (760, 300),
            panels,
        }
        .write(out, metric)?;
    }
    Ok(())
}
