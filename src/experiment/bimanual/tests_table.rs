//! `tests.csv` of the user-study proxies: one row per statistical test a study reports, so that
//! a user plotting downstream reads t, df and p from a file instead of retyping them from the
//! README. Undefined values are empty cells; numbers have fixed decimals.

use std::path::Path;

use crate::io::csv::{self, Fixed};
use crate::io::IoError;

/// One statistical test as reported.
#[derive(Debug, Clone, PartialEq)]
pub struct TestRow {
    /// What is tested, e.g. `paired_t_teaching_time`.
    pub test: String,
    /// The hypothesis the one-sided p is for, in words (e.g. `teleoperation − kinesthetic > 0`).
    pub one_sided: String,
    /// The statistic's kind: `t`, `spearman_rho`, `pearson_r`, `sign`.
    pub statistic_name: &'static str,
    /// Its value.
    pub statistic: Option<f64>,
    /// Degrees of freedom.
    pub df: Option<f64>,
    /// One-sided p for the hypothesis above.
    pub p_one_sided: Option<f64>,
    /// Two-sided p.
    pub p_two_sided: Option<f64>,
    /// The effect size's kind: `cohen_dz`, `r`, `rho`, `share`.
    pub effect_name: &'static str,
    /// The effect size.
    pub effect: Option<f64>,
    /// What the interval is of (e.g. `mean_difference`), and its unit (`s`, `J`, empty).
    pub ci_of: &'static str,
    /// Its unit.
    pub ci_unit: &'static str,
    /// The 95 % interval's ends.
    pub ci: Option<(f64, f64)>,
    /// The sample size (pairs, or points).
    pub n: usize,
}

fn finite(v: Option<f64>) -> Option<f64> {
    v.filter(|x| x.is_finite())
}

crate::csv_record!(TestRow as r {
    "test" => r.test.as_str(),
    "one_sided_hypothesis" => r.one_sided.as_str(),
    "statistic_name" => r.statistic_name,
    "statistic" => finite(r.statistic).map(|v| Fixed(v, 4)),
    "df" => finite(r.df).map(|v| Fixed(v, 1)),
    "p_one_sided" => finite(r.p_one_sided).map(|v| Fixed(v, 8)),
    "p_two_sided" => finite(r.p_two_sided).map(|v| Fixed(v, 8)),
    "effect_name" => r.effect_name,
    "effect" => finite(r.effect).map(|v| Fixed(v, 4)),
    "ci_of" => r.ci_of,
    "ci_unit" => r.ci_unit,
    "ci_low_95" => r.ci.map(|c| c.0).filter(|x| x.is_finite()).map(|v| Fixed(v, 4)),
    "ci_high_95" => r.ci.map(|c| c.1).filter(|x| x.is_finite()).map(|v| Fixed(v, 4)),
    "n" => r.n,
});

/// Writes `dir/tests.csv`.
pub fn write(dir: &Path, rows: &[TestRow]) -> Result<(), IoError> {
    csv::write(&dir.join("tests.csv"), rows)
}
