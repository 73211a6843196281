//! The imitation-learning families of docs/theory.md §2 (IL1–IL5 and FlipChain; docs/environments.md §6)
//! as named constructors with their exact parameters and closed forms.
//!
//! **Conventions** (docs/theory.md §0, finite horizon): steps `t = 1..T` in the formulas (the library's
//! arrays are 0-based, step `t` is index `t − 1`); costs `C(s, a) ∈ [0, 1]` are minimised and
//! the model stores them as rewards `r = −C` with `γ = 1` and horizon `T`, so
//! `J(π) = E[Σ_t C(s_t, a_t)] = −(the model's return)`; the expert `E` is deterministic and
//! stationary and is returned as one action per state; `observation[s] = o(s)` is the
//! observation map of the tabular learner class `π(a|o)` (the identity unless a family aliases
//! states). Every family has two actions per state, so "the other action" is unique.
//!
//! Each constructor returns an [`ImitationFamily`] (model, costs, expert, observation map) and
//! the closed-form quantities docs/theory.md gives. `learner_error[s]` is the probability with which
//! the family's reference learner deviates from the expert in state `s` (the
//! controlled-error learner of [`crate::imitate::ControlledError`]); the closed forms are for
//! that learner.
//!
//! From the command line, `apprentice env start-cliff|…|aliased-cliff-edge` writes a family's
//! model with its observation map as the file's `observations` (docs/formats.md), which
//! `apprentice imitate` gives the learner, and `imitate … --learner controlled-error --epsilon ε`
//! is the controlled-error classifier; the defaults are the worked examples (IL4 and IL5 at
//! `T = 20`, IL5's `p = 0.05`, `c_A = 0.1`; `ε = 10⁻⁴`, docs/compounding-errors.md, which shows
//! the commands that reproduce its numbers).
//!
//! ```
//! use apprentice::envs::imitation::uniform_cliff;
//! let il2 = uniform_cliff(64, 1e-4)?;
//! // J_BC = T − (1−ε)(1 − (1−ε)^T)/ε ≤ εT(T+1)/2 = Σ_t (T−t+1)ε ≤ T²ε.
//! assert!(il2.learner_cost <= il2.refined_bound && il2.refined_bound <= il2.crude_bound);
//! assert_eq!(il2.family.expert, vec![0, 0]);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::gridworld::check_probability as check_unit;
use crate::error::{Error, Result};
use crate::mdp::{Mdp, Rewards};

/// A finite-horizon imitation problem with a deterministic stationary expert.
#[derive(Debug, Clone)]
pub struct ImitationFamily {
    /// Family name as in docs/theory.md (e.g. `"IL1 StartCliff"`).
    pub name: &'static str,
    /// The model: rewards `−C`, `γ = 1`, horizon `T`, the family's start distribution.
    pub mdp: Mdp,
    /// Cost `C(s, a)` per row (state-major), in `[0, 1]`.
    pub cost: Vec<f64>,
    /// The expert `E(s)`, one action per state.
    pub expert: Vec<u32>,
    /// Observation `o(s)` per state (identity unless the family aliases states).
    pub observation: Vec<u32>,
    /// Number of observations.
    pub n_observations: usize,
}

impl ImitationFamily {
    /// The horizon `T`.
    pub fn horizon(&self) -> usize {
        self.mdp
            .horizon()
            .expect("imitation families have a horizon")
    }
}

fn check_horizon(horizon: usize) -> Result<()> {
    crate::error::check_limit("horizon", Some(horizon))
}

/// Builds a two-action family from its successor rows (state-major), costs per row, start
/// distribution, expert and observation map.
fn build(
    name: &'static str,
    rows: Vec<Vec<(usize, f64)>>,
    cost: Vec<f64>,
    initial: Vec<f64>,
    horizon: usize,
    expert: Vec<u32>,
    observation: Vec<u32>,
) -> Result<ImitationFamily> {
    let n = initial.len();
    let rewards: Vec<f64> = cost.iter().map(|c| -c).collect();
    let mdp = Mdp::builder(n, 2)
        .transitions_rows(rows)
        .rewards(Rewards::PerRow(rewards))
        .discount(1.0)
        .horizon(Some(horizon))
        .initial(initial)
        .build()?;
    let n_observations = observation
        .iter()
        .map(|&o| o as usize + 1)
        .max()
        .unwrap_or(0);
    Ok(ImitationFamily {
        name,
        mdp,
        cost,
        expert,
        observation,
        n_observations,
    })
}

