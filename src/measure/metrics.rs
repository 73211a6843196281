//! Metrics for learned rewards and policies, all **exact given the model** (linear solves and
//! dynamic programming, no sampling), with the proven rounding bounds of the planners they use.
//!
//! Objective: a model without a horizon is discounted (`J(π) = ρᵀV^π`, docs/theory.md §0); a model with a
//! horizon `T` is finite-horizon (`J(π) = ρᵀV^π_0`, steps `0..T`, the model's `γ`, possibly 1), and
//! stationary policies are then applied at every step. Non-stationary policies need a horizon.
//!
//! | metric | definition | reference |
//! |---|---|---|
//! | [`ExpectedValueDifference`] | `EVD = ρᵀ(V*_R − V^{π̂}_R)`, `π̂` (soft-)optimal for the learned `R̂` | Levine, Popović & Koltun 2011 |
//! | [`feature_expectation_distance`] | `‖μ(π̂) − μ_E‖₂` | Abbeel & Ng 2004 |
//! | [`misprediction_rate`] | `Σ_s w(s) (1 − Σ_a π̂(a|s) π_E(a|s))` | Levine et al. 2011 |
//! | [`policy_l1_distance`] | `Σ_s w(s) ‖π̂(·|s) − π_E(·|s)‖₁` | |
//! | [`reward_l2_distances`] | `‖R̂ − R‖₂`, mean-matched, moment-matched | Levine et al. 2011 |
//! | [`normalised_performance`] | `(J(π̂) − J(unif))/(J(π_E) − J(unif))` | Abbeel & Ng 2004 (Fig. 4.2 of the seed report) |
//! | [`epic`](super::epic) | EPIC pseudometric | Gleave et al. 2021 |
//!
//! EVD is `≥ 0` (`V^π ≤ V*` for every policy) and invariant to potential shaping of the learned
//! reward (its optimal and soft-optimal policies are unchanged: `proofs/shaping_invariance.md`),
//! and the hard EVD also to positive scaling. Ties in the learner's greedy policy break to the
//! lowest action index (on the computed Q-values); for learned rewards with genuine ties (a
//! constant reward, say) prefer the soft learner, whose policy is unique.
//!
//! ```
//! use apprentice::mdp::{Mdp, Policy, Rewards};
//! use apprentice::measure::metrics::{normalised_performance, ExpectedValueDifference};
//! // State 0: action 0 stays (reward 0), action 1 moves to the absorbing state 1 (reward 1).
//! // γ = 0.9: V* = (9, 10), reached by "move".
//! let mdp = Mdp::builder(2, 2)
//!     .transition(0, 0, 0, 1.0).transition(0, 1, 1, 1.0)
//!     .transition(1, 0, 1, 1.0).transition(1, 1, 1, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0, 1.0])).discount(0.9).build()?;
//! // A learned reward that pays for staying in state 0: the learner stays, V^π̂ = (0, 10).
//! let learned = vec![1.0, 0.0, 0.0, 0.0];
//! let evd = ExpectedValueDifference::hard().compute(&mdp, &learned)?;
//! assert!((evd.per_state[0] - 9.0).abs() <= evd.bound + 1e-12);
//! assert!((evd.value - 4.5).abs() <= evd.bound + 1e-12);          // uniform ρ
//! // The uniform policy has V(0) = 0.45·V(0) + 0.45·10, i.e. 90/11: J = (90/11 + 10)/2.
//! let np = normalised_performance(&mdp, &Policy::Deterministic(vec![0, 0]),
//!                                 &Policy::Deterministic(vec![1, 0]))?;
//! let (j_e, j_u, j_l) = (9.5, (90.0 / 11.0 + 10.0) / 2.0, 5.0);
//! assert!((np.value - (j_l - j_u) / (j_e - j_u)).abs() < 1e-9);
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::error::{ensure_finite, Error, Result};
use crate::mdp::features::FeatureDomain;
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};
use crate::measure::occupancy::{finite_horizon_occupancy, occupancy};
use crate::plan::finite_horizon::{
    evaluate_finite_horizon, evaluate_stationary_finite_horizon, BackwardInduction,
};
use crate::plan::soft::{SoftFiniteHorizon, SoftValueIteration};
use crate::plan::{evaluate_policy, PolicyIteration};

