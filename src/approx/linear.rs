//! The linear class: multinomial logistic regression over observation features.

use std::sync::Arc;

use super::class::FunctionClass;
use super::features::ObservationFeatures;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `f_θ(o)_a = θ_a · φ(o)` (one weight vector per output, `p = w·d`), or with per-action
/// features `f_θ(o)_a = θ · φ(o, a)` (`p = d`).
///
/// Under the softmax head this is multinomial logistic regression; its log-loss is convex in
/// `θ` (strictly with an L2 term), so a batch fit converges to the unique optimum
/// (`proofs/function_classes.md`, part 2). Initialisation: entries uniform in `±0.01`, seeded.
#[derive(Debug, Clone)]
pub struct LinearSoftmax {
    features: Arc<ObservationFeatures>,
    width: usize,
    per_action: bool,
}

impl LinearSoftmax {
    /// One weight vector per output over `φ(o)` (row `o` of `features`).
    pub fn new(features: Arc<ObservationFeatures>, width: usize) -> LinearSoftmax {
        LinearSoftmax {
            features,
            width,
            per_action: false,
        }
    }

    /// One shared weight vector over per-action features: row `o·width + a` of `features` is
    /// `φ(o, a)` (so `features` has `n·width` rows).
    ///
    /// # Panics
    /// If the number of rows is not a multiple of `width`.
    pub fn per_action(features: Arc<ObservationFeatures>, width: usize) -> LinearSoftmax {
        assert!(
            width > 0 && features.n_observations().is_multiple_of(width),
            "per-action features need n·width rows"
        );
        LinearSoftmax {
            features,
            width,
            per_action: true,
        }
    }

    /// The features.
    pub fn features(&self) -> &ObservationFeatures {
        &self.features
    }
}

impl FunctionClass for LinearSoftmax {
    fn name(&self) -> &'static str {
        "linear"
    }
    fn n_params(&self) -> usize {
        if self.per_action {
            self.features.dim()
        } else {
            self.width * self.features.dim()
        }
    }
    fn n_observations(&self) -> usize {
        if self.per_action {
            self.features.n_observations() / self.width
        } else {
            self.features.n_observations()
        }
    }
    fn width(&self) -> usize {
        self.width
    }
    fn init(&self, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..self.n_params())
            .map(|_| rng.random_range(-0.01..0.01))
            .collect()
    }
    fn forward(&self, theta: &[f64], o: usize, out: &mut [f64]) {
        let d = self.features.dim();
        for (a, z) in out.iter_mut().enumerate() {
            let (w, phi) = if self.per_action {
                (theta, self.features.row(o * self.width + a))
            } else {
                (&theta[a * d..(a + 1) * d], self.features.row(o))
            };
            *z = w.iter().zip(phi).map(|(x, y)| x * y).sum();
        }
    }
    fn backward(&self, _theta: &[f64], o: usize, upstream: &[f64], grad: &mut [f64]) {
        let d = self.features.dim();
        for (a, &u) in upstream.iter().enumerate() {
            if u == 0.0 {
                continue;
            }
            let (g, phi) = if self.per_action {
                (&mut grad[..], self.features.row(o * self.width + a))
            } else {
                (&mut grad[a * d..(a + 1) * d], self.features.row(o))
            };
            for (gi, p) in g.iter_mut().zip(phi) {
                *gi += u * p;
            }
        }
    }
}