/// `1 − (1 − x)^k`, accurately for small `x` (`−expm1(k·ln(1 − x))`).
fn one_minus_pow(x: f64, k: usize) -> f64 {
    if x >= 1.0 {
        return if k == 0 { 0.0 } else { 1.0 };
    }
    -(k as f64 * (-x).ln_1p()).exp_m1()
}

/// `Σ_{t=1}^{T} (1 − x)^t = (1 − x)(1 − (1 − x)^T)/x` (and `T` at `x = 0`).
fn geometric_sum(x: f64, horizon: usize) -> f64 {
    if x == 0.0 {
        return horizon as f64;
    }
    (1.0 - x) * one_minus_pow(x, horizon) / x
}

// ---------------------------------------------------------------------------------------------

/// IL1 "StartCliff" (docs/theory.md §2.1; exactly tight for behaviour cloning).
#[derive(Debug, Clone)]
pub struct StartCliff {
    /// States `s0 = 0` (start), `g = 1`, `b = 2`.
    pub family: ImitationFamily,
    /// The expert-distribution error `ε` (average over steps).
    pub epsilon: f64,
    /// The learner's error at `s0`: `p = Tε`.
    pub p: f64,
    /// The reference learner's deviation probability per state: `(p, 0, 0)`.
    pub learner_error: Vec<f64>,
    /// `ε_t` on the expert's distribution: `ε_1 = p`, `ε_t = 0` for `t ≥ 2`.
    pub epsilon_t: Vec<f64>,
    /// `J(π) − J(π*) = pT = T²ε` (exact).
    pub excess_cost: f64,
    /// The refined bound `Σ_t (T − t + 1) ε_t = pT` (attained).
    pub refined_bound: f64,
    /// `T²ε` (attained).
    pub crude_bound: f64,
}

/// IL1 "StartCliff": states `s0 = 0`, `g = 1`, `b = 2`, start `s0`. At `s0` the expert action
/// 0 leads to `g` (cost 0) and action 1 to `b` (cost 1); `g` is absorbing, cost 0 under the
/// expert action 0 and 1 under action 1 (the 0-1 disagreement); `b` is absorbing with cost 1
/// for both actions. Expert: action 0 everywhere; `J* = 0`. The reference learner errs at `s0`
/// with probability `p = Tε` (needs `Tε ≤ 1`; the error names `epsilon`) and is perfect
/// elsewhere, so `J(π) − J* = pT = T²ε`, which equals the refined bound.
pub fn start_cliff(horizon: usize, epsilon: f64) -> Result<StartCliff> {
    check_horizon(horizon)?;
    check_unit("epsilon", epsilon)?;
    let t = horizon as f64;
    let p = t * epsilon;
    if p > 1.0 {
        return Err(Error::setting(
            "epsilon",
            format!("StartCliff needs Tε ≤ 1, got T = {horizon}, ε = {epsilon}"),
        ));
    }
    let rows = vec![
        vec![(1, 1.0)], // s0, expert → g
        vec![(2, 1.0)], // s0, other → b
        vec![(1, 1.0)], // g stays
        vec![(1, 1.0)],
        vec![(2, 1.0)], // b absorbing
        vec![(2, 1.0)],
    ];
    let cost = vec![0.0, 1.0, 0.0, 1.0, 1.0, 1.0];
    let family = build(
        "IL1 StartCliff",
        rows,
        cost,
        vec![1.0, 0.0, 0.0],
        horizon,
        vec![0, 0, 0],
        vec![0, 1, 2],
    )?;
    let mut epsilon_t = vec![0.0; horizon];
    epsilon_t[0] = p;
    Ok(StartCliff {
        family,
        epsilon,
        p,
        learner_error: vec![p, 0.0, 0.0],
        epsilon_t,
        excess_cost: p * t,
        refined_bound: p * t,
        crude_bound: t * t * epsilon,
    })
}

/// IL2 "UniformCliff" (docs/theory.md §2.1; quadratic scaling of behaviour cloning).
#[derive(Debug, Clone)]
pub struct UniformCliff {
    /// States `g = 0` (start), `b = 1`.
    pub family: ImitationFamily,
    /// The learner's error at `g` (the only state the expert visits).
    pub epsilon: f64,
    /// The reference (BC) learner: errs with probability `ε` at `g`, always at `b`: `(ε, 1)`.
    pub learner_error: Vec<f64>,
    /// `J_BC = T − (1−ε)(1 − (1−ε)^T)/ε` (exact; `J* = 0`).
    pub learner_cost: f64,
    /// `εT(T+1)/2 = Σ_t (T − t + 1)ε`.
    pub refined_bound: f64,
    /// `T²ε`.
    pub crude_bound: f64,
}

