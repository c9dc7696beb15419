//! The normalisation statistics lerobot reads (`meta/stats.json`, and per episode the
//! `stats/<key>/<stat>` columns of the episodes table), computed exactly: `min`, `max`,
//! `mean`, `std` (population, ddof 0), `count` and the quantiles `q01`, `q10`, `q50`, `q90`,
//! `q99` with numpy's default linear interpolation between order statistics. (lerobot's own
//! writer approximates the quantiles from histograms and averages them across episodes; an
//! exporter that holds every sample can do better.) The global statistics come from all
//! frames, never from the per-episode ones.
//!
//! Numbers are computed from the values as stored (float32 widened to f64), booleans as 0
//! and 1. Video features are per colour channel over every pixel of every frame, values
//! divided by 255, from a 256-bin histogram per channel, which gives the exact quantiles of
//! 8-bit data.

use super::dataset::{Column, Dataset, ImageHistogram};

/// The quantiles written, with their names.
pub const QUANTILES: [(&str, f64); 5] = [
    ("q01", 0.01),
    ("q10", 0.10),
    ("q50", 0.50),
    ("q90", 0.90),
    ("q99", 0.99),
];

/// Every statistic's name, in the order written.
pub const STAT_NAMES: [&str; 10] = [
    "min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99",
];

/// One feature's statistics: a value per entry (per channel for images).
#[derive(Debug, Clone, PartialEq)]
pub struct Stats {
    /// Smallest value.
    pub min: Vec<f64>,
    /// Largest value.
    pub max: Vec<f64>,
    /// Mean.
    pub mean: Vec<f64>,
    /// Population standard deviation.
    pub std: Vec<f64>,
    /// Frames counted.
    pub count: u64,
    /// The [`QUANTILES`], in order.
    pub quantiles: [Vec<f64>; 5],
    /// Whether these are an image's (written with shape 3 × 1 × 1).
    pub image: bool,
}

/// The `q` quantile of `sorted` (ascending, not empty): numpy's default ("linear"), the
/// order statistics at ⌊h⌋ and ⌊h⌋ + 1 blended by the fraction of h = (n − 1)·q.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    order_quantile(sorted.len() as u64, q, |k| sorted[k as usize])
}

/// The `q` quantile of `n` values whose k-th smallest is `at(k)`.
fn order_quantile(n: u64, q: f64, at: impl Fn(u64) -> f64) -> f64 {
    let h = (n.saturating_sub(1)) as f64 * q;
    let lo = h.floor() as u64;
    let frac = h - lo as f64;
    let a = at(lo);
    if frac == 0.0 || lo + 1 >= n {
        return a;
    }
    a + frac * (at(lo + 1) - a)
}

impl Stats {
    /// The statistics of `column` over frames `rows` (each entry separately).
    pub fn of_column(column: &Column, rows: std::ops::Range<usize>) -> Stats {
        let n = rows.len();
        let mut s = Stats::empty(column.len, n as u64, false);
        let mut sorted = vec![0.0; n];
        for d in 0..column.len {
            for (slot, r) in sorted.iter_mut().zip(rows.clone()) {
                *slot = column.values.get(r * column.len + d);
            }
            sorted.sort_by(f64::total_cmp);
            if n == 0 {
                continue;
            }
            let mean = sorted.iter().sum::<f64>() / n as f64;
            let var = sorted.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
            s.min[d] = sorted[0];
            s.max[d] = sorted[n - 1];
            s.mean[d] = mean;
            s.std[d] = var.sqrt();
            for (k, (_, q)) in QUANTILES.iter().enumerate() {
                s.quantiles[k][d] = quantile(&sorted, *q);
            }
        }
        s
    }

    fn empty(dims: usize, count: u64, image: bool) -> Stats {
        let z = vec![0.0; dims];
        Stats {
            min: z.clone(),
            max: z.clone(),
            mean: z.clone(),
            std: z.clone(),
            count,
            quantiles: [z.clone(), z.clone(), z.clone(), z.clone(), z],
            image,
        }
    }

    /// The values of statistic `name` (one of [`STAT_NAMES`]; `count` as a float).
    pub fn values(&self, name: &str) -> Vec<f64> {
        match name {
            "min" => self.min.clone(),
            "max" => self.max.clone(),
            "mean" => self.mean.clone(),
            "std" => self.std.clone(),
            "count" => vec![self.count as f64],
            _ => QUANTILES
                .iter()
                .position(|(n, _)| *n == name)
                .map(|k| self.quantiles[k].clone())
                .unwrap_or_default(),
        }
    }

