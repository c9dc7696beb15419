//! The corrections study's `tests.csv`: per measure of effort, correcting against
//! re-demonstrating pair by pair (a paired t-test on re-demonstrating − correcting, and a sign
//! test on which was cheaper), and the force-limit correlations of `strength.csv` (Pearson and
//! Spearman). The pairs of one teacher share that teacher, so the tests' independence is an
//! approximation (stated in the README row).

use super::outcome::{Method, MethodOutcome, PairOutcome};
use super::report::{method, StrengthRow};
use crate::experiment::bimanual::tests_table::TestRow;
use crate::experiment::stats::{t_quantile, wilson_95};
use crate::experiment::user_studies::teleop::paired_t_test;

/// A measure of effort of one method in one pair, with its name and unit.
pub struct Measure {
    /// Its name in `tests.csv` and the README.
    pub name: &'static str,
    /// Its unit.
    pub unit: &'static str,
    /// Its value.
    pub of: fn(&MethodOutcome) -> f64,
}

/// The measures compared: hands-on time, time from first touch to the task's end, work,
/// force–time, peak force.
pub const MEASURES: [Measure; 5] = [
    Measure {
        name: "hands_on_time",
        unit: "s",
        of: |m| m.effort.engaged_s,
    },
    Measure {
        name: "touch_to_task_end_time",
        unit: "s",
        of: |m| m.span_s,
    },
    Measure {
        name: "work",
        unit: "J",
        of: |m| m.effort.work_j,
    },
    Measure {
        name: "force_time",
        unit: "N*s",
        of: |m| m.effort.impulse_ns,
    },
    Measure {
        name: "peak_force",
        unit: "N",
        of: |m| m.effort.peak_force_n,
    },
];

/// Per pair with both methods: (correcting, re-demonstrating) of `f`.
pub fn pairs(outcomes: &[&PairOutcome], f: fn(&MethodOutcome) -> f64) -> Vec<(f64, f64)> {
    outcomes
        .iter()
        .filter_map(
            |o| match (method(o, Method::Correct), method(o, Method::Redemonstrate)) {
                (Some(c), Some(r)) => Some((f(c), f(r))),
                _ => None,
            },
        )
        .collect()
}

/// P(X ≥ k) for X ~ Binomial(n, 1/2).
pub fn binomial_upper(k: usize, n: usize) -> f64 {
    // Σ_{j ≥ k} C(n, j) / 2^n, by the recurrence C(n, j+1) = C(n, j)(n − j)/(j + 1).
    let mut c = 1.0f64;
    let mut total = 0.0;
    for j in 0..=n {
        if j >= k {
            total += c;
        }
        c = c * (n - j) as f64 / (j + 1) as f64;
    }
    total / 2f64.powi(n as i32)
}

/// The two rows of one measure: the paired t-test of re-demonstrating − correcting, and the
/// sign test of "correcting cheaper".
pub fn comparison_rows(outcomes: &[&PairOutcome], m: &Measure) -> [TestRow; 2] {
    let p = pairs(outcomes, m.of);
    let (c, r): (Vec<f64>, Vec<f64>) = p.iter().copied().unzip();
    let t = paired_t_test(&r, &c);
    let ci = t.map(|t| {
        let half = t_quantile(0.975, t.df) * t.sd_diff / (t.n as f64).sqrt();
        (t.mean_diff - half, t.mean_diff + half)
    });
    let n = p.len();
    let cheaper = p.iter().filter(|(c, r)| c < r).count();
    let dearer = p.iter().filter(|(c, r)| c > r).count();
    let ties = n - cheaper - dearer;
    // The sign test leaves ties out.
    let m_n = n - ties;
    let upper = binomial_upper(cheaper, m_n);
    let lower = binomial_upper(dearer, m_n);
    let hyp = format!(
        "re-demonstrating - correcting > 0 (correcting cheaper in {})",
        m.name
    );
    [
        TestRow {
            test: format!("paired_t_{}", m.name),
            one_sided: hyp.clone(),
            statistic_name: "t",
            statistic: t.map(|t| t.t),
            df: t.map(|t| t.df),
            p_one_sided: t.map(|t| t.p_one_sided),
            p_two_sided: t.map(|t| t.p_two_sided),
            effect_name: "cohen_dz",
            effect: t.map(|t| t.mean_diff / t.sd_diff),
            ci_of: "mean_difference",
            ci_unit: m.unit,
            ci,
            n,
        },
        TestRow {
            test: format!("sign_{}", m.name),
            one_sided: hyp,
            statistic_name: "pairs_correcting_cheaper",
            statistic: Some(cheaper as f64),
            df: None,
            p_one_sided: (m_n > 0).then_some(upper),
            p_two_sided: (m_n > 0).then(|| (2.0 * upper.min(lower)).min(1.0)),
            effect_name: "share_correcting_cheaper",
            effect: (m_n > 0).then(|| cheaper as f64 / m_n as f64),
            ci_of: "share_wilson",
            ci_unit: "",
            ci: wilson_95(cheaper, m_n),
            n: m_n,
        },
    ]
}

/// The two rows of one force-limit correlation (Pearson, Spearman); the one-sided p is for a
/// positive relation.
pub(super) fn correlation_rows(s: &StrengthRow) -> [TestRow; 2] {
    let c = &s.c;
    let df = (c.n >= 3).then(|| (c.n - 2) as f64);
    let one = |r: f64, p: f64| {
        // The t approximation is symmetric: halve the two-sided p on the side of r.
        if r.is_finite() && p.is_finite() {
            Some(if r > 0.0 { p / 2.0 } else { 1.0 - p / 2.0 })
        } else {
            None
        }
    };
    let some = |v: f64| v.is_finite().then_some(v);
    [
        TestRow {
            test: format!("pearson_force_limit_vs_{}", s.quantity),
            one_sided: "r > 0".to_owned(),
            statistic_name: "pearson_r",
            statistic: some(c.pearson),
            df,
            p_one_sided: one(c.pearson, c.pearson_p),
            p_two_sided: some(c.pearson_p),
            effect_name: "r",
            effect: some(c.pearson),
            ci_of: "r_fisher_z",
            ci_unit: "",
            ci: (c.pearson_ci.0.is_finite()).then_some(c.pearson_ci),
            n: c.n,
        },
        TestRow {
            test: format!("spearman_force_limit_vs_{}", s.quantity),
            one_sided: "rho > 0".to_owned(),
            statistic_name: "spearman_rho",
            statistic: some(c.spearman),
            df,
            p_one_sided: one(c.spearman, c.spearman_p),
            p_two_sided: some(c.spearman_p),
            effect_name: "rho",
            effect: some(c.spearman),
            ci_of: "",
            ci_unit: "",
            ci: None,
            n: c.n,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::binomial_upper;

    #[test]
    fn the_binomial_tail_is_the_count_of_subsets() {
        // n = 4: C(4, 3) + C(4, 4) = 5 of 16.
        assert!((binomial_upper(3, 4) - 5.0 / 16.0).abs() < 1e-15);
        assert_eq!(binomial_upper(0, 7), 1.0);
        assert!((binomial_upper(7, 7) - 1.0 / 128.0).abs() < 1e-15);
    }
}