/// The IL2/IL3 dynamics: `g = 0`, `b = 1`; action 0 (the expert's) at `g` stays, action 1 moves
/// to `b`; at `b` action 0 returns to `g` and action 1 stays; cost = the mistake indicator
/// `1[a ≠ 0]`; start `g`.
fn cliff_pair(name: &'static str, horizon: usize) -> Result<ImitationFamily> {
    check_horizon(horizon)?;
    let rows = vec![
        vec![(0, 1.0)],
        vec![(1, 1.0)],
        vec![(0, 1.0)],
        vec![(1, 1.0)],
    ];
    build(
        name,
        rows,
        vec![0.0, 1.0, 0.0, 1.0],
        vec![1.0, 0.0],
        horizon,
        vec![0, 0],
        vec![0, 1],
    )
}

/// IL2 "UniformCliff": states `g = 0`, `b = 1` (see the module docs for the dynamics: the
/// expert action 0 stays at `g` and returns from `b` to `g`; action 1 moves to / stays at `b`;
/// cost `1[a ≠ 0]`). The BC learner errs with probability `ε` at `g` and, having no data at
/// `b`, always errs there: `J_BC = T − (1−ε)(1 − (1−ε)^T)/ε ≤ εT(T+1)/2 ≤ T²ε`.
pub fn uniform_cliff(horizon: usize, epsilon: f64) -> Result<UniformCliff> {
    check_unit("epsilon", epsilon)?;
    let family = cliff_pair("IL2 UniformCliff", horizon)?;
    let t = horizon as f64;
    Ok(UniformCliff {
        family,
        epsilon,
        learner_error: vec![epsilon, 1.0],
        learner_cost: t - geometric_sum(epsilon, horizon),
        refined_bound: epsilon * t * (t + 1.0) / 2.0,
        crude_bound: t * t * epsilon,
    })
}

/// IL3 "RecoveryChain" (docs/theory.md §2.2; the own-distribution bound with `u = 1`).
#[derive(Debug, Clone)]
pub struct RecoveryChain {
    /// The IL2 dynamics.
    pub family: ImitationFamily,
    /// The learner's error in both states.
    pub epsilon: f64,
    /// `(ε, ε)`.
    pub learner_error: Vec<f64>,
    /// `u = max_{t,s,a} A^E_t(s,a) = 1`.
    pub u: f64,
    /// `J − J* = Tε` (exact).
    pub learner_cost: f64,
    /// `uTε = Tε` (attained).
    pub bound: f64,
}

/// IL3 "RecoveryChain": the IL2 model, with a learner that errs with probability `ε` in both
/// `g` and `b` (what forward training or DAgger would learn). `u = 1` and
/// `J − J* = Tε = uTε` exactly.
pub fn recovery_chain(horizon: usize, epsilon: f64) -> Result<RecoveryChain> {
    check_unit("epsilon", epsilon)?;
    let family = cliff_pair("IL3 RecoveryChain", horizon)?;
    let t = horizon as f64;
    Ok(RecoveryChain {
        family,
        epsilon,
        learner_error: vec![epsilon, epsilon],
        u: 1.0,
        learner_cost: t * epsilon,
        bound: t * epsilon,
    })
}

/// IL3′ "AbsorbingCliff" (docs/theory.md §2.2; `u = T − 1` brings back `T²`).
#[derive(Debug, Clone)]
pub struct AbsorbingCliff {
    /// States `g = 0` (start), `b = 1`.
    pub family: ImitationFamily,
    /// The learner's error at `g`.
    pub epsilon: f64,
    /// `(ε, 0)`.
    pub learner_error: Vec<f64>,
    /// `u = T − 1`.
    pub u: f64,
    /// `J = Σ_{t=1}^T (1 − (1−ε)^{t−1})` (exact; `J* = 0`).
    pub learner_cost: f64,
    /// The learner's own-distribution error `(1/T) Σ_t (1−ε)^{t−1} ε = (1 − (1−ε)^T)/T`.
    pub own_error: f64,
    /// `uTε_own = (T − 1)(1 − (1−ε)^T) ≤ (T − 1)Tε`.
    pub bound: f64,
}

