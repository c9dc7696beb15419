//! The full Gaussian-process baseline (paper eq. 1–2) for the GP-vs-GGP comparison: a dense
//! GP with a Cholesky factorisation (faer), regressing the demonstration's step x_{i+1} − x_i
//! from the position x_i. Far from the data its mean returns to the prior mean 0, and where
//! strokes overlap it averages them: the two behaviours the paper contrasts with the GGP.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};

use super::kdtree::dist2;
use super::kernel::Kernel;

/// Hyper-parameters of the baseline.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpParams {
    /// The kernel: the squared exponential (RBF), the paper's example of a distance-based
    /// kernel whose mean decays to the prior far from the data (§III-A).
    pub kernel: Kernel,
    /// Length scale, in the demonstration's unit.
    pub lambda: f64,
    /// Observation noise variance σ_n², which also regularises the factorisation.
    pub noise_var: f64,
}

impl Default for GpParams {
    fn default() -> GpParams {
        GpParams {
            kernel: Kernel::SqExp,
            lambda: 0.05,
            noise_var: 1e-2,
        }
    }
}

/// Why the baseline could not be fitted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpError {
    /// Fewer than two samples: there is no step to regress.
    #[error("a GP needs at least two samples")]
    TooFew,
    /// The Cholesky factorisation of K + σ_n² I failed.
    #[error("the kernel matrix is not positive definite; raise the noise variance")]
    NotPositiveDefinite,
}

/// A fitted GP over D-dimensional inputs with D-dimensional outputs.
#[derive(Debug, Clone)]
pub struct FullGp<const D: usize> {
    params: GpParams,
    inputs: Vec<[f64; D]>,
    /// α = (K + σ_n² I)⁻¹ Y, one column per output dimension.
    alpha: Mat<f64>,
    /// The Cholesky factor, for the predictive variance.
    llt: faer::linalg::solvers::Llt<f64>,
}

impl<const D: usize> FullGp<D> {
    /// Fits the GP to (x_i → x_{i+1} − x_i) over the demonstration `points`.
    pub fn fit_steps(points: &[[f64; D]], params: GpParams) -> Result<Self, GpError> {
        if points.len() < 2 {
            return Err(GpError::TooFew);
        }
        let inputs: Vec<[f64; D]> = points[..points.len() - 1].to_vec();
        let n = inputs.len();
        let k = Mat::<f64>::from_fn(n, n, |i, j| {
            let v = params
                .kernel
                .value(dist2(&inputs[i], &inputs[j]).sqrt(), params.lambda);
            if i == j {
                v + params.noise_var
            } else {
                v
            }
        });
        let llt = k
            .llt(Side::Lower)
            .map_err(|_| GpError::NotPositiveDefinite)?;
        let y = Mat::<f64>::from_fn(n, D, |i, d| points[i + 1][d] - points[i][d]);
        let alpha = llt.solve(&y);
        Ok(FullGp {
            params,
            inputs,
            alpha,
            llt,
        })
    }

    fn k_star(&self, x: &[f64; D]) -> Mat<f64> {
        Mat::<f64>::from_fn(self.inputs.len(), 1, |i, _| {
            self.params
                .kernel
                .value(dist2(x, &self.inputs[i]).sqrt(), self.params.lambda)
        })
    }

    /// Predictive mean of the step at `x`: k*ᵀ α.
    pub fn mean(&self, x: &[f64; D]) -> [f64; D] {
        let ks = self.k_star(x);
        let mut out = [0.0; D];
        for (d, o) in out.iter_mut().enumerate() {
            *o = (0..self.inputs.len())
                .map(|i| ks[(i, 0)] * self.alpha[(i, d)])
                .sum();
        }
        out
    }

    /// Predictive variance at `x`: k(x, x) − k*ᵀ (K + σ_n² I)⁻¹ k*.
    pub fn variance(&self, x: &[f64; D]) -> f64 {
        let ks = self.k_star(x);
        let v = self.llt.solve(&ks);
        let quad: f64 = (0..self.inputs.len()).map(|i| ks[(i, 0)] * v[(i, 0)]).sum();
        (1.0 - quad).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_the_steps_and_returns_to_zero_far_away() {
        let pts: Vec<[f64; 2]> = (0..40).map(|i| [i as f64 * 0.02, 0.0]).collect();
        let gp = FullGp::fit_steps(&pts, GpParams::default()).unwrap();
        let m = gp.mean(&[0.4, 0.0]);
        assert!((m[0] - 0.02).abs() < 1e-3 && m[1].abs() < 1e-9, "{m:?}");
        assert!(gp.variance(&[0.4, 0.0]) < 1e-2);
        // Ten length scales away the mean vanishes and the variance is the prior's.
        let far = gp.mean(&[0.4, 1.0]);
        assert!(far[0].abs() < 1e-9);
        assert!((gp.variance(&[0.4, 1.0]) - 1.0).abs() < 1e-9);
    }
}
