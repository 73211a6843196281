//! Multiplicative Weights for Apprenticeship Learning (MWAL; Syed & Schapire, NIPS 2007),
//! docs/theory.md §4.3 and §3.1, `proofs/mwal.md`.
//!
//! **Game.** Features `φ: S → [−1, 1]^k` (checked), weights `w` in the simplex `Δ_k` (the sign
//! of each feature is known: more of feature `i` is better), payoff `w·(μ(ψ) − μ_E)` over
//! mixed policies `ψ`, value `v* = max_ψ min_{w∈Δ_k} w·(μ(ψ) − μ_E) = min_w max_ψ …` (≥ 0 when
//! `μ_E` is achievable). [`Lpal`](super::mwal_lp::Lpal) solves the same game as one LP.
//!
//! **Algorithm (exact update).** `β = 1/(1 + √(2 ln k / T))` and the losses
//! `G̃(i, μ) = ((1−γ)(μ_i − μ_{E,i}) + 2)/4`, which lie in `[0, 1]` because
//! `|μ_i|, |μ_{E,i}| ≤ 1/(1−γ)` (checked; entries outside by rounding only are clamped).
//! `W⁽¹⁾ = 1`; for `t = 1..T`: `w⁽ᵗ⁾ = W⁽ᵗ⁾/‖W⁽ᵗ⁾‖₁`; `π⁽ᵗ⁾` optimal for `R = w⁽ᵗ⁾·φ`
//! (exact planning, [`Planner`]); `μ⁽ᵗ⁾ = μ(π⁽ᵗ⁾)` exact; `W⁽ᵗ⁺¹⁾(i) = W⁽ᵗ⁾(i)·β^{G̃(i, μ⁽ᵗ⁾)}`.
//! The product is kept as its logarithm `ln W(i) = ln β·Σ_t G̃(i, μ⁽ᵗ⁾)` and normalised by the
//! largest entry, which is the same update without underflow (β^{Σ G̃} underflows for long
//! runs). Returns the **uniform per-episode mixture** `ψ̄` of `π⁽¹⁾…π⁽ᵀ⁾` and its stationarised
//! Markov policy (docs/theory.md §1.8), which has the same occupancy (a per-*step* mixture would not).
//!
//! **Guarantee (explicit, docs/theory.md §4.3 (D)).** With `Δ_T = √(2 ln k/T) + ln k/T` (the MW regret
//! bound of docs/theory.md §3.1), planning loss `ε_P` and feature error `ε_F`:
//! `v* − ε_P − 2ε_F − (4/(1−γ))Δ_T ≤ min_i (μ(ψ̄) − μ_E)_i ≤ v*`,
//! so `J_{w*}(ψ̄) − J_{w*}(π_E) ≥` the left-hand side for every `w* ∈ Δ_k`. The outcome reports
//! the [`slack`](MwalOutcome::slack) `ε_P + 2ε_F + (4/(1−γ))Δ_T` and the
//! [`margin`](MwalOutcome::margin) `min_i (μ(ψ̄) − μ_E)_i`; the caller supplies `v*` (e.g. from
//! [`Lpal`](super::mwal_lp::Lpal)). If `μ_E` is an estimate with `‖μ̂_E − μ_E‖∞ ≤ ε_E`, subtract `2ε_E`.
//!
//! Cost: `T` planning runs and `T` occupancy solves.
//!
//! ```
//! use apprentice::irl::mwal::Mwal;
//! use apprentice::mdp::{FeatureMap, Mdp, Policy, Rewards};
//! use apprentice::measure::feature_expectations;
//! // Start state 0 (φ = 0) chooses one of the absorbing states 1, 2, 3 with
//! // φ = (1, −1), (−1, 1), (½, ½); γ = ½, so each choice is worth γ/(1−γ) = 1 times its φ.
//! let phi = FeatureMap::from_state_vectors(&[
//!     vec![0.0, 0.0], vec![1.0, -1.0], vec![-1.0, 1.0], vec![0.5, 0.5],
//! ])?;
//! let mut b = Mdp::builder(4, 3);
//! for a in 0..3 {
//!     b = b.transition(0, a, a + 1, 1.0);
//!     for s in 1..4 { b = b.transition(s, a, s, 1.0); }
//! }
//! let mdp = b.rewards(Rewards::PerState(vec![0.0; 4])).discount(0.5)
//!     .initial(vec![1.0, 0.0, 0.0, 0.0]).features(phi).build()?;
//! // A uniformly random expert: μ_E = (1/6, 1/6). The best mixture is "always state 3":
//! // v* = ½ − 1/6 = 1/3 (min_i μ_i ≤ the mean of μ₁, μ₂, which is at most ½).
//! let mu_e = feature_expectations(&mdp, &Policy::uniform(&mdp))?;
//! let out = Mwal::default().with_max_iterations(2000).fit(&mdp, &mu_e)?;
//! let v_star = 1.0 / 3.0;
//! assert!(out.margin <= v_star + 1e-9);
//! assert!(out.margin >= out.lower_bound(v_star) && out.lower_bound(v_star) > 0.0);
//! # Ok::<(), apprentice::Error>(())
//! ```