/// A borrowed policy as the metrics take it: stationary, or non-stationary (finite horizon).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PolicyRef<'a> {
    /// A stationary Markov policy (repeated at every step of a finite horizon).
    Stationary(&'a Policy),
    /// One policy per time step (finite-horizon models only).
    NonStationary(&'a NonStationaryPolicy),
}

impl<'a> From<&'a Policy> for PolicyRef<'a> {
    fn from(p: &'a Policy) -> Self {
        PolicyRef::Stationary(p)
    }
}

impl<'a> From<&'a NonStationaryPolicy> for PolicyRef<'a> {
    fn from(p: &'a NonStationaryPolicy) -> Self {
        PolicyRef::NonStationary(p)
    }
}

impl<'a> From<&'a LearnerPolicy> for PolicyRef<'a> {
    fn from(p: &'a LearnerPolicy) -> Self {
        p.as_policy_ref()
    }
}

/// An owned policy: what a learner computes.
#[derive(Debug, Clone, PartialEq)]
pub enum LearnerPolicy {
    /// Stationary (discounted models).
    Stationary(Policy),
    /// Non-stationary (finite-horizon models).
    NonStationary(NonStationaryPolicy),
}

impl LearnerPolicy {
    /// The borrowed form.
    pub fn as_policy_ref(&self) -> PolicyRef<'_> {
        match self {
            LearnerPolicy::Stationary(p) => PolicyRef::Stationary(p),
            LearnerPolicy::NonStationary(p) => PolicyRef::NonStationary(p),
        }
    }
}

impl From<PolicyRef<'_>> for LearnerPolicy {
    fn from(p: PolicyRef<'_>) -> Self {
        match p {
            PolicyRef::Stationary(p) => LearnerPolicy::Stationary(p.clone()),
            PolicyRef::NonStationary(p) => LearnerPolicy::NonStationary(p.clone()),
        }
    }
}

/// Values per start state with a proven sup-norm error bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    /// `V(s)` (discounted) or `V_0(s)` (finite horizon).
    pub values: Vec<f64>,
    /// Proven `‖values − V‖∞ ≤ bound`.
    pub bound: f64,
}

