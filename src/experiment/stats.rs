//! Summary statistics of repeated measurements.

/// Mean and sample standard deviation (n − 1); NaN for no values, a zero spread for one.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    if v.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let m = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (m, var.sqrt())
}

#[cfg(test)]
mod tests {
    #[test]
    fn sample_standard_deviation_divides_by_n_minus_one() {
        let (m, s) = super::mean_std(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        // Σ(x − m)² = 5, over n − 1 = 3.
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(super::mean_std(&[7.0]), (7.0, 0.0));
        assert!(super::mean_std(&[]).0.is_nan());
    }
}
