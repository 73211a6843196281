//! The tabular class: one free output per observation and action.

use super::class::FunctionClass;

/// `f_θ(o)_a = θ[o·w + a]`: a table, the memoriser every learner used before function classes.
///
/// With the log-loss and no regularisation its best fit puts `softmax(θ_o)` at the empirical
/// action frequencies of observation `o` (`proofs/function_classes.md`, part 1), so its greedy action is the
/// majority label (ties → the lowest index) and an unlabelled observation keeps the uniform
/// policy of `θ_o = 0` — the behaviour of the counting learner, as one case of the interface.
/// Initialisation is `θ = 0` for every seed.
#[derive(Debug, Clone, PartialEq)]
pub struct Tabular {
    n: usize,
    width: usize,
}

impl Tabular {
    /// A table over `n_observations` observations with `width` outputs each.
    pub fn new(n_observations: usize, width: usize) -> Tabular {
        Tabular {
            n: n_observations,
            width,
        }
    }
}

impl FunctionClass for Tabular {
    fn name(&self) -> &'static str {
        "tabular"
    }
    fn n_params(&self) -> usize {
        self.n * self.width
    }
    fn n_observations(&self) -> usize {
        self.n
    }
    fn width(&self) -> usize {
        self.width
    }
    fn init(&self, _seed: u64) -> Vec<f64> {
        vec![0.0; self.n_params()]
    }
    fn forward(&self, theta: &[f64], o: usize, out: &mut [f64]) {
        out.copy_from_slice(&theta[o * self.width..(o + 1) * self.width]);
    }
    fn backward(&self, _theta: &[f64], o: usize, upstream: &[f64], grad: &mut [f64]) {
        for (g, u) in grad[o * self.width..(o + 1) * self.width]
            .iter_mut()
            .zip(upstream)
        {
            *g += u;
        }
    }
}
