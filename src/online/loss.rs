//! The loss of one round, as a learner receives it.
//!
//! Every loss is represented, for the learners' updates and for regret tracking, by an
//! *isotropic quadratic model* `q(x) = (α/2)‖x‖² + ⟨c, x⟩ + κ` with `α ≥ 0`:
//!
//! | variant | loss f(x) | model (α, c, κ) |
//! |---|---|---|
//! | [`Loss::Linear`]`(ℓ)` | `⟨ℓ, x⟩` | `(0, ℓ, 0)`: exact |
//! | [`Loss::Quadratic`] | `(α/2)‖x − z‖²` | `(α, −αz, (α/2)‖z‖²)`: exact |
//! | [`Loss::Gradient`] | convex f, given by `f(x_t)` and a subgradient `g` at the played `x_t` | `f(x_t) + ⟨g, x − x_t⟩ + (α/2)‖x − x_t‖²` |
//!
//! For [`Loss::Gradient`] the model is a *lower* model: if f is α-strongly convex (α = 0: convex)
//! then `q ≤ f` with equality at `x_t`, so for every comparator u,
//! `f(x_t) − f(u) ≤ q(x_t) − q(u)`: the regret a tracker reports against the models is an upper
//! bound on the true regret (`proofs/online_gradient_descent.md`, Remark L).
//!
//! Validation (done by [`RegretTracker::record`](super::RegretTracker::record) and by each
//! learner before any state changes): vectors have the domain's dimension, every number is
//! finite, curvatures are ≥ 0. Learners add their own range conditions (Hedge: linear losses in
//! `[0, B]`; OGD: a gradient-norm bound), documented on each type.

use crate::error::{ensure_finite, Error, Result};
use crate::numeric::dot;

/// One round's loss (see the module docs for the meaning of each variant).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Loss<'a> {
    /// `f(x) = ⟨ℓ, x⟩`; on the simplex this is the expected loss of playing `i ∼ x` when action
    /// `i` costs `ℓ_i`.
    Linear(&'a [f64]),
    /// `f(x) = (α/2)‖x − z‖²` with `α = curvature ≥ 0`, `z = center` (any finite point).
    Quadratic {
        /// α ≥ 0 (the loss is α-strongly convex).
        curvature: f64,
        /// z.
        center: &'a [f64],
    },
    /// A convex loss known through its value and a subgradient at the point just played, and a
    /// modulus `α ≥ 0` of strong convexity it is known to have.
    Gradient {
        /// `f(x_t)`.
        value: f64,
        /// A subgradient of f at `x_t`.
        gradient: &'a [f64],
        /// α ≥ 0.
        curvature: f64,
    },
}

