//! Training a class on examples: batch fits by L-BFGS, and seeded minibatch SGD / Adam.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::class::FunctionClass;
use super::loss::{check_examples, objective, Example};
use crate::error::{check_non_negative_finite, check_positive_finite, Error, Result};
use crate::optim::{Lbfgs, OptimTermination};

/// A batch fit: minimise `L(θ) = (1/W) Σ wᵢ ℓᵢ(θ) + (λ/2)‖θ‖²` ([`super::loss::objective`]) by
/// L-BFGS with a strong-Wolfe line search until `‖∇L‖₂ ≤ gradient_tolerance`.
///
/// For the tabular and linear classes `L` is convex (strictly when `λ > 0`), so the fit
/// converges to the unique minimiser; for an MLP it finds a stationary point near the seeded
/// start. Cost per iteration: one or a few passes over the examples.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BatchFit {
    /// L2 weight `λ ≥ 0` (default 0).
    pub l2: f64,
    /// Stop when `‖∇L‖₂` is at most this (default `1e-6`).
    pub gradient_tolerance: f64,
    /// Most L-BFGS iterations (default 1000).
    pub max_iterations: usize,
    /// Seed of the initial parameters (default 0).
    pub seed: u64,
}

impl Default for BatchFit {
    fn default() -> Self {
        BatchFit {
            l2: 0.0,
            gradient_tolerance: 1e-6,
            max_iterations: 1000,
            seed: 0,
        }
    }
}

/// A trained parameter vector and how training went.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Fitted {
    /// The parameters `θ`.
    pub theta: Vec<f64>,
    /// `L(θ)`.
    pub loss: f64,
    /// `‖∇L(θ)‖₂`.
    pub gradient_norm: f64,
    /// Iterations (L-BFGS steps or SGD epochs).
    pub iterations: usize,
    /// Why it stopped.
    pub termination: OptimTermination,
}

impl BatchFit {
    /// Sets `λ`.
    pub fn with_l2(mut self, l2: f64) -> Self {
        self.l2 = l2;
        self
    }
    /// Sets the gradient tolerance.
    pub fn with_gradient_tolerance(mut self, tol: f64) -> Self {
        self.gradient_tolerance = tol;
        self
    }
    /// Sets the iteration limit.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }
    /// Sets the initialisation seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Checks the settings.
    pub fn check(&self) -> Result<()> {
        check_non_negative_finite("l2", self.l2)?;
        self.optimiser().check()
    }

    fn optimiser(&self) -> Lbfgs {
        Lbfgs::default()
            .with_gradient_tolerance(self.gradient_tolerance)
            .with_max_iterations(self.max_iterations)
            .with_max_evaluations(self.max_iterations.saturating_mul(20).max(1))
    }

    /// Fits `class` to `examples` from `theta0` (default: `class.init(seed)`).
    pub fn fit(
        &self,
        class: &dyn FunctionClass,
        examples: &[Example],
        theta0: Option<Vec<f64>>,
    ) -> Result<Fitted> {
        self.check()?;
        let total = check_examples(class, examples)?;
        let theta0 = theta0.unwrap_or_else(|| class.init(self.seed));
        class.check_params(&theta0)?;
        let l2 = self.l2;
        let max = self.optimiser().maximise(
            |theta, grad| {
                let v = objective(class, theta, examples, total, l2, grad);
                grad.iter_mut().for_each(|g| *g = -*g);
                Ok(-v)
            },
            theta0,
        )?;
        Ok(Fitted {
            theta: max.x,
            loss: -max.value,
            gradient_norm: max.gradient_norm,
            iterations: max.iterations,
            termination: max.termination,
        })
    }
}

/// The step rule of [`Minibatch`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepRule {
    /// `θ ← θ − η g`.
    Sgd,
    /// Adam (Kingma & Ba 2015) with `β₁ = 0.9`, `β₂ = 0.999`, `ε = 1e-8`, bias-corrected.
    Adam,
}

