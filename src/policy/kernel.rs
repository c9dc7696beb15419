//! Kernels of the GGP and the GP baseline, written as costs c = −ln k so that the most
//! correlated node is the one of least cost, without evaluating exponentials in the search.

/// A stationary kernel k(a, b) = f(|a − b| / λ) with f(0) = 1 (normalised), so that the GGP's
/// σ = 1 − k_max lies in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kernel {
    /// k = exp(−|a − b| / λ): the paper's and the authors' choice.
    NegExp,
    /// k = exp(−|a − b|² / (2λ²)).
    SqExp,
}

impl Kernel {
    /// −ln k for a distance `d` ≥ 0 and length scale `lambda` > 0. Monotone in `d`.
    #[inline]
    pub fn cost(self, d: f64, lambda: f64) -> f64 {
        match self {
            Kernel::NegExp => d / lambda,
            Kernel::SqExp => {
                let r = d / lambda;
                0.5 * r * r
            }
        }
    }

    /// The same cost from a squared distance, avoiding a square root where possible.
    #[inline]
    pub fn cost_sq(self, d2: f64, lambda: f64) -> f64 {
        match self {
            Kernel::NegExp => d2.sqrt() / lambda,
            Kernel::SqExp => 0.5 * d2 / (lambda * lambda),
        }
    }

    /// k(d).
    pub fn value(self, d: f64, lambda: f64) -> f64 {
        (-self.cost(d, lambda)).exp()
    }

    /// σ at distance λ: the uncertainty threshold σ_th of eq. 15 (1 − e⁻¹ for NegExp,
    /// 1 − e^{−1/2} for SqExp).
    pub fn sigma_threshold(self) -> f64 {
        1.0 - self.value(1.0, 1.0)
    }
}

/// A name that is not one of the accepted choices.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} {name:?}: expected {expected}")]
pub struct UnknownChoice {
    /// What was being named (kernel, state).
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The accepted names.
    pub expected: &'static str,
}

impl std::str::FromStr for Kernel {
    type Err = UnknownChoice;
    fn from_str(s: &str) -> Result<Kernel, UnknownChoice> {
        match s {
            "neg-exp" | "negexp" | "exponential" => Ok(Kernel::NegExp),
            "sq-exp" | "sqexp" | "rbf" => Ok(Kernel::SqExp),
            other => Err(UnknownChoice {
                what: "kernel",
                name: other.to_owned(),
                expected: "neg-exp or sq-exp",
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_are_sigma_at_one_length_scale() {
        assert!((Kernel::NegExp.sigma_threshold() - (1.0 - (-1f64).exp())).abs() < 1e-15);
        assert!((Kernel::SqExp.sigma_threshold() - (1.0 - (-0.5f64).exp())).abs() < 1e-15);
        for k in [Kernel::NegExp, Kernel::SqExp] {
            assert_eq!(k.value(0.0, 0.05), 1.0);
            assert!((k.cost(0.03, 0.05) - k.cost_sq(0.03 * 0.03, 0.05)).abs() < 1e-12);
        }
    }
}
