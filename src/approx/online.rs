//! Online learning over a class's parameters: the no-regret learners DAgger and AggreVaTe run
//! over a function class (docs/theory.md §3; `proofs/function_classes.md`, part 4).
//!
//! Round `t = 1, 2, …`: the trainer plays `θ_t` ([`OnlineTrainer::play`]), receives the round's
//! examples and pays `ℓ_t(θ_t)`, their weighted mean loss ([`OnlineTrainer::observe`]), then
//! updates. Its [`regret`](OnlineTrainer::regret) is `Σ_t ℓ_t(θ_t) − min_u Σ_t ℓ_t(u)`, with the
//! comparator found by a batch fit of all rounds' losses (exact up to the fit's tolerance for
//! the convex classes).

use super::class::FunctionClass;
use super::loss::{check_examples, objective, Example};
use super::train::BatchFit;
use crate::error::{check_non_negative_finite, check_positive_finite, Result};

/// How the trainer updates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OnlineRule {
    /// Projected online gradient descent on the ball `‖θ‖₂ ≤ radius`, step
    /// `η_t = 2·radius/(G√t)`: regret against any `u` in the ball at most `(3/2)·G·2·radius·√T`
    /// for convex losses with `‖∇ℓ_t‖₂ ≤ G` (Zinkevich 2003; `proofs/online_gradient_descent.md`).
    GradientDescent {
        /// Radius of the feasible ball.
        radius: f64,
        /// The bound `G` on the losses' gradient norms.
        gradient_bound: f64,
    },
    /// Follow the regularised leader: `θ_{t+1} = argmin Σ_{s≤t} ℓ_s(θ) + (λ/2)‖θ‖²` (a batch
    /// fit of the aggregate). With `λ = 0` this is Follow the Leader — DAgger's "refit on all
    /// data so far".
    RegularisedLeader {
        /// `λ ≥ 0`.
        l2: f64,
    },
}

/// An online learner over a class's parameters.
#[derive(Debug)]
pub struct OnlineTrainer<'c> {
    class: &'c dyn FunctionClass,
    rule: OnlineRule,
    fit: BatchFit,
    theta: Vec<f64>,
    rounds: Vec<Vec<Example>>,
    paid: f64,
}

impl<'c> OnlineTrainer<'c> {
    /// A trainer starting from `class.init(fit.seed)` (projected onto the ball for gradient
    /// descent); `fit` is the batch fit used for the leader's updates and for the comparator.
    pub fn new(class: &'c dyn FunctionClass, rule: OnlineRule, fit: BatchFit) -> Result<Self> {
        fit.check()?;
        match rule {
            OnlineRule::GradientDescent {
                radius,
                gradient_bound,
            } => {
                check_positive_finite("radius", radius)?;
                check_positive_finite("gradient_bound", gradient_bound)?;
            }
            OnlineRule::RegularisedLeader { l2 } => check_non_negative_finite("l2", l2)?,
        }
        let mut theta = class.init(fit.seed);
        if let OnlineRule::GradientDescent { radius, .. } = rule {
            project(&mut theta, radius);
        }
        Ok(OnlineTrainer {
            class,
            rule,
            fit,
            theta,
            rounds: Vec::new(),
            paid: 0.0,
        })
    }

    /// `θ_t`, the parameters to act with this round.
    pub fn play(&self) -> &[f64] {
        &self.theta
    }

    /// Rounds observed so far.
    pub fn rounds(&self) -> usize {
        self.rounds.len()
    }

    /// Pays `ℓ_t(θ_t)` on the round's examples, then updates; returns the loss paid.
    pub fn observe(&mut self, examples: Vec<Example>) -> Result<f64> {
        let total = check_examples(self.class, &examples)?;
        let mut grad = vec![0.0; self.theta.len()];
        let loss = objective(self.class, &self.theta, &examples, total, 0.0, &mut grad);
        self.rounds.push(examples);
        self.paid += loss;
        let t = self.rounds.len() as f64;
        match self.rule {
            OnlineRule::GradientDescent {
                radius,
                gradient_bound,
            } => {
                gradient_step(
                    &mut self.theta,
                    &grad,
                    radius,
                    gradient_bound,
                    self.rounds.len(),
                );
            }
            OnlineRule::RegularisedLeader { l2 } => {
                let (all, _) = self.aggregate();
                // Σ_s ℓ_s + (λ/2)‖θ‖² = t·[(1/t)Σ_s ℓ_s + (λ/2t)‖θ‖²]: the same minimiser.
                let fit = self.fit.clone().with_l2(l2 / t);
                self.theta = fit.fit(self.class, &all, Some(self.theta.clone()))?.theta;
            }
        }
        Ok(loss)
    }

    /// All rounds as one weighted example set whose objective is `(1/t) Σ_s ℓ_s` (each round's
    /// weights scaled by `1/W_s`), and `t`.
    fn aggregate(&self) -> (Vec<Example>, usize) {
        let mut all = Vec::new();
        for r in &self.rounds {
            let w: f64 = r.iter().map(|e| e.weight).sum();
            all.extend(r.iter().map(|e| Example {
                weight: e.weight / w,
                ..e.clone()
            }));
        }
        (all, self.rounds.len())
    }

    /// `Σ_t ℓ_t(θ_t)`.
    pub fn cumulative_loss(&self) -> f64 {
        self.paid
    }

    /// `Σ_t ℓ_t(θ_t) − Σ_t ℓ_t(u*)` with `u*` the batch fit of all rounds (no regularisation):
    /// the regret against the best fixed parameters in hindsight, for convex classes up to the
    /// fit's tolerance. Also returns `u*`.
    pub fn regret(&self) -> Result<(f64, Vec<f64>)> {
        let (all, t) = self.aggregate();
        if t == 0 {
            return Ok((0.0, self.theta.clone()));
        }
        let best = self.fit.clone().with_l2(0.0).fit(self.class, &all, None)?;
        // The aggregate's objective is (1/t)Σ_s ℓ_s, so Σ_s ℓ_s(u*) = t·loss.
        Ok((self.paid - t as f64 * best.loss, best.theta))
    }

    /// The rule's regret bound after the rounds so far: `(3/2)·G·2·radius·√T` for gradient
    /// descent (against comparators in its ball), `None` for the leader rules (whose bound
    /// depends on the losses' strong convexity).
    pub fn regret_bound(&self) -> Option<f64> {
        match self.rule {
            OnlineRule::GradientDescent {
                radius,
                gradient_bound,
            } => Some(1.5 * gradient_bound * 2.0 * radius * (self.rounds.len() as f64).sqrt()),
            OnlineRule::RegularisedLeader { .. } => None,
        }
    }
}

/// Round `t`'s (1-based) projected gradient step on the ball `‖θ‖₂ ≤ radius`,
/// `θ ← Π(θ − η_t g)` with `η_t = 2·radius/(G√t)` (Zinkevich's step for diameter `2·radius`).
pub(crate) fn gradient_step(
    theta: &mut [f64],
    grad: &[f64],
    radius: f64,
    gradient_bound: f64,
    t: usize,
) {
    let eta = 2.0 * radius / (gradient_bound * (t as f64).sqrt());
    for (x, g) in theta.iter_mut().zip(grad) {
        *x -= eta * g;
    }
    project(theta, radius);
}

fn project(theta: &mut [f64], radius: f64) {
    let norm = theta.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > radius {
        theta.iter_mut().for_each(|x| *x *= radius / norm);
    }
}
