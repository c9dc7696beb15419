//! The corrections study's tables: `methods.csv` (one row per teacher × task × method, with the
//! teacher's abilities) and `strength.csv` (how the teachers' force limit relates to what
//! correcting took them: Pearson and Spearman correlations with p-values and Pearson's 95 %
//! interval, and the weaker and stronger halves), with the statistics behind them.

use super::{Method, MethodOutcome, PairOutcome};
use crate::experiment::stats::{self, t_cdf, Z_975};

/// One row of `methods.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodRow {
    /// The teacher.
    pub teacher: usize,
    /// The task's waypoints.
    pub waypoints: usize,
    /// The teacher's abilities.
    pub abilities: super::Abilities,
    /// The negative control: the original policy at the new start.
    pub control: (bool, f64, String),
    /// What the method gave.
    pub outcome: MethodOutcome,
}

crate::csv_record!(MethodRow as r {
    "teacher" => r.teacher,
    "waypoints" => r.waypoints,
    "method" => r.outcome.method.name(),
    "force_max_n" => r.abilities.force_max_n,
    "speed_factor" => r.abilities.speed_factor,
    "grip_stiffness_n_per_m" => r.abilities.grip_stiffness_n_per_m,
    "control_success" => r.control.0,
    "control_error_m" => r.control.1,
    "control_failures" => r.control.2.as_str(),
    "rounds" => r.outcome.rounds,
    "capped" => r.outcome.capped,
    "behaviours" => r.outcome.behaviours.as_str(),
    "teaching_time_s" => r.outcome.effort.engaged_s,
    "work_j" => r.outcome.effort.work_j,
    "peak_force_n" => r.outcome.effort.peak_force_n,
    "force_time_ns" => r.outcome.effort.impulse_ns,
    "touched_path_m" => r.outcome.effort.path_m,
    "accepted" => r.outcome.accepted,
    "last_failures" => r.outcome.last_failures.as_str(),
    "executions" => r.outcome.executions.len(),
    "successes" => successes(&r.outcome),
    "final_error_mean_m" => mean_error(&r.outcome),
});

pub(super) fn successes(m: &MethodOutcome) -> usize {
    m.executions.iter().filter(|e| e.0).count()
}

fn mean_error(m: &MethodOutcome) -> Option<f64> {
    let e: Vec<f64> = m.executions.iter().map(|e| e.1).collect();
    (!e.is_empty()).then(|| stats::mean_std(&e).0)
}

/// The share of a method's executions that succeeded (NaN: none were run).
pub fn success_rate(m: &MethodOutcome) -> f64 {
    successes(m) as f64 / m.executions.len() as f64
}

/// A correlation of two samples and its test.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correlation {
    /// Pearson's r.
    pub pearson: f64,
    /// Its two-sided p-value (t-test with n − 2 degrees of freedom).
    pub pearson_p: f64,
    /// Its 95 % interval (Fisher's z).
    pub pearson_ci: (f64, f64),
    /// Spearman's ρ (Pearson's r of the mid-ranks).
    pub spearman: f64,
    /// Its two-sided p-value (the same t approximation).
    pub spearman_p: f64,
    /// The sample size.
    pub n: usize,
}

fn pearson(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
    if sxx <= 0.0 || syy <= 0.0 {
        return f64::NAN;
    }
    sxy / (sxx * syy).sqrt()
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        for &k in &idx[i..=j] {
            r[k] = (i + j) as f64 / 2.0 + 1.0;
        }
        i = j + 1;
    }
    r
}

fn p_of(r: f64, n: usize) -> f64 {
    if n < 3 || r.is_nan() {
        return f64::NAN;
    }
    if r.abs() >= 1.0 {
        return 0.0;
    }
    let t = r * ((n - 2) as f64 / (1.0 - r * r)).sqrt();
    2.0 * (1.0 - t_cdf(t.abs(), (n - 2) as f64))
}

/// The correlation of `x` and `y` (same length), with its tests; NaN where undefined (fewer
/// than three points, or a constant sample).
pub fn correlation(x: &[f64], y: &[f64]) -> Correlation {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let r = pearson(x, y);
    let ci = if n > 3 && r.abs() < 1.0 {
        let z = r.atanh();
        let h = Z_975 / ((n - 3) as f64).sqrt();
        ((z - h).tanh(), (z + h).tanh())
    } else {
        (f64::NAN, f64::NAN)
    };
    let rho = pearson(&ranks(x), &ranks(y));
    Correlation {
        pearson: r,
        pearson_p: p_of(r, n),
        pearson_ci: ci,
        spearman: rho,
        spearman_p: p_of(rho, n),
        n,
    }
}