impl Values {
    /// `J = ρᵀ values` for the model's `ρ`.
    pub fn objective(&self, mdp: &Mdp) -> f64 {
        dot(mdp.initial(), &self.values)
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn sup(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// A proven bound on the rounding of `ρᵀv` when every `v(s)` is within `b` of the truth:
/// `Σρ · b` plus the dot product's own rounding (`n·ε·Σρ·‖v‖∞`).
fn objective_bound(mdp: &Mdp, b: f64, v: &[f64]) -> f64 {
    let mass: f64 = mdp.initial().iter().sum();
    mass * b + (mdp.n_states() as f64 + 1.0) * f64::EPSILON * mass * sup(v)
}

/// `V^π` (or `V^π_0`) by exact evaluation: an LU/Krylov solve with its certified bound
/// (discounted) or backward DP (finite horizon). Cost: one sparse solve, or O(T·nnz).
pub fn policy_values<'a>(mdp: &Mdp, policy: impl Into<PolicyRef<'a>>) -> Result<Values> {
    match (mdp.horizon(), policy.into()) {
        (None, PolicyRef::Stationary(p)) => {
            let ev = evaluate_policy(mdp, p)?;
            Ok(Values {
                values: ev.values,
                bound: ev.bound,
            })
        }
        (None, PolicyRef::NonStationary(_)) => Err(Error::Unsupported(
            "a non-stationary policy needs a finite-horizon model (this model has no horizon)"
                .into(),
        )),
        (Some(_), PolicyRef::Stationary(p)) => {
            let mut ev = evaluate_stationary_finite_horizon(mdp, p, None)?;
            Ok(Values {
                values: ev.values.swap_remove(0),
                bound: ev.bound,
            })
        }
        (Some(_), PolicyRef::NonStationary(p)) => {
            let mut ev = evaluate_finite_horizon(mdp, p)?;
            Ok(Values {
                values: ev.values.swap_remove(0),
                bound: ev.bound,
            })
        }
    }
}

/// `V*` by policy iteration (exact evaluation, certified bound) for discounted models, or
/// `V*_0` by backward induction for finite-horizon models.
pub fn optimal_values(mdp: &Mdp) -> Result<Values> {
    if mdp.horizon().is_some() {
        let mut sol = BackwardInduction::default().solve(mdp)?;
        Ok(Values {
            values: sol.values.swap_remove(0),
            bound: sol.bound,
        })
    } else {
        let sol = PolicyIteration::default().solve(mdp)?;
        Ok(Values {
            values: sol.values,
            bound: sol.bound,
        })
    }
}

/// Checks a per-row reward vector against the model (length, finiteness).
fn check_row_rewards(mdp: &Mdp, rewards: &[f64], what: &'static str) -> Result<()> {
    if rewards.len() != mdp.n_rows() {
        return Err(Error::Shape {
            what,
            expected: mdp.n_rows(),
            found: rewards.len(),
        });
    }
    ensure_finite(rewards, what)
}

/// Per-row rewards `r(s,a) = w·φ(s)` from weights over the model's state features (an error if
/// the model has none or `w` has the wrong length).
pub fn linear_rewards(mdp: &Mdp, weights: &[f64]) -> Result<Vec<f64>> {
    let phi = mdp.features().ok_or_else(|| {
        Error::Unsupported("linear rewards need state features, and the model has none".into())
    })?;
    if weights.len() != phi.dim() {
        return Err(Error::Shape {
            what: "reward weights (one per feature)",
            expected: phi.dim(),
            found: weights.len(),
        });
    }
    ensure_finite(weights, "reward weights")?;
    Ok(mdp.expand_state_values(&phi.linear(weights)))
}

/// How the learner turns a learned reward into a policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Learner {
    /// An optimal policy (policy iteration, or backward induction with a horizon); ties →
    /// lowest action index.
    Hard,
    /// The soft-optimal (Boltzmann) policy `π(a|s) ∝ exp(Q_α(s,a)/α)` at temperature `α > 0`
    /// (soft value iteration, or soft backward induction with a horizon).
    Soft {
        /// The temperature `α > 0`.
        temperature: f64,
    },
}

/// Settings of the expected value difference: [`ExpectedValueDifference::hard`] (the default)
/// or [`ExpectedValueDifference::soft`], checked by [`ExpectedValueDifference::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ExpectedValueDifference {
    /// The learner's policy rule.
    pub learner: Learner,
    /// Certified tolerance of soft value iteration relative to `max(1, R̂_max/(1−γ))`; default
    /// 1e-10. (The soft policy then has `|log π − log π_α| ≤ 2γ·tol/α` per entry.)
    pub soft_relative_tolerance: f64,
}

impl Default for ExpectedValueDifference {
    fn default() -> Self {
        ExpectedValueDifference {
            learner: Learner::Hard,
            soft_relative_tolerance: 1e-10,
        }
    }
}

/// An expected value difference with its evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct Evd {
    /// `ρᵀ(V*_R − V^{π̂}_R)` under the model's true rewards.
    pub value: f64,
    /// `V*_R(s) − V^{π̂}_R(s)` per start state (the per-start-state EVD; `≥ −bound`).
    pub per_state: Vec<f64>,
    /// Proven bound on the rounding of `per_state` (sup-norm) and of `value`.
    pub bound: f64,
    /// `V*_R` per state.
    pub optimal_values: Vec<f64>,
    /// `V^{π̂}_R` per state.
    pub learner_values: Vec<f64>,
    /// The learner's policy `π̂`.
    pub policy: LearnerPolicy,
}

impl Evd {
    /// The mean of the per-state EVD, `(1/S) Σ_s (V*(s) − V^{π̂}(s))`: the EVD "over a uniform
    /// start" of Levine et al.'s protocol (docs/environments.md §2), whatever the model's `ρ`.
    pub fn uniform_start_value(&self) -> f64 {
        self.per_state.iter().sum::<f64>() / self.per_state.len() as f64
    }
}

