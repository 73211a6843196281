//! Hedge / exponential weights (Freund & Schapire 1997; Cesa-Bianchi & Lugosi 2006, Thm 2.2).
//!
//! **Update.** K actions, linear losses `ℓ_t ∈ [0, B]^K` (B = [`Hedge::loss_bound`], default 1).
//! The learner plays `p_t(i) ∝ exp(−η_t L_{t−1,i})` with `L_{t−1} = Σ_{s<t} ℓ_s` (restricted to
//! the current epoch for [`HedgeRate::Doubling`]) and pays `p_t·ℓ_t`.
//!
//! **Rates and bounds** (`proofs/hedge.md`; b_t = max_i ℓ_{t,i} − min_i ℓ_{t,i} ≤ B is the
//! width of round t's losses; all bounds are exact inequalities for every T):
//!
//! | [`HedgeRate`] | η_t | regret after T rounds |
//! |---|---|---|
//! | `Fixed(η)` | η | `≤ ln K/η + (η/8) Σ_t b_t² ≤ ln K/η + ηTB²/8` |
//! | `Tuned { horizon: T }` | `√(8 ln K/T)/B` | `≤ B√((T/2) ln K)` at the horizon (docs/theory.md §3.1) |
//! | `Anytime` | `(2/B)√(ln K/t)` | `≤ ln K/η_T + Σ_t η_t b_t²/8 ≤ B(√(T ln K) − √(ln K)/4)` for all T |
//! | `Doubling` | restart at t = 2^m, `η = √(8 ln K/2^m)/B` | `≤ B(√(T ln K) − √(ln K/2))/(√2 − 1)` for all T |
//!
//! The tuned constant √((T/2) ln K) is optimal as T, K → ∞ (Cesa-Bianchi & Lugosi 2006,
//! Thm 3.7). `Anytime` is the better way to run without a known horizon (factor √2 over the
//! tuned bound, against ≈ 3.41 for `Doubling`); `Doubling` is kept for comparison with the
//! literature. [`regret_bound`](OnlineLearner::regret_bound) returns the middle,
//! data-dependent form (which uses the widths actually seen), so a caller can assert
//! `regret ≤ bound` directly.
//!
//! **Numerics.** Weights are computed in log space from the compensated cumulative losses with
//! the minimum subtracted, `p_i = exp(−η(L_i − min L)) / Σ_j exp(−η(L_j − min L))`: the largest
//! term is 1, so the normaliser never under- or overflows (tiny weights underflow to 0 only when
//! their true value is below 1e−308). Losses must be finite and in `[0, B]` (to a relative
//! [`LOSS_RANGE_TOLERANCE`], which absorbs rounding in losses computed as sums of
//! probabilities); anything else is an error and leaves the learner unchanged. Hedge takes
//! linear losses only (use [`Ftrl`](super::Ftrl), [`FollowTheLeader`](super::FollowTheLeader) or
//! [`OnlineGradientDescent`](super::OnlineGradientDescent) for convex ones).
//!
//! **Cost.** O(K) per round (one exp per action), O(K) memory.
//!
//! ```
//! use apprentice::online::{Hedge, OnlineLearner};
//! let (k, t) = (3, 1000);
//! let mut h = Hedge::tuned(k, t)?;
//! for s in 0..t {
//!     let mut loss = [1.0; 3];
//!     loss[s % 2] = 0.0; // actions 0 and 1 alternate being free; action 2 always costs 1
//!     h.update(&loss)?;
//! }
//! let r = h.regret();
//! assert!(r.regret <= ((t as f64 / 2.0) * (k as f64).ln()).sqrt());
//! assert!(r.regret <= h.regret_bound() + 1e-9);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::domain::Domain;
use super::learner::OnlineLearner;
use super::loss::Loss;
use super::regret::RegretTracker;
use crate::error::{Error, Result};
use crate::numeric::Sum;

/// Relative slack on the loss range `[0, B]`: entries in `[−τB, (1+τ)B]` are accepted, with
/// τ = 1e−12 (sums of probabilities can exceed 1 by a few ulps). The data-dependent bounds use
/// the widths actually received, so they remain valid for the accepted inputs.
pub const LOSS_RANGE_TOLERANCE: f64 = 1e-12;

/// Step-size rule of [`Hedge`] (module docs for the bounds).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HedgeRate {
    /// A constant η > 0.
    Fixed(f64),
    /// η = √(8 ln K / T)/B for a known horizon T ≥ 1 (valid but no longer optimal beyond T).
    Tuned {
        /// The horizon T.
        horizon: usize,
    },
    /// η_t = (2/B)√(ln K / t) at round t: no horizon needed.
    Anytime,
    /// The doubling trick: epochs m = 0, 1, … of 2^m rounds, each a fresh Hedge tuned for 2^m.
    Doubling,
}