use std::ops::ControlFlow;

use super::apprenticeship::{
    checked_features, given_or_estimated, measure, Mixture, Planner, RoundObserver,
};
use super::{ExpertData, LearnedReward, Termination};
use crate::error::{Error, ModelError, Result};
use crate::mdp::{Mdp, Policy};
use crate::numeric::dot;

/// Settings of MWAL (see the module docs): `Mwal::default().with_max_iterations(T)`, then
/// [`Mwal::fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Mwal {
    /// Number of rounds `T ≥ 1`: MWAL runs exactly `T` rounds (unless its observer stops it),
    /// because β and the guarantee are tuned to `T`. Default 500.
    pub max_iterations: usize,
    /// Planner of each round (default: policy iteration, exact).
    pub planner: Planner,
}

impl Default for Mwal {
    fn default() -> Self {
        Mwal {
            max_iterations: 500,
            planner: Planner::PolicyIteration,
        }
    }
}

/// One MWAL round.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MwalRound {
    /// `t = 1, 2, …`.
    pub round: usize,
    /// `w⁽ᵗ⁾ ∈ Δ_k`.
    pub weights: Vec<f64>,
    /// `μ⁽ᵗ⁾ = μ(π⁽ᵗ⁾)`, exact.
    pub feature_expectations: Vec<f64>,
    /// The losses `G̃(i, μ⁽ᵗ⁾) ∈ [0, 1]` of the weight player.
    pub losses: Vec<f64>,
    /// The round's game value `w⁽ᵗ⁾·(μ⁽ᵗ⁾ − μ_E)` (`≥ v* − ε_P` by the best response).
    pub game_value: f64,
    /// Certified `‖V*_w − V^{π⁽ᵗ⁾}_w‖∞` for `w = w⁽ᵗ⁾`.
    pub policy_loss_bound: f64,
    /// Proven `‖μ⁽ᵗ⁾ − μ(π⁽ᵗ⁾)‖∞`.
    pub feature_error: f64,
}

/// The answer of [`Mwal::fit`] with its evidence.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MwalOutcome {
    /// Rounds in order.
    pub rounds: Vec<MwalRound>,
    /// The uniform mixture of `π⁽¹⁾…π⁽ᵀ⁾` (weights `1/T`) and its stationarised policy.
    pub mixture: Mixture,
    /// `β = 1/(1 + √(2 ln k/T))` (1 when `k = 1`).
    pub beta: f64,
    /// `min_i (μ(ψ̄) − μ_E)_i` (`≤ v*`).
    pub margin: f64,
    /// `Δ_T = √(2 ln k/T) + ln k/T` (docs/theory.md §3.1).
    pub delta: f64,
    /// The realised average regret of the weight player,
    /// `(1/T)(Σ_t w⁽ᵗ⁾·ℓ_t − min_i Σ_t ℓ_t(i))` with `ℓ_t = G̃(·, μ⁽ᵗ⁾)` (`≤ Δ_T` by docs/theory.md §3.1).
    pub regret: f64,
    /// `ε_P`: the mean of the rounds' certified policy losses.
    pub planning_error: f64,
    /// `ε_F`: the largest of the rounds' proven feature errors.
    pub feature_error: f64,
    /// `ε_P + 2ε_F + (4/(1−γ))·Δ_T`, so that `margin ≥ v* − slack`. If the observer stopped the
    /// run after `T' < T` rounds, `Δ_T` is replaced by Freund & Schapire's bound for `T'`
    /// rounds at this β, `((ln(1/β) L + ln k)/(1−β) − L)/T'` with `L = min_i Σ_t ℓ_t(i)`.
    pub slack: f64,
    /// A certified upper bound on `v*` from the game: `min_t (game_value_t + ε_P,t + ε_F,t)`.
    pub value_upper: f64,
    /// [`Termination::Completed`] when all `T` rounds ran (the normal end: MWAL has no
    /// tolerance, `T` fixes β and the slack) or [`Termination::Stopped`] (observer).
    pub termination: Termination,
    /// The reward `w̄·φ` of the weight player's average strategy `w̄ = (1/T)Σ_t w⁽ᵗ⁾ ∈ Δ_k`.
    pub reward: LearnedReward,
    /// The mixture's stationarised Markov policy ([`Mixture::stationary`]).
    pub policy: Policy,
    /// Rounds run (`rounds.len()`).
    pub iterations: usize,
}

