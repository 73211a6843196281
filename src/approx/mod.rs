//! Function classes: parameterised policies and reward/value models that generalise across
//! observations (`proofs/function_classes.md`), below the learners that train them.
//!
//! | class | `f_θ(o)` | parameters | convex log-loss |
//! |---|---|---|---|
//! | [`Tabular`] | `θ[o, ·]` | `n·w` | yes |
//! | [`LinearSoftmax`] | `θ_a·φ(o)` or `θ·φ(o, a)` | `w·d` or `d` | yes |
//! | [`Mlp`] | `W_L σ(… W_1 φ(o) + b_1 …) + b_L` | `Σ (in + 1)·out` | no |
//!
//! Every class implements [`FunctionClass`]: parameters as one flat `Vec<f64>`, seeded
//! initialisation, a forward pass and an exact reverse-mode backward pass written by hand
//! (checked against central finite differences by property tests). [`loss`] holds the training
//! objectives (log-loss, cost-sensitive, squared; optional L2) with their gradients; inputs are
//! the rows of an [`ObservationFeatures`] matrix (one-hot, coordinates or user-supplied).

mod class;
mod features;
mod linear;
pub mod loss;
mod mlp;
pub mod online;
mod tabular;
mod train;

pub use class::{softmax, FunctionClass};
pub use features::ObservationFeatures;
pub use linear::LinearSoftmax;
pub use mlp::{Activation, Mlp};
pub use tabular::Tabular;
pub use train::{BatchFit, Fitted, Minibatch, StepRule};
#[cfg(test)]
mod tests;