/// Hedge / exponential weights over K actions (module docs).
#[derive(Debug, Clone)]
pub struct Hedge {
    /// Name used in error messages ("Hedge", or "multiplicative weights").
    label: &'static str,
    k: usize,
    ln_k: f64,
    rate: HedgeRate,
    loss_bound: f64,
    tracker: RegretTracker,
    /// Cumulative losses since the start of the current epoch (the whole run unless Doubling).
    epoch_losses: Vec<Sum>,
    /// Epoch index m and rounds played in it (Doubling).
    epoch: u32,
    epoch_rounds: usize,
    /// The η of the next round.
    eta: f64,
    /// The η used in the last round played (Anytime's bound uses it).
    last_eta: f64,
    /// Σ b_t² over the current epoch (Fixed, Tuned, Doubling).
    width_sq: Sum,
    /// Σ η_t b_t² (Anytime).
    weighted_width_sq: Sum,
    /// Bound of the completed epochs (Doubling).
    completed_bound: f64,
    p: Vec<f64>,
}

impl Hedge {
    /// Hedge over `k ≥ 1` actions with the given rate and loss range `[0, 1]`.
    pub fn new(k: usize, rate: HedgeRate) -> Result<Self> {
        Hedge::with_range(k, rate, 1.0)
    }

    /// Hedge with the tuned rate η = √(8 ln K/T) for horizon `horizon`.
    pub fn tuned(k: usize, horizon: usize) -> Result<Self> {
        Hedge::new(k, HedgeRate::Tuned { horizon })
    }

    /// Hedge with a constant rate η.
    pub fn with_eta(k: usize, eta: f64) -> Result<Self> {
        Hedge::new(k, HedgeRate::Fixed(eta))
    }

    /// Hedge with the anytime rate η_t = 2√(ln K/t).
    pub fn anytime(k: usize) -> Result<Self> {
        Hedge::new(k, HedgeRate::Anytime)
    }

    /// Hedge with the doubling trick.
    pub fn doubling(k: usize) -> Result<Self> {
        Hedge::new(k, HedgeRate::Doubling)
    }

    /// Hedge for losses in `[0, loss_bound]` (the tuned, anytime and doubling rates scale as
    /// 1/B; a `Fixed` η is used as given).
    pub fn with_range(k: usize, rate: HedgeRate, loss_bound: f64) -> Result<Self> {
        let tracker = RegretTracker::new(Domain::simplex(k)?)?;
        match rate {
            HedgeRate::Fixed(eta) if !(eta.is_finite() && eta > 0.0) => {
                return Err(Error::setting(
                    "eta",
                    format!("must be a finite number > 0, got {eta}"),
                ));
            }
            HedgeRate::Tuned { horizon: 0 } => {
                return Err(Error::setting("horizon", "must be at least 1"));
            }
            _ => {}
        }
        if !(loss_bound.is_finite() && loss_bound > 0.0) {
            return Err(Error::setting(
                "loss_bound",
                format!("must be a finite number > 0, got {loss_bound}"),
            ));
        }
        let mut h = Hedge {
            label: "Hedge",
            k,
            ln_k: (k as f64).ln(),
            rate,
            loss_bound,
            tracker,
            epoch_losses: vec![Sum::default(); k],
            epoch: 0,
            epoch_rounds: 0,
            eta: 0.0,
            last_eta: 0.0,
            width_sq: Sum::default(),
            weighted_width_sq: Sum::default(),
            completed_bound: 0.0,
            p: vec![1.0 / k as f64; k],
        };
        h.eta = h.rate_for_next_round();
        Ok(h)
    }

    pub(crate) fn labelled(mut self, label: &'static str) -> Self {
        self.label = label;
        self
    }

    /// The rate rule.
    pub fn rate(&self) -> HedgeRate {
        self.rate
    }

    /// B: losses must lie in `[0, B]`.
    pub fn loss_bound(&self) -> f64 {
        self.loss_bound
    }

    /// The η the next round's distribution uses.
    pub fn eta(&self) -> f64 {
        self.eta
    }

    /// The cumulative losses `L_i` the current weights are computed from (since the last
    /// restart for [`HedgeRate::Doubling`]).
    pub fn epoch_losses(&self) -> Vec<f64> {
        self.epoch_losses.iter().map(Sum::value).collect()
    }

    fn rate_for_next_round(&self) -> f64 {
        let b = self.loss_bound;
        match self.rate {
            HedgeRate::Fixed(eta) => eta,
            HedgeRate::Tuned { horizon } => (8.0 * self.ln_k / horizon as f64).sqrt() / b,
            HedgeRate::Anytime => {
                let t = (self.tracker.rounds() + 1) as f64;
                2.0 * (self.ln_k / t).sqrt() / b
            }
            HedgeRate::Doubling => (8.0 * self.ln_k / 2f64.powi(self.epoch as i32)).sqrt() / b,
        }
    }

    /// The proven bound on the regret so far, in its data-dependent form (module docs):
    /// `ln K/η + (η/8)Σ b_t²` (Fixed, Tuned), `ln K/η_T + Σ η_t b_t²/8` (Anytime), the sum of the
    /// former over epochs (Doubling). 0 when K = 1.
    fn bound_value(&self) -> f64 {
        if self.k == 1 {
            return 0.0;
        }
        match self.rate {
            HedgeRate::Fixed(_) | HedgeRate::Tuned { .. } => {
                self.ln_k / self.eta + self.eta / 8.0 * self.width_sq.value()
            }
            HedgeRate::Anytime => {
                if self.tracker.rounds() == 0 {
                    0.0
                } else {
                    self.ln_k / self.last_eta + self.weighted_width_sq.value() / 8.0
                }
            }
            HedgeRate::Doubling => {
                let current = if self.epoch_rounds > 0 {
                    self.ln_k / self.eta + self.eta / 8.0 * self.width_sq.value()
                } else {
                    0.0
                };
                self.completed_bound + current
            }
        }
    }

