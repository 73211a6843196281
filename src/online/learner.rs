//! The trait every learner of [`crate::online`] implements: play, receive a loss, repeat.

use super::loss::Loss;
use super::regret::{Regret, RegretTracker};
use crate::error::Result;

/// An online learner: play, receive a loss, repeat (the protocol of [`crate::online`]).
pub trait OnlineLearner: std::fmt::Debug {
    /// Short name ("ftl", "hedge", "ogd", …).
    fn name(&self) -> &'static str;

    /// The decision for the current round: a distribution on Δ_K, or a point of the box.
    fn play(&self) -> &[f64];

    /// Receives the current round's loss, pays `f(play())`, and moves to the next round. On
    /// error (wrong length, non-finite, out of the learner's range, unsupported kind) nothing
    /// changes.
    fn update_with(&mut self, loss: Loss<'_>) -> Result<()>;

    /// [`update_with`](Self::update_with) for a linear loss vector `ℓ_t` (pays `⟨ℓ_t, x_t⟩`).
    fn update(&mut self, loss: &[f64]) -> Result<()> {
        self.update_with(Loss::Linear(loss))
    }

    /// The tracker of losses and regret.
    fn tracker(&self) -> &RegretTracker;

    /// The proven bound on [`regret`](Self::regret) after the rounds played, in the
    /// data-dependent form of the learner's theorem (see each learner's module docs), so that
    /// `regret().regret ≤ regret_bound()` up to rounding (≈ T·K·u). For FTL, which has no
    /// sublinear guarantee on linear losses, it is the be-the-leader sum
    /// `Σ_t [f_t(x_t) − f_t(x_{t+1})]`.
    fn regret_bound(&self) -> f64;

    /// Dimension K.
    fn dim(&self) -> usize {
        self.tracker().dim()
    }

    /// Rounds played.
    fn rounds(&self) -> usize {
        self.tracker().rounds()
    }

    /// `Σ_t f_t(x_t)`.
    fn cumulative_loss(&self) -> f64 {
        self.tracker().cumulative_loss()
    }

    /// Regret against the best fixed decision in hindsight.
    fn regret(&self) -> Regret {
        self.tracker().regret()
    }
}