impl Loss<'_> {
    /// Short name used in error messages.
    pub fn kind(&self) -> &'static str {
        match self {
            Loss::Linear(_) => "linear",
            Loss::Quadratic { .. } => "quadratic",
            Loss::Gradient { .. } => "gradient",
        }
    }

    /// The strong-convexity modulus α of the loss (0 for linear losses).
    pub fn curvature(&self) -> f64 {
        match *self {
            Loss::Linear(_) => 0.0,
            Loss::Quadratic { curvature, .. } | Loss::Gradient { curvature, .. } => curvature,
        }
    }

    /// Whether the loss is linear.
    pub fn is_linear(&self) -> bool {
        matches!(self, Loss::Linear(_))
    }

    /// Checks dimensions, finiteness and `α ≥ 0` against dimension `dim`; `round` (1-based)
    /// goes into the message.
    pub fn check(&self, dim: usize, round: usize) -> Result<()> {
        let vector = match *self {
            Loss::Linear(l) => l,
            Loss::Quadratic { center, .. } => center,
            Loss::Gradient { gradient, .. } => gradient,
        };
        if vector.len() != dim {
            return Err(Error::setting(
                "loss",
                format!(
                    "round {round}: {} loss vector has length {}, the learner has dimension {dim}",
                    self.kind(),
                    vector.len()
                ),
            ));
        }
        ensure_finite(vector, &format!("{} loss, round {round}", self.kind()))?;
        if let Loss::Gradient { value, .. } = *self {
            if !value.is_finite() {
                return Err(Error::NonFinite {
                    context: format!("gradient loss value, round {round}: {value}"),
                });
            }
        }
        let a = self.curvature();
        if !(a.is_finite() && a >= 0.0) {
            return Err(Error::setting(
                "loss",
                format!("round {round}: curvature {a} is not a finite number ≥ 0"),
            ));
        }
        Ok(())
    }

    /// `f(x)` at the played point `x` (for [`Loss::Gradient`], the given value).
    pub fn value_at_played(&self, x: &[f64]) -> f64 {
        match *self {
            Loss::Linear(l) => dot(l, x),
            Loss::Quadratic { curvature, center } => {
                0.5 * curvature
                    * x.iter()
                        .zip(center)
                        .map(|(a, b)| (a - b) * (a - b))
                        .sum::<f64>()
            }
            Loss::Gradient { value, .. } => value,
        }
    }

    /// The model `q(y)` of this loss received at the played point `x` (module docs), evaluated
    /// at `y`.
    pub fn model_value(&self, x: &[f64], y: &[f64]) -> f64 {
        match *self {
            Loss::Linear(_) | Loss::Quadratic { .. } => self.value_at_played(y),
            Loss::Gradient {
                value,
                gradient,
                curvature,
            } => {
                let mut lin = 0.0;
                let mut sq = 0.0;
                for ((&g, &xi), &yi) in gradient.iter().zip(x).zip(y) {
                    lin += g * (yi - xi);
                    sq += (yi - xi) * (yi - xi);
                }
                value + lin + 0.5 * curvature * sq
            }
        }
    }

    /// The model's gradient at the played point `x` (for [`Loss::Gradient`], the given
    /// subgradient), written into `out`.
    pub fn gradient_at_played(&self, x: &[f64], out: &mut [f64]) {
        match *self {
            Loss::Linear(l) => out.copy_from_slice(l),
            Loss::Quadratic { curvature, center } => {
                for ((o, &xi), &zi) in out.iter_mut().zip(x).zip(center) {
                    *o = curvature * (xi - zi);
                }
            }
            Loss::Gradient { gradient, .. } => out.copy_from_slice(gradient),
        }
    }

    /// Adds the model `(α, c, κ)` of this loss (received at the played `x`) to the accumulators:
    /// `visit(i, c_i)` for each coordinate; returns `(α, κ)`.
    pub(crate) fn model(&self, x: &[f64], mut visit: impl FnMut(usize, f64)) -> (f64, f64) {
        match *self {
            Loss::Linear(l) => {
                for (i, &v) in l.iter().enumerate() {
                    visit(i, v);
                }
                (0.0, 0.0)
            }
            Loss::Quadratic { curvature, center } => {
                let mut sq = 0.0;
                for (i, &z) in center.iter().enumerate() {
                    visit(i, -curvature * z);
                    sq += z * z;
                }
                (curvature, 0.5 * curvature * sq)
            }
            Loss::Gradient {
                value,
                gradient,
                curvature,
            } => {
                // q(y) = value + ⟨g, y − x⟩ + (α/2)‖y − x‖²
                //      = (α/2)‖y‖² + ⟨g − αx, y⟩ + value − ⟨g, x⟩ + (α/2)‖x‖².
                let mut gx = 0.0;
                let mut xx = 0.0;
                for (i, (&g, &xi)) in gradient.iter().zip(x).enumerate() {
                    visit(i, g - curvature * xi);
                    gx += g * xi;
                    xx += xi * xi;
                }
                (curvature, value - gx + 0.5 * curvature * xx)
            }
        }
    }
}