    /// Checks a linear loss against `[0, B]` (with [`LOSS_RANGE_TOLERANCE`]).
    pub(crate) fn check_range(loss: &[f64], bound: f64, round: usize, name: &str) -> Result<()> {
        let lo = -LOSS_RANGE_TOLERANCE * bound;
        let hi = (1.0 + LOSS_RANGE_TOLERANCE) * bound;
        if let Some(i) = loss.iter().position(|&l| !(lo..=hi).contains(&l)) {
            return Err(Error::setting(
                "loss",
                format!(
                    "round {round}: {name} takes losses in [0, {bound}], entry {i} is {}",
                    loss[i]
                ),
            ));
        }
        Ok(())
    }
}

/// Writes `p_i ∝ exp(−η (L_i − min L))` into `out` (log-space Gibbs distribution).
pub(crate) fn gibbs(eta: f64, losses: impl Iterator<Item = f64> + Clone, out: &mut [f64]) {
    let min = losses.clone().fold(f64::INFINITY, f64::min);
    let mut total = 0.0;
    for (o, l) in out.iter_mut().zip(losses) {
        *o = (-eta * (l - min)).exp();
        total += *o;
    }
    for o in out.iter_mut() {
        *o /= total;
    }
}

impl OnlineLearner for Hedge {
    fn name(&self) -> &'static str {
        "hedge"
    }

    fn play(&self) -> &[f64] {
        &self.p
    }

    fn update_with(&mut self, loss: Loss<'_>) -> Result<()> {
        let round = self.tracker.rounds() + 1;
        let Loss::Linear(l) = loss else {
            return Err(Error::Unsupported(format!(
                "{} takes linear losses only, got a {} loss (round {round})",
                self.label,
                loss.kind()
            )));
        };
        self.tracker.check_loss(&loss)?;
        Hedge::check_range(l, self.loss_bound, round, self.label)?;
        self.tracker.record_unchecked(&self.p, &loss);
        let (mn, mx) = l
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let width = mx - mn;
        self.last_eta = self.eta;
        match self.rate {
            HedgeRate::Anytime => self.weighted_width_sq.add(self.eta * width * width),
            _ => self.width_sq.add(width * width),
        }
        for (s, &x) in self.epoch_losses.iter_mut().zip(l) {
            s.add(x);
        }
        self.epoch_rounds += 1;
        if self.rate == HedgeRate::Doubling && self.epoch_rounds == 1usize << self.epoch {
            if self.k > 1 {
                self.completed_bound +=
                    self.ln_k / self.eta + self.eta / 8.0 * self.width_sq.value();
            }
            self.width_sq = Sum::default();
            self.epoch_losses.fill(Sum::default());
            self.epoch += 1;
            self.epoch_rounds = 0;
        }
        self.eta = self.rate_for_next_round();
        gibbs(
            self.eta,
            self.epoch_losses.iter().map(Sum::value),
            &mut self.p,
        );
        Ok(())
    }

    fn tracker(&self) -> &RegretTracker {
        &self.tracker
    }

    fn regret_bound(&self) -> f64 {
        self.bound_value()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_are_exponential_in_cumulative_loss() {
        let mut h = Hedge::with_eta(3, 0.5).unwrap();
        h.update(&[1.0, 0.0, 0.5]).unwrap();
        let z = (-0.5f64).exp() + 1.0 + (-0.25f64).exp();
        let p = h.play();
        assert!((p[0] - (-0.5f64).exp() / z).abs() < 1e-15);
        assert!((p[1] - 1.0 / z).abs() < 1e-15);
    }

    #[test]
    fn huge_losses_do_not_underflow_the_leader() {
        let mut h = Hedge::with_range(2, HedgeRate::Fixed(1.0), 1e6).unwrap();
        for _ in 0..1000 {
            h.update(&[1e6, 0.0]).unwrap();
        }
        assert_eq!(h.play(), &[0.0, 1.0]);
    }

    #[test]
    fn doubling_restarts_at_powers_of_two() {
        let mut h = Hedge::doubling(2).unwrap();
        let eta0 = h.eta();
        h.update(&[1.0, 0.0]).unwrap(); // epoch 0 (1 round) ends: restart
        assert_eq!(h.play(), &[0.5, 0.5]);
        assert!((h.eta() - eta0 / 2f64.sqrt()).abs() < 1e-15);
        h.update(&[1.0, 0.0]).unwrap();
        assert!(h.play()[1] > 0.5);
        h.update(&[1.0, 0.0]).unwrap(); // epoch 1 (2 rounds) ends
        assert_eq!(h.play(), &[0.5, 0.5]);
    }
}