impl ExpectedValueDifference {
    /// EVD with the hard (optimal) learner.
    pub fn hard() -> Self {
        Self::default()
    }
    /// EVD with the soft-optimal learner at temperature `alpha`.
    pub fn soft(alpha: f64) -> Self {
        ExpectedValueDifference {
            learner: Learner::Soft { temperature: alpha },
            ..Self::default()
        }
    }

    /// Sets the soft learner's relative tolerance.
    pub fn with_soft_relative_tolerance(mut self, tolerance: f64) -> Self {
        self.soft_relative_tolerance = tolerance;
        self
    }

    /// Checks the settings: a positive finite `temperature` (soft learner) and
    /// `soft_relative_tolerance`. The error names the field.
    pub fn check(&self) -> Result<()> {
        if let Learner::Soft { temperature } = self.learner {
            crate::plan::soft::check_temperature(temperature)?;
        }
        crate::plan::check_tolerance("soft_relative_tolerance", self.soft_relative_tolerance)
    }

    /// The learner's policy for the per-row `learned_rewards` on the model's dynamics.
    /// Cost: one policy iteration / soft VI (discounted) or O(T·nnz) (finite horizon).
    pub fn learner_policy(&self, mdp: &Mdp, learned_rewards: &[f64]) -> Result<LearnerPolicy> {
        self.check()?;
        check_row_rewards(
            mdp,
            learned_rewards,
            "learned rewards (one per state-action row)",
        )?;
        let learned = mdp.with_rewards(learned_rewards.to_vec())?;
        let finite = mdp.horizon().is_some();
        Ok(match (self.learner, finite) {
            (Learner::Hard, false) => LearnerPolicy::Stationary(Policy::Deterministic(
                PolicyIteration::default().solve(&learned)?.policy,
            )),
            (Learner::Hard, true) => {
                LearnerPolicy::NonStationary(BackwardInduction::default().solve(&learned)?.policy())
            }
            (Learner::Soft { temperature }, false) => {
                let scale = learned.reward_scale().max(1.0) / (1.0 - learned.discount());
                let sol = SoftValueIteration::default()
                    .with_temperature(temperature)
                    .with_tolerance(self.soft_relative_tolerance * scale.max(1.0))
                    .solve(&learned)?;
                LearnerPolicy::Stationary(sol.policy)
            }
            (Learner::Soft { temperature }, true) => LearnerPolicy::NonStationary(
                SoftFiniteHorizon::default()
                    .with_temperature(temperature)
                    .solve(&learned)?
                    .policy,
            ),
        })
    }

    /// EVD of the learner for `learned_rewards` (one per state-action row), measured under the
    /// model's own (true) rewards.
    pub fn compute(&self, mdp: &Mdp, learned_rewards: &[f64]) -> Result<Evd> {
        let policy = self.learner_policy(mdp, learned_rewards)?;
        evd_of_policy(mdp, policy.as_policy_ref())
    }
}

/// `ρᵀ(V* − V^π)` for a given learner policy `π` under the model's rewards, with the per-state
/// form. Cost: one optimal solve plus one evaluation.
pub fn evd_of_policy<'a>(mdp: &Mdp, policy: impl Into<PolicyRef<'a>>) -> Result<Evd> {
    let policy = policy.into();
    let opt = optimal_values(mdp)?;
    let ev = policy_values(mdp, policy)?;
    let per_state: Vec<f64> = opt
        .values
        .iter()
        .zip(&ev.values)
        .map(|(a, b)| a - b)
        .collect();
    let b = opt.bound + ev.bound + 2.0 * f64::EPSILON * sup(&opt.values).max(sup(&ev.values));
    let value = dot(mdp.initial(), &per_state);
    let bound = objective_bound(mdp, b, &per_state).max(b);
    Ok(Evd {
        value,
        per_state,
        bound,
        optimal_values: opt.values,
        learner_values: ev.values,
        policy: policy.into(),
    })
}

/// Hard EVD of `learned_rewards` (one per row): [`ExpectedValueDifference::hard`]`.compute`.
pub fn expected_value_difference(mdp: &Mdp, learned_rewards: &[f64]) -> Result<f64> {
    Ok(ExpectedValueDifference::hard()
        .compute(mdp, learned_rewards)?
        .value)
}

