//! The interface every function class implements.

use crate::error::{Error, Result};

/// A parameterised function `f_θ(o) ∈ ℝ^w` of an observation `o`, with its parameters `θ` as one
/// flat vector and its exact reverse-mode derivative.
///
/// A policy reads the `w = A` outputs as logits (`π_θ(a | o) = softmax(f_θ(o))_a`); a reward or
/// value model has `w = 1`. Implementations are deterministic and allocation-free in
/// [`forward`](FunctionClass::forward) where they can be; `backward` may recompute the forward
/// pass.
pub trait FunctionClass: std::fmt::Debug + Send + Sync {
    /// The class's name as written to files (`"tabular"`, `"linear"`, `"mlp"`).
    fn name(&self) -> &'static str;
    /// Number of parameters `p = dim θ`.
    fn n_params(&self) -> usize;
    /// Number of observations the class is defined on.
    fn n_observations(&self) -> usize;
    /// Outputs per observation `w`.
    fn width(&self) -> usize;
    /// Initial parameters, a function of `seed` only.
    fn init(&self, seed: u64) -> Vec<f64>;
    /// Writes `f_θ(o)` into `out` (`w` entries).
    fn forward(&self, theta: &[f64], o: usize, out: &mut [f64]);
    /// Adds `(∂f_θ(o)/∂θ)ᵀ · upstream` to `grad` (`upstream`: `w` entries, `grad`: `p`).
    fn backward(&self, theta: &[f64], o: usize, upstream: &[f64], grad: &mut [f64]);

    /// Checks a parameter vector: length `p`, every entry finite.
    fn check_params(&self, theta: &[f64]) -> Result<()> {
        if theta.len() != self.n_params() {
            return Err(Error::Shape {
                what: "parameters",
                expected: self.n_params(),
                found: theta.len(),
            });
        }
        crate::error::ensure_finite(theta, "parameters")
    }
}

/// `softmax(z)` into `out`, computed with the maximum subtracted (no overflow for any finite
/// `z`); returns `log Σ exp z`.
pub fn softmax(z: &[f64], out: &mut [f64]) -> f64 {
    let m = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut sum = 0.0;
    for (o, &v) in out.iter_mut().zip(z) {
        *o = (v - m).exp();
        sum += *o;
    }
    for o in out.iter_mut() {
        *o /= sum;
    }
    m + sum.ln()
}