impl MwalOutcome {
    /// The explicit lower bound `v* − slack` on `min_i (μ(ψ̄) − μ_E)_i`, given `v*`.
    pub fn lower_bound(&self, game_value: f64) -> f64 {
        game_value - self.slack
    }
}

/// The weight player's average strategy `(1/T)Σ_t w⁽ᵗ⁾ ∈ Δ_k`.
fn average_weights(rounds: &[MwalRound]) -> Vec<f64> {
    let k = rounds.first().map_or(0, |r| r.weights.len());
    let mut w = vec![0.0; k];
    let c = 1.0 / rounds.len() as f64;
    for r in rounds {
        for (o, x) in w.iter_mut().zip(&r.weights) {
            *o += c * x;
        }
    }
    w
}

/// `β = 1/(1 + √(2 ln k/T))`.
pub fn mwal_beta(k: usize, rounds: usize) -> f64 {
    1.0 / (1.0 + (2.0 * (k as f64).ln() / rounds as f64).sqrt())
}

/// `Δ_T = √(2 ln k/T) + ln k/T`.
pub fn mwal_delta(k: usize, rounds: usize) -> f64 {
    let lk = (k as f64).ln();
    (2.0 * lk / rounds as f64).sqrt() + lk / rounds as f64
}

super::apprenticeship::impl_irl_method!(Mwal, |_| "mwal");

impl Mwal {
    /// Sets the number of rounds `T`.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }
    /// Sets the planner.
    pub fn with_planner(mut self, planner: Planner) -> Self {
        self.planner = planner;
        self
    }

    /// Checks the settings (`max_iterations ≥ 1`, the planner).
    pub fn check(&self) -> Result<()> {
        if self.max_iterations == 0 {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
        self.planner.check()
    }

    /// Checks the inputs: state features in `[−1, 1]^k`, `expert` of length `k` with
    /// `|μ_{E,i}| ≤ 1/(1−γ)`.
    fn check_inputs(&self, mdp: &Mdp, expert: &[f64]) -> Result<()> {
        let phi = checked_features(mdp, expert, "mwal")?;
        let k = phi.dim();
        if let Some(i) = phi.data().iter().position(|x| x.abs() > 1.0) {
            return Err(ModelError::BadFeatures {
                reason: format!(
                    "mwal needs features in [−1, 1]: feature {} of state {} is {} (rescale the feature map)",
                    i % k,
                    i / k,
                    phi.data()[i]
                ),
            }
            .into());
        }
        let bound = 1.0 / (1.0 - mdp.discount());
        if let Some(i) = expert.iter().position(|x| x.abs() > bound * (1.0 + 1e-12)) {
            return Err(Error::setting(
                "expert_features",
                format!(
                    "entry {i} is {}, outside [−1/(1−γ), 1/(1−γ)] = ±{bound} (no policy has such feature expectations with φ ∈ [−1, 1])",
                    expert[i]
                ),
            ));
        }
        Ok(())
    }

    /// Runs MWAL on the expert's feature expectations (given, exact from a policy, or
    /// estimated from demonstrations on the model with their empirical start distribution,
    /// [`ExpertData::feature_expectations`]).
    pub fn fit<'a>(&self, mdp: &Mdp, expert: impl Into<ExpertData<'a>>) -> Result<MwalOutcome> {
        self.fit_observed(mdp, expert, &mut |_| ControlFlow::Continue(()))
    }