/// Normalised performance and the returns it is made of.
#[derive(Debug, Clone, PartialEq)]
pub struct Performance {
    /// `(J(π̂) − J(unif)) / (J(π_E) − J(unif))`: 1 for the expert, 0 for the uniform policy.
    pub value: f64,
    /// `J(π̂)`.
    pub learner: f64,
    /// `J(π_E)`.
    pub expert: f64,
    /// `J` of the uniformly random policy.
    pub uniform: f64,
    /// Proven bound on the rounding of `value`, propagated from the evaluations' bounds.
    pub bound: f64,
}

/// `(j − j_uniform)/(j_expert − j_uniform)`; an error if `j_expert = j_uniform` or any input is
/// not finite. (For mixtures, pass `J = Σ λ_i J(π_i)`.)
pub fn normalise(j: f64, j_expert: f64, j_uniform: f64) -> Result<f64> {
    ensure_finite(&[j, j_expert, j_uniform], "returns to normalise")?;
    if j_expert == j_uniform {
        return Err(Error::Unsupported(format!(
            "normalised performance is undefined: the expert's return equals the uniform policy's ({j_expert})"
        )));
    }
    Ok((j - j_uniform) / (j_expert - j_uniform))
}

/// Normalised performance `(J(π̂) − J(unif))/(J(π_E) − J(unif))` under the model's rewards, with
/// exact returns. An error when `|J(π_E) − J(unif)|` is not larger than the evaluations'
/// combined bound (the denominator is indistinguishable from 0, e.g. a constant reward).
/// Cost: three exact evaluations.
pub fn normalised_performance<'a, 'b>(
    mdp: &Mdp,
    learner: impl Into<PolicyRef<'a>>,
    expert: impl Into<PolicyRef<'b>>,
) -> Result<Performance> {
    let uniform = Policy::uniform(mdp);
    let (l, e, u) = (
        policy_values(mdp, learner)?,
        policy_values(mdp, expert)?,
        policy_values(mdp, &uniform)?,
    );
    let (jl, je, ju) = (l.objective(mdp), e.objective(mdp), u.objective(mdp));
    let (bl, be, bu) = (
        objective_bound(mdp, l.bound, &l.values),
        objective_bound(mdp, e.bound, &e.values),
        objective_bound(mdp, u.bound, &u.values),
    );
    let num = jl - ju;
    let den = je - ju;
    if den.abs() <= be + bu {
        return Err(Error::Unsupported(format!(
            "normalised performance is undefined: the expert's return {je} and the uniform policy's {ju} differ by no more than their evaluation bound {:e}",
            be + bu
        )));
    }
    let value = num / den;
    // |(n + δn)/(d + δd) − n/d| ≤ (|δn| + |n/d|·|δd|)/(|d| − |δd|), plus the division's rounding.
    let (dn, dd) = (bl + bu, be + bu);
    let bound = (dn + value.abs() * dd) / (den.abs() - dd) + 4.0 * f64::EPSILON * value.abs();
    Ok(Performance {
        value,
        learner: jl,
        expert: je,
        uniform: ju,
        bound,
    })
}

/// Exact feature expectations with the model's state features: `μ(π) = Σ_s x^π(s) φ(s)`
/// (discounted, docs/theory.md §0) or `Σ_{t<T} γ^t Σ_s d^t(s) φ(s)` (finite horizon).
pub fn exact_feature_expectations<'a>(
    mdp: &Mdp,
    policy: impl Into<PolicyRef<'a>>,
) -> Result<Vec<f64>> {
    let phi = mdp.features().ok_or_else(|| {
        Error::Unsupported(
            "feature expectations need state features, and the model has none".into(),
        )
    })?;
    match (mdp.horizon(), policy.into()) {
        (None, PolicyRef::Stationary(p)) => occupancy(mdp, p)?.feature_expectations(phi),
        (None, PolicyRef::NonStationary(_)) => Err(Error::Unsupported(
            "a non-stationary policy needs a finite-horizon model (this model has no horizon)"
                .into(),
        )),
        (Some(h), PolicyRef::Stationary(p)) => {
            let ns = NonStationaryPolicy::repeat(p.clone(), h);
            finite_horizon_occupancy(mdp, &ns)?.feature_expectations(phi, mdp.discount())
        }
        (Some(_), PolicyRef::NonStationary(p)) => {
            finite_horizon_occupancy(mdp, p)?.feature_expectations(phi, mdp.discount())
        }
    }
}

