//! Numbers as text, one way only, so that equal runs give equal bytes.

/// `x` with `decimals` fixed decimals; a negative zero is written as zero ("-0.000" and
/// "0.000" are the same value).
pub fn fixed(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    if s.trim_start_matches('-')
        .bytes()
        .all(|b| b == b'0' || b == b'.')
    {
        s.trim_start_matches('-').to_owned()
    } else {
        s
    }
}

/// Six fixed decimals (µm, µs, mN): time series stay small and byte-identical across runs.
pub fn f6(x: f64) -> String {
    fixed(x, 6)
}

/// The shortest form that reads back exactly (for summaries).
pub fn exact(x: f64) -> String {
    format!("{x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_zero_and_rounding_are_written_one_way() {
        assert_eq!(f6(-1e-9), "0.000000");
        assert_eq!(f6(0.0), "0.000000");
        assert_eq!(f6(-0.25), "-0.250000");
        assert_eq!(fixed(-0.00004, 4), "0.0000");
        assert_eq!(exact(0.1), "0.1");
        assert_eq!(exact(0.1).parse::<f64>().unwrap(), 0.1);
    }
}