    /// [`Mwal::fit`], calling `observer` after every round (it may stop the run).
    pub fn fit_observed<'a>(
        &self,
        mdp: &Mdp,
        expert: impl Into<ExpertData<'a>>,
        observer: RoundObserver<'_, MwalRound>,
    ) -> Result<MwalOutcome> {
        self.check()?;
        let given = given_or_estimated(mdp, expert.into(), "mwal")?;
        let (mdp, expert): (&Mdp, &[f64]) = (&given.model, &given.mu);
        self.check_inputs(mdp, expert)?;
        let phi = checked_features(mdp, expert, "mwal")?;
        let k = phi.dim();
        let g = mdp.discount();
        let big_t = self.max_iterations;
        let beta = if k == 1 { 1.0 } else { mwal_beta(k, big_t) };
        let ln_beta = beta.ln();
        let mut log_w = vec![0.0f64; k];
        let mut cum_loss = vec![0.0f64; k];
        let mut cum_expected = 0.0f64;
        // Grown as the rounds run (not reserved for `T` up front: a huge `T` must not abort).
        let mut rounds: Vec<MwalRound> = Vec::new();
        let mut policies: Vec<Policy> = Vec::new();
        let mut mixed = vec![0.0; mdp.n_rows()];
        let mut value_upper = f64::INFINITY;
        let termination = loop {
            let t = rounds.len() + 1;
            let top = log_w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mut w: Vec<f64> = log_w.iter().map(|l| (l - top).exp()).collect();
            let total: f64 = w.iter().sum();
            for x in &mut w {
                *x /= total;
            }
            let planned = self.planner.plan(mdp, phi, &w)?;
            let policy = Policy::Deterministic(planned.policy);
            let measured = measure(mdp, phi, &policy)?;
            let mut losses = Vec::with_capacity(k);
            for (i, (&mu, &me)) in measured.features.iter().zip(expert).enumerate() {
                let l = ((1.0 - g) * (mu - me) + 2.0) / 4.0;
                if !(-1e-9..=1.0 + 1e-9).contains(&l) {
                    return Err(Error::NonFinite {
                        context: format!(
                            "mwal round {t}: loss G̃({i}) = {l} outside [0, 1] (μ = {mu}, μ_E = {me})"
                        ),
                    });
                }
                losses.push(l.clamp(0.0, 1.0));
            }
            let diff: Vec<f64> = measured
                .features
                .iter()
                .zip(expert)
                .map(|(a, b)| a - b)
                .collect();
            let game_value = dot(&w, &diff);
            value_upper = value_upper.min(game_value + planned.loss_bound + measured.error);
            cum_expected += dot(&w, &losses);
            for i in 0..k {
                cum_loss[i] += losses[i];
                log_w[i] += losses[i] * ln_beta;
            }
            for (o, x) in mixed.iter_mut().zip(&measured.state_action) {
                *o += x;
            }
            policies.push(policy);
            let round = MwalRound {
                round: t,
                weights: w,
                feature_expectations: measured.features,
                losses,
                game_value,
                policy_loss_bound: planned.loss_bound,
                feature_error: measured.error,
            };
            let flow = observer(&round);
            rounds.push(round);
            if t >= big_t {
                break Termination::Completed;
            }
            if flow.is_break() {
                break Termination::Stopped;
            }
        };
        let done = rounds.len();
        let c = 1.0 / done as f64;
        for x in &mut mixed {
            *x *= c;
        }
        let features: Vec<Vec<f64>> = rounds
            .iter()
            .map(|r| r.feature_expectations.clone())
            .collect();
        let mixture = Mixture::new(mdp, policies, features, &mixed, vec![c; done], "mwal")?;
        let margin = mixture
            .feature_expectations
            .iter()
            .zip(expert)
            .map(|(a, b)| a - b)
            .fold(f64::INFINITY, f64::min);
        let l_min = cum_loss.iter().copied().fold(f64::INFINITY, f64::min);
        let regret = (cum_expected - l_min) / done as f64;
        let delta = if k == 1 { 0.0 } else { mwal_delta(k, big_t) };
        let regret_bound = if k == 1 {
            0.0
        } else if termination == Termination::Completed {
            delta
        } else {
            ((-ln_beta * l_min + (k as f64).ln()) / (1.0 - beta) - l_min) / done as f64
        };
        let planning_error = rounds.iter().map(|r| r.policy_loss_bound).sum::<f64>() * c;
        let feature_error = rounds
            .iter()
            .map(|r| r.feature_error)
            .fold(0.0f64, f64::max);
        let slack = planning_error + 2.0 * feature_error + 4.0 / (1.0 - g) * regret_bound;
        let reward = LearnedReward::linear(mdp, average_weights(&rounds))?;
        Ok(MwalOutcome {
            reward,
            policy: mixture.stationary.clone(),
            iterations: rounds.len(),
            rounds,
            mixture,
            beta,
            margin,
            delta,
            regret,
            planning_error,
            feature_error,
            slack,
            value_upper,
            termination,
        })
    }
}
