//! Multiplicative weights in the β form (Freund & Schapire 1999), as used by MWAL (docs/theory.md §4.3).
//!
//! **Update.** `W_1(i) = 1`; after round t, `W_{t+1}(i) = W_t(i)·β^{ℓ_t(i)}` with β ∈ (0, 1) and
//! losses `ℓ_t ∈ [0, 1]^K`; play `p_t = W_t/‖W_t‖₁`. This is [`Hedge`] with η = ln(1/β), and it
//! is computed that way: `log W_{t+1}(i) = −ln(1/β)·L_t(i)` from compensated cumulative losses,
//! normalised with the minimum loss subtracted, so no weight underflows before its probability
//! does (β^L with L in the thousands would underflow in the literal product).
//!
//! **Bound** (docs/theory.md §3.1; `proofs/multiplicative_weights.md`). For every T and every action i,
//! `Σ_t p_t·ℓ_t ≤ (ln(1/β) L_T(i) + ln K)/(1 − β)`. With the tuned
//! `β = 1/(1 + √(2 ln K / T))` this gives
//! `(1/T) Σ_t p_t·ℓ_t ≤ min_i L_T(i)/T + Δ_T`, `Δ_T = √(2 ln K/T) + ln K/T`.
//! Since MW-β is Hedge with η = ln(1/β), Hedge's `ln K/η + ηT/8` also holds and is tighter; the
//! β form is kept for MWAL, whose analysis is written with it.
//!
//! **Cost.** O(K) per round.
//!
//! ```
//! use apprentice::online::{MultiplicativeWeights, OnlineLearner};
//! let (k, t) = (4, 400);
//! let mut mw = MultiplicativeWeights::tuned(k, t)?;
//! for s in 0..t {
//!     let mut loss = [0.0; 4];
//!     loss[s % 4] = 1.0;
//!     mw.update(&loss)?;
//! }
//! let r = mw.regret();
//! let ln_k = (k as f64).ln();
//! let delta = (2.0 * ln_k / t as f64).sqrt() + ln_k / t as f64;
//! assert!(r.cumulative / t as f64 <= r.best_fixed / t as f64 + delta);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::hedge::{Hedge, HedgeRate};
use super::learner::OnlineLearner;
use super::loss::Loss;
use super::regret::RegretTracker;
use crate::error::{Error, Result};

/// Multiplicative weights `W ← W·β^ℓ` over K actions, losses in `[0, 1]` (module docs).
#[derive(Debug, Clone)]
pub struct MultiplicativeWeights {
    beta: f64,
    hedge: Hedge,
}

impl MultiplicativeWeights {
    /// MW over `k ≥ 1` actions with β ∈ (0, 1).
    pub fn new(k: usize, beta: f64) -> Result<Self> {
        if !(beta > 0.0 && beta < 1.0) {
            return Err(Error::setting(
                "beta",
                format!("must lie in the open interval (0, 1), got {beta}"),
            ));
        }
        let hedge = Hedge::new(k, HedgeRate::Fixed(-beta.ln()))?.labelled("multiplicative weights");
        Ok(MultiplicativeWeights { beta, hedge })
    }

    /// MW with Freund & Schapire's β = 1/(1 + √(2 ln K / T)) for horizon T ≥ 1 (for K = 1, where
    /// the weights are irrelevant, β = ½).
    pub fn tuned(k: usize, horizon: usize) -> Result<Self> {
        if horizon == 0 {
            return Err(Error::setting("horizon", "must be at least 1"));
        }
        MultiplicativeWeights::new(k, MultiplicativeWeights::tuned_beta(k, horizon))
    }

    /// β = 1/(1 + √(2 ln K / T)) (½ for K = 1 or T = 0).
    pub fn tuned_beta(k: usize, horizon: usize) -> f64 {
        let ln_k = (k.max(1) as f64).ln();
        if ln_k == 0.0 || horizon == 0 {
            0.5
        } else {
            1.0 / (1.0 + (2.0 * ln_k / horizon as f64).sqrt())
        }
    }

    /// β.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// The equivalent Hedge rate η = ln(1/β).
    pub fn eta(&self) -> f64 {
        -self.beta.ln()
    }

    /// The same learner seen as Hedge (whose `regret_bound` is `ln K/η + (η/8)Σ b_t²`).
    pub fn as_hedge(&self) -> &Hedge {
        &self.hedge
    }

    /// Freund & Schapire's bound on the regret so far:
    /// `(ln(1/β) L* + ln K)/(1 − β) − L*` with `L* = min_i L_T(i)`.
    fn bound_value(&self) -> f64 {
        let k = self.hedge.tracker().dim();
        let best = self.hedge.tracker().regret().best_fixed;
        (self.eta() * best + (k as f64).ln()) / (1.0 - self.beta) - best
    }
}

impl OnlineLearner for MultiplicativeWeights {
    fn name(&self) -> &'static str {
        "multiplicative-weights"
    }

    fn play(&self) -> &[f64] {
        self.hedge.play()
    }

    fn update_with(&mut self, loss: Loss<'_>) -> Result<()> {
        self.hedge.update_with(loss)
    }

    fn tracker(&self) -> &RegretTracker {
        self.hedge.tracker()
    }

    fn regret_bound(&self) -> f64 {
        self.bound_value()
    }
}