/// Seeded minibatch training for classes whose loss is not convex (an MLP): each epoch shuffles
/// the examples with a ChaCha8 stream of `seed` and takes one step per batch of the batch's
/// objective (the same weighted mean plus L2 as [`BatchFit`]). Deterministic for a seed.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct Minibatch {
    /// Step rule (default Adam).
    pub rule: StepRule,
    /// Step size `η > 0` (default `1e-2`).
    pub step_size: f64,
    /// Examples per batch (default 32).
    pub batch_size: usize,
    /// Epochs, the iteration limit (default 200).
    pub max_iterations: usize,
    /// L2 weight `λ ≥ 0` (default 0).
    pub l2: f64,
    /// Seed of the initial parameters and of the shuffles (default 0).
    pub seed: u64,
}

impl Default for Minibatch {
    fn default() -> Self {
        Minibatch {
            rule: StepRule::Adam,
            step_size: 1e-2,
            batch_size: 32,
            max_iterations: 200,
            l2: 0.0,
            seed: 0,
        }
    }
}

impl Minibatch {
    /// Sets the step rule.
    pub fn with_rule(mut self, rule: StepRule) -> Self {
        self.rule = rule;
        self
    }
    /// Sets `η`.
    pub fn with_step_size(mut self, eta: f64) -> Self {
        self.step_size = eta;
        self
    }
    /// Sets the batch size.
    pub fn with_batch_size(mut self, n: usize) -> Self {
        self.batch_size = n;
        self
    }
    /// Sets the number of epochs.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }
    /// Sets `λ`.
    pub fn with_l2(mut self, l2: f64) -> Self {
        self.l2 = l2;
        self
    }
    /// Sets the seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Checks the settings.
    pub fn check(&self) -> Result<()> {
        check_non_negative_finite("l2", self.l2)?;
        check_positive_finite("step_size", self.step_size)?;
        if self.batch_size == 0 {
            return Err(Error::setting("batch_size", "must be at least 1"));
        }
        if self.max_iterations == 0 {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
        Ok(())
    }

    /// Trains `class` on `examples` from `theta0` (default `class.init(seed)`); the reported
    /// loss and gradient are the full objective's at the end.
    pub fn fit(
        &self,
        class: &dyn FunctionClass,
        examples: &[Example],
        theta0: Option<Vec<f64>>,
    ) -> Result<Fitted> {
        self.check()?;
        let total = check_examples(class, examples)?;
        let mut theta = theta0.unwrap_or_else(|| class.init(self.seed));
        class.check_params(&theta)?;
        let p = theta.len();
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0x9E37_79B9_7F4A_7C15);
        let mut order: Vec<usize> = (0..examples.len()).collect();
        let (mut m, mut v) = (vec![0.0; p], vec![0.0; p]);
        let mut grad = vec![0.0; p];
        let mut batch = Vec::with_capacity(self.batch_size);
        let mut step = 0i32;
        for _ in 0..self.max_iterations {
            order.shuffle(&mut rng);
            for chunk in order.chunks(self.batch_size) {
                batch.clear();
                batch.extend(chunk.iter().map(|&i| examples[i].clone()));
                let w: f64 = batch.iter().map(|e| e.weight).sum();
                if w <= 0.0 {
                    continue;
                }
                objective(class, &theta, &batch, w, self.l2, &mut grad);
                step += 1;
                match self.rule {
                    StepRule::Sgd => {
                        for (t, g) in theta.iter_mut().zip(&grad) {
                            *t -= self.step_size * g;
                        }
                    }
                    StepRule::Adam => {
                        let (b1, b2) = (0.9f64, 0.999f64);
                        let (c1, c2) = (1.0 - b1.powi(step), 1.0 - b2.powi(step));
                        for i in 0..p {
                            m[i] = b1 * m[i] + (1.0 - b1) * grad[i];
                            v[i] = b2 * v[i] + (1.0 - b2) * grad[i] * grad[i];
                            theta[i] -= self.step_size * (m[i] / c1) / ((v[i] / c2).sqrt() + 1e-8);
                        }
                    }
                }
            }
            crate::error::ensure_finite(&theta, "minibatch parameters")?;
        }
        let loss = objective(class, &theta, examples, total, self.l2, &mut grad);
        Ok(Fitted {
            theta,
            loss,
            gradient_norm: grad.iter().map(|g| g * g).sum::<f64>().sqrt(),
            iterations: self.max_iterations,
            termination: OptimTermination::MaxIterations,
        })
    }
}
