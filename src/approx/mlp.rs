//! A small multilayer perceptron: one or two hidden layers, tanh or ReLU.

use std::sync::Arc;

use super::class::FunctionClass;
use super::features::ObservationFeatures;
use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The hidden layers' nonlinearity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Activation {
    /// `tanh z` (derivative `1 − tanh² z`).
    #[default]
    Tanh,
    /// `max(z, 0)` (derivative 1 for `z > 0`, else 0 — the subgradient 0 at the kink).
    Relu,
}

impl Activation {
    fn apply(self, z: f64) -> f64 {
        match self {
            Activation::Tanh => z.tanh(),
            Activation::Relu => z.max(0.0),
        }
    }
    /// The derivative at the pre-activation whose image is `h`.
    fn derivative_from_output(self, h: f64) -> f64 {
        match self {
            Activation::Tanh => 1.0 - h * h,
            Activation::Relu => {
                if h > 0.0 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }
}

/// `f_θ(o) = W_L σ(… σ(W_1 φ(o) + b_1) …) + b_L`: `φ(o) ∈ ℝ^d`, hidden widths `h_1[, h_2]`, a
/// linear output layer of width `w` (logits for a softmax head, `w = 1` for a scalar head).
///
/// Parameters, flat: for each layer `W` (row-major, `out × in`) then `b`. Initialisation:
/// Glorot-uniform weights `U(±√(6/(in + out)))` from a seeded ChaCha8 stream, zero biases.
/// Cost per observation: `O(Σ in·out)` forward and twice that backward.
#[derive(Debug, Clone)]
pub struct Mlp {
    features: Arc<ObservationFeatures>,
    sizes: Vec<usize>,
    activation: Activation,
}

impl Mlp {
    /// An MLP over `features` with the given hidden widths (one or two layers, each ≥ 1) and
    /// `width` outputs.
    pub fn new(
        features: Arc<ObservationFeatures>,
        hidden: &[usize],
        width: usize,
        activation: Activation,
    ) -> Result<Mlp> {
        if hidden.is_empty() || hidden.len() > 2 {
            return Err(Error::setting(
                "hidden",
                format!(
                    "one or two hidden layers are supported, got {}",
                    hidden.len()
                ),
            ));
        }
        if let Some(i) = hidden.iter().position(|&h| h == 0) {
            return Err(Error::setting(
                "hidden",
                format!("hidden layer {} has width 0", i + 1),
            ));
        }
        if width == 0 {
            return Err(Error::setting(
                "width",
                "the output layer needs at least 1 unit",
            ));
        }
        let mut sizes = vec![features.dim()];
        sizes.extend_from_slice(hidden);
        sizes.push(width);
        Ok(Mlp {
            features,
            sizes,
            activation,
        })
    }

    /// Layer widths, input first, output last.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Offsets of each layer's `W` and `b` in `θ`.
    fn offsets(&self) -> Vec<(usize, usize)> {
        let mut at = 0;
        self.sizes
            .windows(2)
            .map(|w| {
                let wo = at;
                let bo = at + w[0] * w[1];
                at = bo + w[1];
                (wo, bo)
            })
            .collect()
    }

    /// The post-activations of every layer, the input first and the (linear) output last.
    fn activations(&self, theta: &[f64], o: usize) -> Vec<Vec<f64>> {
        let offs = self.offsets();
        let mut layers = vec![self.features.row(o).to_vec()];
        let n_layers = offs.len();
        for (l, (w, &(wo, bo))) in self.sizes.windows(2).zip(&offs).enumerate() {
            let (n_in, n_out) = (w[0], w[1]);
            let input = &layers[l];
            let out: Vec<f64> = (0..n_out)
                .map(|j| {
                    let row = &theta[wo + j * n_in..wo + (j + 1) * n_in];
                    let z = theta[bo + j] + row.iter().zip(input).map(|(a, b)| a * b).sum::<f64>();
                    if l + 1 < n_layers {
                        self.activation.apply(z)
                    } else {
                        z
                    }
                })
                .collect();
            layers.push(out);
        }
        layers
    }
}

#[cfg(test)]
impl Mlp {
    /// The smallest `|z|` over the hidden units' pre-activations at every observation: how far
    /// `θ` is from a ReLU kink (finite differences are only meaningful away from one).
    pub(crate) fn kink_distance(&self, theta: &[f64]) -> f64 {
        let offs = self.offsets();
        let mut best = f64::INFINITY;
        for o in 0..self.n_observations() {
            let layers = self.activations(theta, o);
            for l in 0..offs.len() - 1 {
                let (wo, bo) = offs[l];
                let n_in = self.sizes[l];
                for j in 0..self.sizes[l + 1] {
                    let row = &theta[wo + j * n_in..wo + (j + 1) * n_in];
                    let z =
                        theta[bo + j] + row.iter().zip(&layers[l]).map(|(a, b)| a * b).sum::<f64>();
                    best = best.min(z.abs());
                }
            }
        }
        best
    }
}

impl FunctionClass for Mlp {
    fn name(&self) -> &'static str {
        "mlp"
    }
    fn n_params(&self) -> usize {
        self.sizes.windows(2).map(|w| w[0] * w[1] + w[1]).sum()
    }
    fn n_observations(&self) -> usize {
        self.features.n_observations()
    }
    fn width(&self) -> usize {
        *self.sizes.last().unwrap()
    }
    fn init(&self, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut theta = Vec::with_capacity(self.n_params());
        for w in self.sizes.windows(2) {
            let bound = (6.0 / (w[0] + w[1]) as f64).sqrt();
            theta.extend((0..w[0] * w[1]).map(|_| rng.random_range(-bound..bound)));
            theta.extend(std::iter::repeat_n(0.0, w[1]));
        }
        theta
    }
    fn forward(&self, theta: &[f64], o: usize, out: &mut [f64]) {
        out.copy_from_slice(self.activations(theta, o).last().unwrap());
    }
    fn backward(&self, theta: &[f64], o: usize, upstream: &[f64], grad: &mut [f64]) {
        let layers = self.activations(theta, o);
        let offs = self.offsets();
        let mut delta = upstream.to_vec();
        for l in (0..offs.len()).rev() {
            let (wo, bo) = offs[l];
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let input = &layers[l];
            for j in 0..n_out {
                let d = delta[j];
                grad[bo + j] += d;
                if d != 0.0 {
                    for (g, x) in grad[wo + j * n_in..wo + (j + 1) * n_in]
                        .iter_mut()
                        .zip(input)
                    {
                        *g += d * x;
                    }
                }
            }
            if l > 0 {
                delta = (0..n_in)
                    .map(|i| {
                        let back: f64 = (0..n_out)
                            .map(|j| theta[wo + j * n_in + i] * delta[j])
                            .sum();
                        back * self.activation.derivative_from_output(input[i])
                    })
                    .collect();
            }
        }
    }
}