/// IL3′ "AbsorbingCliff": states `g = 0`, `b = 1`, start `g`; at `g` action 0 (expert) stays
/// and action 1 moves to `b`; `b` is absorbing for both actions; state cost `C(s, a) = 1[s = b]`.
/// Expert: action 0 everywhere, `J* = 0`, `u = T − 1` (one deviation at `t = 1` costs every
/// later step). A learner with error `ε` at `g` (perfect at `b`, where all actions are equal)
/// gets `J = Σ_t (1 − (1−ε)^{t−1}) ≈ εT(T−1)/2 ≤ uTε`.
pub fn absorbing_cliff(horizon: usize, epsilon: f64) -> Result<AbsorbingCliff> {
    check_horizon(horizon)?;
    check_unit("epsilon", epsilon)?;
    let rows = vec![
        vec![(0, 1.0)],
        vec![(1, 1.0)],
        vec![(1, 1.0)],
        vec![(1, 1.0)],
    ];
    let family = build(
        "IL3' AbsorbingCliff",
        rows,
        vec![0.0, 0.0, 1.0, 1.0],
        vec![1.0, 0.0],
        horizon,
        vec![0, 0],
        vec![0, 1],
    )?;
    let t = horizon as f64;
    // Σ_{t=1}^T (1 − (1−ε)^{t−1}) = T − Σ_{k=0}^{T−1} (1−ε)^k.
    let learner_cost = t - (1.0 + geometric_sum(epsilon, horizon - 1));
    let own_error = one_minus_pow(epsilon, horizon) / t;
    Ok(AbsorbingCliff {
        family,
        epsilon,
        learner_error: vec![epsilon, 0.0],
        u: t - 1.0,
        learner_cost,
        own_error,
        bound: (t - 1.0) * t * own_error,
    })
}

/// IL4 "Oscillator" (docs/theory.md §2.5; Follow-the-Leader is not no-regret on linear losses).
#[derive(Debug, Clone)]
pub struct Oscillator {
    /// States `A = 0` (start), `B = 1`, one shared observation.
    pub family: ImitationFamily,
    /// `u = 1` (C = e).
    pub u: f64,
    /// The minimiser `q* = ½ + 1/(4(T − 1))` of [`Oscillator::cost_of`] over `q ∈ [0, 1]`
    /// (for `T ≥ 2`; `q* = 1` at `T = 1`).
    pub q_star: f64,
}

impl Oscillator {
    /// `J(q) = (1 − q) + (T − 1)[(1 − q)² + q²]` for the stationary learner `q = π(0|o)`.
    pub fn cost_of(&self, q: f64) -> f64 {
        let t = self.family.horizon() as f64;
        (1.0 - q) + (t - 1.0) * ((1.0 - q) * (1.0 - q) + q * q)
    }
}

/// IL4 "Oscillator": states `A = 0` and `B = 1` share the observation 0; start `A`; action 0
/// leads to `B` and action 1 to `A`, from either state. Expert `A → 0`, `B → 1` (it alternates
/// at zero cost); `C = e`: `C(A, 1) = C(B, 0) = 1`, other costs 0. `J(0) = T`, `J(1) = T − 1`.
pub fn oscillator(horizon: usize) -> Result<Oscillator> {
    check_horizon(horizon)?;
    let rows = vec![
        vec![(1, 1.0)],
        vec![(0, 1.0)],
        vec![(1, 1.0)],
        vec![(0, 1.0)],
    ];
    let family = build(
        "IL4 Oscillator",
        rows,
        vec![0.0, 1.0, 1.0, 0.0],
        vec![1.0, 0.0],
        horizon,
        vec![0, 1],
        vec![0, 0],
    )?;
    let q_star = if horizon >= 2 {
        0.5 + 1.0 / (4.0 * (horizon as f64 - 1.0))
    } else {
        1.0
    };
    Ok(Oscillator {
        family,
        u: 1.0,
        q_star,
    })
}