/// `‖μ(π̂) − μ_E‖₂` with `μ(π̂)` exact ([`exact_feature_expectations`]) and `μ_E` given (exact or
/// empirical). Abbeel & Ng (2004): if `R = w·φ` with `‖w‖₂ ≤ 1`, then
/// `|J(π̂) − J(π_E)| ≤ ‖μ(π̂) − μ(π_E)‖₂`. Cost: one occupancy solve.
pub fn feature_expectation_distance<'a>(
    mdp: &Mdp,
    learner: impl Into<PolicyRef<'a>>,
    expert_feature_expectations: &[f64],
) -> Result<f64> {
    if let Some(phi) = mdp.features() {
        if expert_feature_expectations.len() != phi.dim() {
            return Err(Error::Shape {
                what: "expert feature expectations (one per feature)",
                expected: phi.dim(),
                found: expert_feature_expectations.len(),
            });
        }
        debug_assert_eq!(phi.domain(), FeatureDomain::States);
    }
    ensure_finite(expert_feature_expectations, "expert feature expectations")?;
    let mu = exact_feature_expectations(mdp, learner)?;
    Ok(mu
        .iter()
        .zip(expert_feature_expectations)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt())
}

/// How states are weighted by [`misprediction_rate`] and [`policy_l1_distance`].
#[derive(Debug, Clone, PartialEq, Default)]
pub enum StateWeights {
    /// Every state alike (`w = 1/S`).
    #[default]
    Uniform,
    /// The expert's normalised state occupancy `d^{π_E}(s)` (discounted), or its average state
    /// distribution `(1/T) Σ_t d^t(s)` (finite horizon): the states the expert visits.
    ExpertOccupancy,
    /// Given non-negative weights per state (normalised to sum 1), e.g. empirical visit counts.
    Given(Vec<f64>),
}

/// The normalised state weights `w` (sum 1) of a [`StateWeights`] rule for `expert`.
pub fn state_weights(mdp: &Mdp, expert: &Policy, weights: &StateWeights) -> Result<Vec<f64>> {
    let n = mdp.n_states();
    let raw = match weights {
        StateWeights::Uniform => return Ok(vec![1.0 / n as f64; n]),
        StateWeights::ExpertOccupancy => match mdp.horizon() {
            None => occupancy(mdp, expert)?.state,
            Some(h) => {
                finite_horizon_occupancy(mdp, &NonStationaryPolicy::repeat(expert.clone(), h))?
                    .average_state()
            }
        },
        StateWeights::Given(w) => {
            if w.len() != n {
                return Err(Error::Shape {
                    what: "state weights (one per state)",
                    expected: n,
                    found: w.len(),
                });
            }
            if let Some(s) = w.iter().position(|x| !x.is_finite() || *x < 0.0) {
                return Err(Error::setting(
                    "weights",
                    format!(
                        "the weight of state {s} is {}, not a finite non-negative number",
                        w[s]
                    ),
                ));
            }
            w.clone()
        }
    };
    // Occupancies may be negative by rounding only (at most their ℓ₁ bound): clamp.
    let clamped: Vec<f64> = raw.iter().map(|x| x.max(0.0)).collect();
    let total: f64 = clamped.iter().sum();
    if total.is_nan() || total <= 0.0 {
        return Err(Error::setting("weights", "all state weights are 0"));
    }
    Ok(clamped.iter().map(|x| x / total).collect())
}

fn check_pair(mdp: &Mdp, learner: &Policy, expert: &Policy) -> Result<()> {
    learner.check(mdp)?;
    expert.check(mdp)?;
    Ok(())
}