    /// As `stats.json` holds it: each statistic a list (an image's as 3 × 1 × 1), `count` as
    /// `[N]`.
    pub fn to_json(&self) -> serde_json::Value {
        let mut map = serde_json::Map::new();
        for name in STAT_NAMES {
            let v = if name == "count" {
                serde_json::json!([self.count])
            } else if self.image {
                let nested: Vec<Vec<Vec<f64>>> = self
                    .values(name)
                    .into_iter()
                    .map(|x| vec![vec![x]])
                    .collect();
                serde_json::json!(nested)
            } else {
                serde_json::json!(self.values(name))
            };
            map.insert(name.to_owned(), v);
        }
        serde_json::Value::Object(map)
    }
}

impl ImageHistogram {
    /// The statistics of the pixel values / 255, per channel; `count` is the frames.
    pub fn stats(&self) -> Stats {
        let mut s = Stats::empty(3, self.frames, true);
        for c in 0..3 {
            let h = &self.counts[c];
            let n: u64 = h.iter().sum();
            if n == 0 {
                continue;
            }
            let value = |v: usize| v as f64 / 255.0;
            let mean = (0..256).map(|v| h[v] as f64 * value(v)).sum::<f64>() / n as f64;
            let var = (0..256)
                .map(|v| h[v] as f64 * (value(v) - mean).powi(2))
                .sum::<f64>()
                / n as f64;
            // The k-th smallest value: the bin where the running count passes k.
            let at = |k: u64| {
                let mut seen = 0;
                for (v, &count) in h.iter().enumerate() {
                    seen += count;
                    if seen > k {
                        return value(v);
                    }
                }
                1.0
            };
            s.min[c] = at(0);
            s.max[c] = at(n - 1);
            s.mean[c] = mean;
            s.std[c] = var.sqrt();
            for (k, (_, q)) in QUANTILES.iter().enumerate() {
                s.quantiles[k][c] = order_quantile(n, *q, at);
            }
        }
        s
    }
}

/// Every feature's statistics over frames `rows`, in the order of `columns`, then the
/// videos' from `histogram(video index)`.
fn stats_of(
    columns: &[Column],
    ds: &Dataset,
    rows: std::ops::Range<usize>,
    histogram: impl Fn(usize) -> ImageHistogram,
) -> Vec<(String, Stats)> {
    let mut out: Vec<(String, Stats)> = columns
        .iter()
        .map(|c| (c.key.clone(), Stats::of_column(c, rows.clone())))
        .collect();
    for (i, v) in ds.videos.iter().enumerate() {
        out.push((v.key.clone(), histogram(i).stats()));
    }
    out
}

/// Per episode, every feature's statistics (`columns` with the default ones).
pub(super) fn episode_stats(ds: &Dataset, columns: &[Column]) -> Vec<Vec<(String, Stats)>> {
    let mut from = 0;
    ds.episodes
        .iter()
        .enumerate()
        .map(|(e, ep)| {
            let rows = from..from + ep.length;
            from += ep.length;
            stats_of(columns, ds, rows, |v| ds.videos[v].histograms[e].clone())
        })
        .collect()
}

/// Every feature's statistics over all frames.
pub(super) fn global_stats(ds: &Dataset, columns: &[Column]) -> Vec<(String, Stats)> {
    stats_of(columns, ds, 0..ds.total_frames(), |v| {
        let mut all = ImageHistogram::default();
        for h in &ds.videos[v].histograms {
            all.merge(h);
        }
        all
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_order_statistics_as_numpy_does() {
        // numpy.quantile([1, 2, 3, 4], [0, .1, .5, .99, 1]) = [1, 1.3, 2.5, 3.97, 4].
        let x = [1.0, 2.0, 3.0, 4.0];
        for (q, want) in [(0.0, 1.0), (0.1, 1.3), (0.5, 2.5), (0.99, 3.97), (1.0, 4.0)] {
            assert!(
                (quantile(&x, q) - want).abs() < 1e-12,
                "q{q}: {}",
                quantile(&x, q)
            );
        }
        assert_eq!(quantile(&[7.0], 0.5), 7.0);
    }

    #[test]
    fn a_histogram_gives_the_statistics_of_its_pixels() {
        // Two frames of one pixel each: (0, 255, 51) and (255, 255, 102).
        let mut h = ImageHistogram::default();
        h.add_rgb(&[0, 255, 51]);
        h.add_rgb(&[255, 255, 102]);
        let s = h.stats();
        assert_eq!(s.count, 2);
        assert_eq!(
            (s.min[0], s.max[0], s.mean[0], s.std[0]),
            (0.0, 1.0, 0.5, 0.5)
        );
        assert_eq!((s.mean[1], s.std[1]), (1.0, 0.0));
        // Blue: 0.2 and 0.4; the median halfway, q10 a tenth of the way.
        assert!((s.quantiles[2][2] - 0.3).abs() < 1e-12);
        assert!((s.quantiles[1][2] - 0.22).abs() < 1e-12);
        let json = s.to_json();
        assert_eq!(json["mean"][0][0][0], 0.5);
        assert_eq!(json["count"][0], 2);
    }
}
