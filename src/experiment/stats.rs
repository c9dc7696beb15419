//! Summary statistics of repeated measurements: mean and sample standard deviation, the
//! Student-t 95 % confidence interval of a mean, and the Wilson score interval of a success
//! rate (Wilson 1927), for the tables of sweeps.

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

/// ln Γ(x) for x > 0, by the Lanczos approximation (g = 7, 9 terms; relative error below
/// 1e-15 for the arguments used here).
fn ln_gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x) Γ(1 − x) = π / sin(πx).
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// The regularised incomplete beta function I_x(a, b), by its continued fraction evaluated
/// with the modified Lentz method (the fraction converges fast for x < (a + 1) / (a + b + 2);
/// otherwise the symmetry I_x(a, b) = 1 − I_{1−x}(b, a) is used).
fn incomplete_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - incomplete_beta(1.0 - x, b, a);
    }
    let front =
        (ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln()).exp() / a;
    const TINY: f64 = 1e-300;
    let (mut c, mut d) = (1.0, 1.0 - (a + b) * x / (a + 1.0));
    if d.abs() < TINY {
        d = TINY;
    }
    d = 1.0 / d;
    let mut f = d;
    for m in 1..300 {
        let m = m as f64;
        // The even and odd coefficients of the fraction.
        for coef in [
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m)),
            -(a + m) * (a + b + m) * x / ((a + 2.0 * m) * (a + 2.0 * m + 1.0)),
        ] {
            d = 1.0 + coef * d;
            if d.abs() < TINY {
                d = TINY;
            }
            c = 1.0 + coef / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            f *= c * d;
        }
        if (c * d - 1.0).abs() < 1e-16 {
            break;
        }
    }
    front * f
}

/// The Student-t distribution's CDF with `df` degrees of freedom.
pub fn t_cdf(t: f64, df: f64) -> f64 {
    let x = df / (df + t * t);
    let tail = 0.5 * incomplete_beta(x, df / 2.0, 0.5);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// The Student-t quantile: the t with P(T ≤ t) = `p`, `df` degrees of freedom (bisection on
/// the CDF to 1e-12).
pub fn t_quantile(p: f64, df: f64) -> f64 {
    let (mut lo, mut hi) = (-1e3, 1e3);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if t_cdf(mid, df) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The two-sided 95 % confidence interval of the mean of `v` from the Student-t distribution
/// with n − 1 degrees of freedom; None for fewer than two values.
pub fn t_interval_95(v: &[f64]) -> Option<(f64, f64)> {
    if v.len() < 2 {
        return None;
    }
    let (m, s) = mean_std(v);
    let half = t_quantile(0.975, (v.len() - 1) as f64) * s / (v.len() as f64).sqrt();
    Some((m - half, m + half))
}

/// z of the standard normal's 97.5 % quantile.
pub const Z_975: f64 = 1.959_963_984_540_054;

/// The Wilson score 95 % interval of a success rate: `k` successes in `n` trials.
pub fn wilson_95(k: usize, n: usize) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let (n, p, z) = (n as f64, k as f64 / n as f64, Z_975);
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_standard_deviation_divides_by_n_minus_one() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, 2.5);
        // Σ(x − m)² = 5, over n − 1 = 3.
        assert!((s - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(mean_std(&[7.0]), (7.0, 0.0));
        assert!(mean_std(&[]).0.is_nan());
    }

    #[test]
    fn t_quantiles_match_the_published_table() {
        // Two-sided 95 % critical values of Student's t (any statistics table).
        for (df, t) in [
            (1.0, 12.7062),
            (2.0, 4.3027),
            (4.0, 2.7764),
            (9.0, 2.2622),
            (24.0, 2.0639),
            (100.0, 1.9840),
        ] {
            let q = t_quantile(0.975, df);
            assert!((q - t).abs() < 5e-4, "df {df}: {q} vs {t}");
        }
        // Symmetric, and the median is 0.
        assert!((t_cdf(0.0, 5.0) - 0.5).abs() < 1e-12);
        assert!((t_cdf(-2.0, 5.0) + t_cdf(2.0, 5.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_t_interval_covers_the_mean_by_t_times_the_standard_error() {
        let v = [1.0, 2.0, 3.0, 4.0, 5.0];
        let (lo, hi) = t_interval_95(&v).unwrap();
        // s = √2.5, se = s/√5 = 0.7071; t(0.975, 4) = 2.7764.
        assert!(
            (hi - 3.0 - 2.7764 * std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-3
                && (lo + hi - 6.0).abs() < 1e-12
        );
        assert!(t_interval_95(&[1.0]).is_none());
    }

    #[test]
    fn wilson_intervals_match_worked_values() {
        // 25 of 25: (0.8668, 1); 21 of 25: (0.6531, 0.9360); 0 of 10: (0, 0.2775).
        let (lo, hi) = wilson_95(25, 25).unwrap();
        assert!(
            (lo - 0.8668).abs() < 1e-3 && (hi - 1.0).abs() < 1e-12,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_95(21, 25).unwrap();
        assert!(
            (lo - 0.6531).abs() < 1e-3 && (hi - 0.9360).abs() < 1e-3,
            "{lo} {hi}"
        );
        let (lo, hi) = wilson_95(0, 10).unwrap();
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 1e-3, "{lo} {hi}");
        assert!(wilson_95(0, 0).is_none());
    }
}