/// Misprediction rate `Σ_s w(s) (1 − Σ_a π̂(a|s) π_E(a|s))`: the probability that the learner's
/// and the expert's actions differ when drawn independently at a state drawn from `w`. With a
/// deterministic expert this is docs/theory.md's `e(s) = 1 − π̂(π_E(s)|s)` averaged; with both
/// deterministic, the `w`-share of states where the actions differ. (To compare most probable
/// actions instead, pass `Policy::Deterministic(p.greedy_actions(mdp))`.) Cost O(S·A), plus an
/// occupancy solve for [`StateWeights::ExpertOccupancy`].
pub fn misprediction_rate(
    mdp: &Mdp,
    learner: &Policy,
    expert: &Policy,
    weights: &StateWeights,
) -> Result<f64> {
    check_pair(mdp, learner, expert)?;
    let w = state_weights(mdp, expert, weights)?;
    Ok((0..mdp.n_states())
        .map(|s| {
            let agree: f64 = (0..mdp.n_actions(s))
                .map(|a| learner.prob(mdp, s, a) * expert.prob(mdp, s, a))
                .sum();
            w[s] * (1.0 - agree)
        })
        .sum())
}

/// Policy ℓ₁ distance `Σ_s w(s) Σ_a |π̂(a|s) − π_E(a|s)|` ∈ [0, 2]. Cost O(S·A) (plus an
/// occupancy solve for [`StateWeights::ExpertOccupancy`]).
pub fn policy_l1_distance(
    mdp: &Mdp,
    learner: &Policy,
    expert: &Policy,
    weights: &StateWeights,
) -> Result<f64> {
    check_pair(mdp, learner, expert)?;
    let w = state_weights(mdp, expert, weights)?;
    Ok((0..mdp.n_states())
        .map(|s| {
            let l1: f64 = (0..mdp.n_actions(s))
                .map(|a| (learner.prob(mdp, s, a) - expert.prob(mdp, s, a)).abs())
                .sum();
            w[s] * l1
        })
        .sum())
}

/// The three reward ℓ₂ distances of Levine et al. (2011).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardDistances {
    /// `‖R̂ − R‖₂`.
    pub plain: f64,
    /// `‖(R̂ − mean R̂) − (R − mean R)‖₂`: invariant to adding a constant to either reward.
    pub mean_matched: f64,
    /// `‖R̂' − R‖₂` with `R̂' = mean R + (R̂ − mean R̂)·std R/std R̂`, the learned reward moved to the
    /// reference's mean and standard deviation (population moments); invariant to positive
    /// affine maps of `R̂`. A learned reward with `std R̂ ≤ 1e-12·max|R̂|` (constant up to
    /// rounding) is replaced by the constant `mean R`.
    pub moment_matched: f64,
}

/// Plain, mean-matched and moment-matched ℓ₂ distances between a reference reward and a
/// learned one, entrywise over whatever they index (states or state-action rows; both must
/// have the same length). Cost O(N).
pub fn reward_l2_distances(reference: &[f64], learned: &[f64]) -> Result<RewardDistances> {
    if reference.is_empty() {
        return Err(Error::Shape {
            what: "reference reward",
            expected: 1,
            found: 0,
        });
    }
    if learned.len() != reference.len() {
        return Err(Error::Shape {
            what: "learned reward (as many entries as the reference)",
            expected: reference.len(),
            found: learned.len(),
        });
    }
    ensure_finite(reference, "reference reward")?;
    ensure_finite(learned, "learned reward")?;
    let n = reference.len() as f64;
    let mean = |x: &[f64]| x.iter().sum::<f64>() / n;
    let (m, mh) = (mean(reference), mean(learned));
    let std = |x: &[f64], mu: f64| (x.iter().map(|v| (v - mu) * (v - mu)).sum::<f64>() / n).sqrt();
    let (sd, sdh) = (std(reference, m), std(learned, mh));
    let norm = |f: &dyn Fn(usize) -> f64| {
        (0..reference.len())
            .map(|i| f(i) * f(i))
            .sum::<f64>()
            .sqrt()
    };
    let plain = norm(&|i| learned[i] - reference[i]);
    let mean_matched = norm(&|i| (learned[i] - mh) - (reference[i] - m));
    let constant = sdh <= 1e-12 * sup(learned);
    let moment_matched = if constant {
        norm(&|i| m - reference[i])
    } else {
        norm(&|i| m + (learned[i] - mh) * (sd / sdh) - reference[i])
    };
    Ok(RewardDistances {
        plain,
        mean_matched,
        moment_matched,
    })
}