/// IL5 "AliasedCliffEdge" (docs/theory.md §2.6; AggreVaTe beats DAgger).
#[derive(Debug, Clone)]
pub struct AliasedCliffEdge {
    /// States `A = 0`, `B = 1` (shared observation 0) and `X = 2` (crashed, observation 1).
    pub family: ImitationFamily,
    /// Probability `p` of drawing `B`.
    pub p: f64,
    /// The cost `c_A = C(A, 1)`.
    pub c_a: f64,
    /// `u = T − 1`.
    pub u: f64,
    /// `J(q = 1) = T − (1 − (1−p)^T)/p`: what DAgger with the 0-1 loss converges to.
    pub dagger_cost: f64,
    /// `J(q = 0) = T(1 − p)c_A`: what AggreVaTe converges to (when `c_A < threshold`).
    pub aggrevate_cost: f64,
    /// AggreVaTe prefers `q = 0` on the expert's distribution whenever
    /// `c_A < p(T − 1)/(2(1 − p))`.
    pub threshold: f64,
    /// DAgger's bound `uTε_N = (T − 1)Tp` with `ε_N = p` (the expert-distribution error of `q = 1`).
    pub dagger_bound: f64,
}

impl AliasedCliffEdge {
    /// `J(q) = Σ_{t=1}^T [n_t(1 − p)(1 − q)c_A + (1 − n_t)]`, `n_t = (1 − pq)^{t−1}`, for the
    /// learner `q = π(0|o)` (any action at `X`).
    pub fn cost_of(&self, q: f64) -> f64 {
        let horizon = self.family.horizon();
        let mut j = 0.0;
        let mut n_t = 1.0;
        for _ in 0..horizon {
            j += n_t * (1.0 - self.p) * (1.0 - q) * self.c_a + (1.0 - n_t);
            n_t *= 1.0 - self.p * q;
        }
        j
    }
}

/// IL5 "AliasedCliffEdge": states `A = 0` and `B = 1` share observation 0, `X = 2` (crashed,
/// absorbing, cost 1 per step) has observation 1. The start and every draw is
/// `{A: 1 − p, B: p}`. From `A` (any action) or from `B` under action 1 the next state is drawn;
/// from `B` action 0 leads to `X`. Costs `C(A, 1) = c_A`, other costs outside `X` are 0.
/// Expert `A → 0`, `B → 1` (and `X → 0`): `J* = 0`, `u = T − 1`. docs/theory.md's numbers:
/// `T = 20`, `p = 0.05`, `c_A = 0.1` give `J(1) = 7.170` (DAgger) and `J(0) = 1.900`
/// (AggreVaTe). Needs `p ∈ (0, 1)` and `c_A ∈ [0, 1]`.
pub fn aliased_cliff_edge(horizon: usize, p: f64, c_a: f64) -> Result<AliasedCliffEdge> {
    check_horizon(horizon)?;
    if !(p.is_finite() && p > 0.0 && p < 1.0) {
        return Err(Error::setting("p", format!("must be in (0, 1), got {p}")));
    }
    check_unit("c_a", c_a)?;
    let draw = vec![(0, 1.0 - p), (1, p)];
    let rows = vec![
        draw.clone(),
        draw.clone(),
        vec![(2, 1.0)],
        draw,
        vec![(2, 1.0)],
        vec![(2, 1.0)],
    ];
    let family = build(
        "IL5 AliasedCliffEdge",
        rows,
        vec![0.0, c_a, 0.0, 0.0, 1.0, 1.0],
        vec![1.0 - p, p, 0.0],
        horizon,
        vec![0, 1, 0],
        vec![0, 0, 1],
    )?;
    let t = horizon as f64;
    Ok(AliasedCliffEdge {
        family,
        p,
        c_a,
        u: t - 1.0,
        dagger_cost: t - one_minus_pow(p, horizon) / p,
        aggrevate_cost: t * (1.0 - p) * c_a,
        threshold: p * (t - 1.0) / (2.0 * (1.0 - p)),
        dagger_bound: (t - 1.0) * t * p,
    })
}

/// FlipChain (Kääriäinen 2006, quoted in Ross et al. 2011; docs/theory.md §2.1).
#[derive(Debug, Clone)]
pub struct FlipChain {
    /// States `0` (predictions correct), `1` (an odd number of errors so far).
    pub family: ImitationFamily,
    /// The per-step flip probability `ε`.
    pub epsilon: f64,
    /// The learner keeps its prediction with probability `1 − ε` in both states: deviation
    /// probabilities `(ε, 1 − ε)`.
    pub learner_error: Vec<f64>,
    /// Expected mistakes `Σ_{t=1}^T (1 − (1−2ε)^t)/2 = T/2 − (1 − (1−2ε)^{T+1})/(4ε) + ½`.
    pub expected_mistakes: f64,
    /// `εT(T+1)/2` (the refined BC bound: `ε_t = ε` at every step).
    pub refined_bound: f64,
    /// `T²ε`.
    pub crude_bound: f64,
}

