//! The paired t-test on teaching time.

use crate::experiment::stats::t_cdf;

/// A paired t-test of `a` against `b` (a one-sample t-test on the differences a − b).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairedT {
    /// Pairs.
    pub n: usize,
    /// Mean difference a − b.
    pub mean_diff: f64,
    /// Sample standard deviation of the differences (n − 1 in the denominator).
    pub sd_diff: f64,
    /// t = mean / (sd / √n).
    pub t: f64,
    /// Degrees of freedom, n − 1.
    pub df: f64,
    /// One-sided p for "a is larger than b": P(T ≥ t).
    pub p_one_sided: f64,
    /// Two-sided p: P(|T| ≥ |t|).
    pub p_two_sided: f64,
}

/// The paired t-test of `a` against `b`; None with fewer than two pairs, lengths that differ,
/// or differences that do not vary.
pub fn paired_t_test(a: &[f64], b: &[f64]) -> Option<PairedT> {
    if a.len() != b.len() || a.len() < 2 {
        return None;
    }
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let n = d.len();
    let mean = d.iter().sum::<f64>() / n as f64;
    let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let sd = var.sqrt();
    if !(sd > 0.0 && sd.is_finite()) {
        return None;
    }
    let t = mean / (sd / (n as f64).sqrt());
    let df = (n - 1) as f64;
    let cdf = t_cdf(t, df);
    Some(PairedT {
        n,
        mean_diff: mean,
        sd_diff: sd,
        t,
        df,
        p_one_sided: 1.0 - cdf,
        p_two_sided: (2.0 * cdf.min(1.0 - cdf)).min(1.0),
    })
}
