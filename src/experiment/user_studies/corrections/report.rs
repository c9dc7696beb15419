//! The corrections study's tables: `methods.csv` (one row per teacher × task × method, with the
//! teacher's abilities) and `strength.csv` (how the teachers' force limit relates to what
//! correcting took them: Pearson and Spearman correlations with p-values and Pearson's 95 %
//! interval, and the weaker and stronger halves), with the statistics behind them.

use super::outcome::{Abilities, Method, MethodOutcome, PairOutcome};
use crate::experiment::stats::{self, t_cdf, Z_975};
use crate::io::csv::Fixed;

/// One row of `methods.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodRow {
    /// The teacher.
    pub teacher: usize,
    /// The task's waypoints.
    pub waypoints: usize,
    /// The teacher's abilities.
    pub abilities: Abilities,
    /// The negative control: the original policy at the new start.
    pub control: (bool, f64, String),
    /// What the method gave.
    pub outcome: MethodOutcome,
}

crate::csv_record!(MethodRow as r {
    "teacher" => r.teacher,
    "waypoints" => r.waypoints,
    "method" => r.outcome.method.name(),
    "force_max_n" => Fixed(r.abilities.force_max_n, 3),
    "speed_factor" => Fixed(r.abilities.speed_factor, 4),
    "grip_stiffness_n_per_m" => Fixed(r.abilities.grip_stiffness_n_per_m, 1),
    "comfort_force_n" => r.abilities.comfort_force_n.map(|f| Fixed(f, 3)),
    "control_success" => r.control.0,
    "control_error_m" => Fixed(r.control.1, 4),
    "control_failures" => r.control.2.as_str(),
    "rounds" => r.outcome.rounds,
    "capped" => r.outcome.capped,
    "behaviours" => r.outcome.behaviours.as_str(),
    "hands_on_time_s" => Fixed(r.outcome.effort.engaged_s, 3),
    "touch_to_task_end_s" => Fixed(r.outcome.span_s, 3),
    "work_j" => Fixed(r.outcome.effort.work_j, 4),
    "peak_force_n" => Fixed(r.outcome.effort.peak_force_n, 3),
    "peak_at_force_limit" => at_limit(r.outcome.effort.peak_force_n, r.abilities.force_max_n),
    "force_time_ns" => Fixed(r.outcome.effort.impulse_ns, 3),
    "touched_path_m" => Fixed(r.outcome.effort.path_m, 4),
    "accepted" => r.outcome.accepted,
    "last_failures" => r.outcome.last_failures.as_str(),
    "executions" => r.outcome.executions.len(),
    "successes" => successes(&r.outcome),
    "final_error_mean_m" => mean_error(&r.outcome).map(|e| Fixed(e, 4)),
});

/// Whether a peak force is the hand's limit (within 0.1 %): then it says how strong the hand
/// is, not what the task took.
pub fn at_limit(peak_n: f64, limit_n: f64) -> bool {
    peak_n >= limit_n * (1.0 - 1e-3)
}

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
    /// Teachers left out because the measure is their limit itself (a peak at the limit).
    pub(super) excluded: usize,
    pub(super) weak: f64,
    pub(super) strong: f64,
}

crate::csv_record!(StrengthRow as r {
    "quantity" => r.quantity,
    "teachers" => r.c.n,
    "teachers_excluded_at_limit" => r.excluded,
    "pearson_r" => Fixed(r.c.pearson, 4),
    "pearson_p" => Fixed(r.c.pearson_p, 8),
    "pearson_ci_low" => Fixed(r.c.pearson_ci.0, 4),
    "pearson_ci_high" => Fixed(r.c.pearson_ci.1, 4),
    "spearman_rho" => Fixed(r.c.spearman, 4),
    "spearman_p" => Fixed(r.c.spearman_p, 8),
    "weaker_half_mean" => Fixed(r.weak, 4),
    "stronger_half_mean" => Fixed(r.strong, 4),
});

pub(super) fn method(o: &PairOutcome, m: Method) -> Option<&MethodOutcome> {
    o.methods.iter().find(|x| x.method == m)
}

/// Per teacher (in teacher order): force limit, and the mean of `f` over their pairs (None
/// where `f` is None for any of them).
fn per_teacher(
    outcomes: &[PairOutcome],
    f: impl Fn(&PairOutcome) -> Option<f64>,
) -> Vec<(f64, Option<f64>)> {
    let mut teachers: Vec<usize> = outcomes.iter().map(|o| o.teacher).collect();
    teachers.dedup();
    teachers
        .iter()
        .map(|&t| {
            let mine: Vec<&PairOutcome> = outcomes.iter().filter(|o| o.teacher == t).collect();
            let v: Option<Vec<f64>> = mine.iter().map(|o| f(o)).collect();
            let mean = v.map(|v| v.iter().sum::<f64>() / v.len() as f64);
            (mine[0].abilities.force_max_n, mean)
        })
        .collect()
}

/// A measure of one pair's correcting (None: not defined for it).
type PairMeasure = Box<dyn Fn(&PairOutcome) -> Option<f64>>;

/// The measures of correcting that `strength.csv` relates to the force limit. Only measures
/// of what happened: no ratio with the limit or with a quantity the limit sets (those would
/// correlate by their computation), and a peak force only where it stayed below the hand's
/// limit (at the limit it is the limit).
fn strength_measures() -> Vec<(&'static str, PairMeasure)> {
    let corr = |o: &PairOutcome| method(o, Method::Correct).cloned();
    vec![
        (
            "correction_rounds",
            Box::new(move |o| corr(o).map(|m| m.rounds as f64)),
        ),
        (
            "correction_hands_on_time_s",
            Box::new(move |o| corr(o).map(|m| m.effort.engaged_s)),
        ),
        (
            "correction_touch_to_task_end_s",
            Box::new(move |o| corr(o).map(|m| m.span_s)),
        ),
        (
            "correction_work_j",
            Box::new(move |o| corr(o).map(|m| m.effort.work_j)),
        ),
        (
            "correction_force_time_ns",
            Box::new(move |o| corr(o).map(|m| m.effort.impulse_ns)),
        ),
        (
            "correction_peak_force_below_limit_n",
            Box::new(move |o| {
                corr(o)
                    .filter(|m| !at_limit(m.effort.peak_force_n, o.abilities.force_max_n))
                    .map(|m| m.effort.peak_force_n)
            }),
        ),
        (
            "correction_success_rate",
            Box::new(move |o| corr(o).map(|m| success_rate(&m)).filter(|r| r.is_finite())),
        ),
    ]
}

pub(super) fn strength_rows(outcomes: &[PairOutcome]) -> Vec<StrengthRow> {
    strength_measures()
        .iter()
        .map(|(name, f)| {
            let all = per_teacher(outcomes, f);
            let excluded = all.iter().filter(|p| p.1.is_none()).count();
            let pts: Vec<(f64, f64)> = all.iter().filter_map(|&(x, y)| y.map(|y| (x, y))).collect();
            let (x, y): (Vec<f64>, Vec<f64>) = pts.iter().copied().unzip();
            let mut sorted: Vec<f64> = all.iter().map(|p| p.0).collect();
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
                excluded,
                weak: half(true),
                strong: half(false),
            }
        })
        .collect()
}