/// FlipChain as an MDP: the state is the parity of the learner's errors so far; action 0
/// "keep" and action 1 "flip" lead to `s XOR a`; the cost is the mistake indicator
/// `C(s, a) = 1[s XOR a = 1]`. Expert: keep at 0, flip back at 1 (`E(s) = s`), cost 0. The
/// learner flips with probability `ε` whatever the state, so an error persists until another
/// error flips it back. Needs `ε ≤ ½`.
pub fn flip_chain(horizon: usize, epsilon: f64) -> Result<FlipChain> {
    check_horizon(horizon)?;
    check_unit("epsilon", epsilon)?;
    if epsilon > 0.5 {
        return Err(Error::setting(
            "epsilon",
            format!("FlipChain needs ε ≤ ½, got {epsilon}"),
        ));
    }
    let rows = vec![
        vec![(0, 1.0)],
        vec![(1, 1.0)],
        vec![(1, 1.0)],
        vec![(0, 1.0)],
    ];
    let family = build(
        "FlipChain",
        rows,
        vec![0.0, 1.0, 1.0, 0.0],
        vec![1.0, 0.0],
        horizon,
        vec![0, 1],
        vec![0, 1],
    )?;
    let t = horizon as f64;
    // Σ_{t=1}^T (1 − x^t)/2 with x = 1 − 2ε.
    let expected_mistakes = (t - geometric_sum(2.0 * epsilon, horizon)) / 2.0;
    Ok(FlipChain {
        family,
        epsilon,
        learner_error: vec![epsilon, 1.0 - epsilon],
        expected_mistakes,
        refined_bound: epsilon * t * (t + 1.0) / 2.0,
        crude_bound: t * t * epsilon,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_are_checked() {
        assert!(matches!(
            start_cliff(0, 0.1),
            Err(Error::Setting {
                name: "horizon",
                ..
            })
        ));
        assert!(matches!(
            start_cliff(20, 0.1),
            Err(Error::Setting {
                name: "epsilon",
                ..
            })
        ));
        assert!(uniform_cliff(5, f64::NAN).is_err());
        assert!(matches!(
            aliased_cliff_edge(20, 0.0, 0.1),
            Err(Error::Setting { name: "p", .. })
        ));
        assert!(matches!(
            aliased_cliff_edge(20, 0.05, 1.5),
            Err(Error::Setting { name: "c_a", .. })
        ));
        assert!(flip_chain(5, 0.6).is_err());
    }

    #[test]
    fn theory_numbers() {
        // docs/theory.md §2.6: J = 7.170 and 1.900 at T = 20, p = 0.05, c_A = 0.1; bound 19.
        let il5 = aliased_cliff_edge(20, 0.05, 0.1).unwrap();
        assert!((il5.dagger_cost - 7.170).abs() < 5e-4);
        assert!((il5.aggrevate_cost - 1.9).abs() < 1e-12);
        assert!((il5.dagger_bound - 19.0).abs() < 1e-12);
        assert!((il5.cost_of(1.0) - il5.dagger_cost).abs() < 1e-12);
        assert!((il5.cost_of(0.0) - il5.aggrevate_cost).abs() < 1e-12);
        assert!(il5.c_a < il5.threshold);
        // docs/theory.md §2.5: J(0) = 20, J(1) = 19 at T = 20.
        let il4 = oscillator(20).unwrap();
        assert_eq!(il4.cost_of(0.0), 20.0);
        assert_eq!(il4.cost_of(1.0), 19.0);
        assert_eq!(il4.family.n_observations, 1);
        // FlipChain: the two closed forms agree.
        let fc = flip_chain(50, 0.01).unwrap();
        let (t, x) = (50.0f64, 0.98f64);
        let other = t / 2.0 - (1.0 - x.powi(51)) / (4.0 * 0.01) + 0.5;
        assert!((fc.expected_mistakes - other).abs() < 1e-12);
        // IL3′: J by the sum form.
        let il3p = absorbing_cliff(10, 0.1).unwrap();
        let direct: f64 = (1..=10).map(|t| 1.0 - 0.9f64.powi(t - 1)).sum();
        assert!((il3p.learner_cost - direct).abs() < 1e-12);
    }
}