/// One row of `strength.csv`: a measure of correcting, per teacher (mean over their tasks),
/// against their force limit.
pub(super) struct StrengthRow {
    pub(super) quantity: &'static str,
    pub(super) c: Correlation,
    pub(super) weak: f64,
    pub(super) strong: f64,
}

crate::csv_record!(StrengthRow as r {
    "quantity" => r.quantity,
    "teachers" => r.c.n,
    "pearson_r" => r.c.pearson,
    "pearson_p" => r.c.pearson_p,
    "pearson_ci_low" => r.c.pearson_ci.0,
    "pearson_ci_high" => r.c.pearson_ci.1,
    "spearman_rho" => r.c.spearman,
    "spearman_p" => r.c.spearman_p,
    "weaker_half_mean" => r.weak,
    "stronger_half_mean" => r.strong,
});

pub(super) fn method<'a>(o: &'a PairOutcome, m: Method) -> Option<&'a MethodOutcome> {
    o.methods.iter().find(|x| x.method == m)
}

/// Per teacher (in teacher order): force limit, and the mean of `f` over their pairs.
fn per_teacher(outcomes: &[PairOutcome], f: impl Fn(&PairOutcome) -> f64) -> Vec<(f64, f64)> {
    let mut teachers: Vec<usize> = outcomes.iter().map(|o| o.teacher).collect();
    teachers.dedup();
    teachers
        .iter()
        .map(|&t| {
            let mine: Vec<&PairOutcome> = outcomes.iter().filter(|o| o.teacher == t).collect();
            let v = mine.iter().map(|o| f(o)).sum::<f64>() / mine.len() as f64;
            (mine[0].abilities.force_max_n, v)
        })
        .collect()
}

pub(super) fn strength_rows(outcomes: &[PairOutcome]) -> Vec<StrengthRow> {
    let corr = |o: &PairOutcome| method(o, Method::Correct).cloned();
    let quantities: [(&'static str, Box<dyn Fn(&PairOutcome) -> f64>); 8] = [
        (
            "correction_rounds",
            Box::new(move |o| corr(o).map_or(f64::NAN, |m| m.rounds as f64)),
        ),
        (
            "correction_time_s",
            Box::new(move |o| corr(o).map_or(f64::NAN, |m| m.effort.engaged_s)),
        ),
        (
            "correction_work_j",
            Box::new(move |o| corr(o).map_or(f64::NAN, |m| m.effort.work_j)),
        ),
        (
            "correction_peak_force_n",
            Box::new(move |o| corr(o).map_or(f64::NAN, |m| m.effort.peak_force_n)),
        ),
        (
            "correction_strength_share",
            Box::new(move |o| {
                corr(o).map_or(f64::NAN, |m| {
                    m.effort.peak_force_n / o.abilities.force_max_n
                })
            }),
        ),
        (
            "correction_force_time_ns",
            Box::new(move |o| corr(o).map_or(f64::NAN, |m| m.effort.impulse_ns)),
        ),
        (
            "correction_success_rate",
            Box::new(move |o| corr(o).map_or(f64::NAN, |m| success_rate(&m))),
        ),
        (
            "correction_over_redemo_work",
            Box::new(move |o| match (corr(o), method(o, Method::Redemonstrate)) {
                (Some(c), Some(r)) => c.effort.work_j / r.effort.work_j,
                _ => f64::NAN,
            }),
        ),
    ];
    quantities
        .iter()
        .map(|(name, f)| {
            let pts = per_teacher(outcomes, f);
            let (x, y): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
            let mut sorted = x.clone();
            sorted.sort_by(f64::total_cmp);
            let median = if sorted.is_empty() {
                f64::NAN
            } else {
                let n = sorted.len();
                0.5 * (sorted[(n - 1) / 2] + sorted[n / 2])
            };
            let half = |weak: bool| {
                let v: Vec<f64> = pts
                    .iter()
                    .filter(|(fx, _)| (*fx < median) == weak)
                    .map(|p| p.1)
                    .collect();
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            };
            StrengthRow {
                quantity: name,
                c: correlation(&x, &y),
                weak: half(true),
                strong: half(false),
            }
        })
        .collect()
}
