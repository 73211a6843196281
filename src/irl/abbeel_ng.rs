//! Apprenticeship learning by feature matching (Abbeel & Ng, ICML 2004): the **max-margin**
//! and the **projection** methods (docs/theory.md §4.2, `proofs/abbeel_ng.md`).
//!
//! Input: a discounted model with state features `φ: S → R^k` ([`Mdp::features`]) and the
//! expert's feature expectations `μ_E` (unnormalised, `μ = Σ_s x(s)φ(s)`, docs/theory.md §0), computed by
//! the caller from demonstrations or exactly from a policy. Start from `π⁽⁰⁾` (default: the
//! uniform random policy) with `μ⁽⁰⁾ = μ(π⁽⁰⁾)`. Round `i = 1, 2, …`:
//!
//! 1. **Reward step.**
//!    - *Max-margin:* `t⁽ⁱ⁾ = max_{t, ‖w‖₂ ≤ 1} t` subject to `w·(μ_E − μ⁽ʲ⁾) ≥ t` for all
//!      `j < i`: a second-order cone program, solved with clarabel (status must be `Solved`,
//!      or `AlmostSolved`, which is safe here because of the certificates below; anything else
//!      is an [`Error::Solver`]).
//!      By duality `t⁽ⁱ⁾ = dist₂(μ_E, conv{μ⁽⁰⁾…μ⁽ⁱ⁻¹⁾})` and the optimal `w⁽ⁱ⁾` is the unit vector
//!      from the nearest hull point to `μ_E`. Two certificates bracket the exact `t⁽ⁱ⁾`, whatever
//!      the solver's accuracy: every unit `ŵ` gives `min_j ŵ·(μ_E − μ⁽ʲ⁾) ≤ t⁽ⁱ⁾` (reported as
//!      [`margin`](AbbeelNgRound::margin), at the solver's direction), and every mixture `λ`
//!      gives `‖μ_E − Σ_j λ_j μ⁽ʲ⁾‖₂ ≥ t⁽ⁱ⁾` (reported as
//!      [`margin_upper`](AbbeelNgRound::margin_upper), at the SOCP's dual multipliers, which are
//!      the nearest point's mixture weights).
//!    - *Projection:* `w⁽ⁱ⁾ = μ_E − μ̄⁽ⁱ⁻¹⁾`, `t⁽ⁱ⁾ = ‖w⁽ⁱ⁾‖₂` (exact), with `μ̄⁽⁰⁾ = μ⁽⁰⁾`.
//! 2. **Planning.** `π⁽ⁱ⁾` optimal for the state reward `R = w⁽ⁱ⁾·φ` ([`Planner`]; default policy
//!    iteration), and `μ⁽ⁱ⁾ = μ(π⁽ⁱ⁾)` by an exact occupancy solve.
//! 3. **Projection only.** `θᵢ = (μ⁽ⁱ⁾ − μ̄)·(μ_E − μ̄)/‖μ⁽ⁱ⁾ − μ̄‖²` clipped to `[0, 1]`, then
//!    `μ̄⁽ⁱ⁾ = μ̄⁽ⁱ⁻¹⁾ + θᵢ(μ⁽ⁱ⁾ − μ̄⁽ⁱ⁻¹⁾)` and the mixture weights `λ ← ((1−θᵢ)λ, θᵢ)`, so that
//!    `μ̄⁽ⁱ⁾ = Σ_j λ_j μ⁽ʲ⁾` at every round. With exact planning and an achievable `μ_E` the
//!    unclipped `θᵢ` already lies in `[‖a‖²/‖b‖², ‖a‖/‖b‖] ⊂ [0, 1]` (`a = μ_E − μ̄`,
//!    `b = μ⁽ⁱ⁾ − μ̄`). **Why clip:** with `μ_E` estimated from demonstrations (possibly outside
//!    the achievable set) or with approximate planning, `θᵢ` can leave `[0, 1]`, and then
//!    `μ̄` would leave the hull of the found `μ`'s and `λ` would get a negative entry (no
//!    mixture realises it). The distance `‖a − θb‖` is a convex quadratic in `θ` minimised at
//!    the unclipped value, so the clipped `θᵢ` is the nearest point of the segment
//!    `[μ̄, μ⁽ⁱ⁾]`: the distance still never increases and `λ` stays a probability vector.
//! 4. **Stop** after the round whose `t⁽ⁱ⁾ ≤ ε` (certified: max-margin tests the upper
//!    certificate), after `max_iterations` rounds, or when the observer asks to.
//!
//! **Output:** the found policies `π⁽⁰⁾…π⁽ᴺ⁾` with mixture weights `λ` — max-margin: the
//! nearest point of `conv{μ⁽⁰⁾…μ⁽ᴺ⁾}` to `μ_E`, i.e. `min_λ ‖μ_E − Σᵢλᵢμ⁽ⁱ⁾‖₂` over the simplex,
//! solved with clarabel in its conic (epigraph) form `min r s.t. ‖Σᵢλᵢ(μ⁽ⁱ⁾ − μ_E)‖₂ ≤ r`, whose
//! objective is the distance itself (in the squared QP form clarabel's absolute gap tolerance
//! would be on the squared distance, costing half the digits near convergence); projection:
//! `λ` from the `θ` recursion — the mixture's `μ = Σᵢλᵢμ⁽ⁱ⁾`, its stationarised Markov policy
//! (docs/theory.md §1.8) and every round's `(w⁽ⁱ⁾, t⁽ⁱ⁾, μ⁽ⁱ⁾)`.
//!
//! **Guarantees** (`proofs/abbeel_ng.md`): max-margin `t⁽ⁱ⁾` is non-increasing; both methods
//! satisfy `t⁽ⁱ⁺¹⁾² ≤ t⁽ⁱ⁾²(1 − t⁽ⁱ⁾²/D²)`, hence `t⁽ⁱ⁾ ≤ D/√i` and at most `⌈D²/ε²⌉` rounds,
//! where `D` bounds all distances between feature expectations ([`diameter`](AbbeelNgOutcome::diameter):
//! `‖(max_s φ_j(s) − min_s φ_j(s))_j‖₂/(1−γ)`, at most docs/theory.md's `√k/(1−γ)` for `φ ∈ [0,1]^k`).
//! At termination with `t ≤ ε`, the mixture's `‖μ − μ_E‖₂ ≤ ε`, so for every true reward
//! `R* = w*·φ`: `|J_{w*}(mixture) − J_{w*}(π_E)| ≤ ‖w*‖₂ ε` (and `‖w*‖₂ ≤ ‖w*‖₁ ≤ 1` in the
//! paper's setting).
//!
//! Cost per round: one planning run (policy iteration: a few exact evaluations), one
//! occupancy solve, and (max-margin) one SOCP with `k + 1` variables and `i + k + 1` rows.
//!
//! ```
//! use apprentice::irl::abbeel_ng::AbbeelNg;
//! use apprentice::mdp::{FeatureMap, Mdp, Policy, Rewards};
//! use apprentice::measure::feature_expectations;
//! use apprentice::irl::Termination;
//! // A start state 0 with two actions leading to absorbing states 1 and 2 (features e₁, e₂).
//! let phi = FeatureMap::from_state_vectors(&[vec![0.0, 0.0], vec![1.0, 0.0], vec![0.0, 1.0]])?;
//! let mdp = Mdp::builder(3, 2)
//!     .transition(0, 0, 1, 1.0).transition(0, 1, 2, 1.0)
//!     .transition(1, 0, 1, 1.0).transition(1, 1, 1, 1.0)
//!     .transition(2, 0, 2, 1.0).transition(2, 1, 2, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0; 3])).discount(0.9)
//!     .initial(vec![1.0, 0.0, 0.0]).features(phi).build()?;
//! // The expert always takes action 1: μ_E = (0, γ/(1−γ)) = (0, 9).
//! let mu_e = feature_expectations(&mdp, &Policy::Deterministic(vec![1, 0, 0]))?;
//! for method in [AbbeelNg::max_margin(), AbbeelNg::projection()] {
//!     let out = method.with_epsilon(1e-6).fit(&mdp, &mu_e)?;
//!     assert_eq!(out.termination, Termination::Converged);
//!     assert!(out.distance <= 1e-6);
//!     // Round 1 starts from the uniform policy, μ⁽⁰⁾ = (4.5, 4.5): t⁽¹⁾ = 4.5·√2.
//!     assert!((out.rounds[0].margin - 4.5 * 2f64.sqrt()).abs() < 1e-6);
//! }
//! # Ok::<(), apprentice::Error>(())
//! ```

use std::ops::ControlFlow;

use clarabel::algebra::CscMatrix;
use clarabel::solver::SupportedConeT;

use super::apprenticeship::{
    checked_features, given_or_estimated, measure, norm2, sub, Mixture, Planner, RoundObserver,
};
use super::{ExpertData, LearnedReward, Termination};
use crate::error::{Error, Result};
use crate::mdp::{FeatureMap, Mdp, Policy};
use crate::numeric::dot;
use crate::optim::conic::{check_positive, solve_conic, Acceptance, Conic};

/// Which Abbeel–Ng variant runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AbbeelNgMethod {
    /// The projection method (no optimisation solver; `λ` from the `θ` recursion).
    #[default]
    Projection,
    /// The max-margin method (an SOCP per round; `λ` from a min-norm conic program).
    MaxMargin,
}

impl AbbeelNgMethod {
    /// Short name (`"projection"`, `"max-margin"`).
    pub fn name(self) -> &'static str {
        match self {
            AbbeelNgMethod::Projection => "projection",
            AbbeelNgMethod::MaxMargin => "max-margin",
        }
    }
    fn solver_name(self) -> &'static str {
        match self {
            AbbeelNgMethod::Projection => "abbeel-ng projection",
            AbbeelNgMethod::MaxMargin => "abbeel-ng max-margin (clarabel)",
        }
    }
}

/// Settings of Abbeel & Ng's apprenticeship learning (see the module docs):
/// `AbbeelNg::projection()` or `AbbeelNg::max_margin()`, then `with_*` setters and
/// [`AbbeelNg::fit`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AbbeelNg {
    /// Max-margin or projection.
    pub method: AbbeelNgMethod,
    /// Stop after the round whose `t⁽ⁱ⁾ ≤ epsilon` (absolute, in feature-expectation units;
    /// positive; default 1e-2).
    pub epsilon: f64,
    /// Most rounds `N ≥ 1` (default 100); the mixture then has at most `N + 1` policies.
    pub max_iterations: usize,
    /// Planner of each round (default: policy iteration, exact).
    pub planner: Planner,
    /// `π⁽⁰⁾` (default: the uniform random policy).
    pub initial_policy: Option<Policy>,
    /// Clarabel's gap and feasibility tolerances for the conic programs (default 1e-9).
    pub conic_tolerance: f64,
}

impl Default for AbbeelNg {
    fn default() -> Self {
        AbbeelNg {
            method: AbbeelNgMethod::Projection,
            epsilon: 1e-2,
            max_iterations: 100,
            planner: Planner::PolicyIteration,
            initial_policy: None,
            conic_tolerance: 1e-9,
        }
    }
}

/// The projection method's step in one round.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ProjectionStep {
    /// `θᵢ` as used, clipped to `[0, 1]`.
    pub theta: f64,
    /// `θᵢ = (μ⁽ⁱ⁾ − μ̄)·(μ_E − μ̄)/‖μ⁽ⁱ⁾ − μ̄‖²` before clipping (0 when `μ⁽ⁱ⁾ = μ̄`).
    pub theta_unclipped: f64,
    /// `μ̄⁽ⁱ⁾` after the step.
    pub point: Vec<f64>,
}

/// One round's record.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AbbeelNgRound {
    /// `i = 1, 2, …`.
    pub round: usize,
    /// `w⁽ⁱ⁾`: max-margin the unit vector from the SOCP; projection `μ_E − μ̄⁽ⁱ⁻¹⁾`.
    pub weights: Vec<f64>,
    /// `t⁽ⁱ⁾`. Projection: `‖μ_E − μ̄⁽ⁱ⁻¹⁾‖₂` (exact). Max-margin: the certified lower value
    /// `max(0, min_{j<i} w⁽ⁱ⁾·(μ_E − μ⁽ʲ⁾))` at the solver's unit direction (`≤` the exact `t⁽ⁱ⁾`).
    pub margin: f64,
    /// Certified upper bound on the exact `t⁽ⁱ⁾`. Projection: equal to `margin`. Max-margin:
    /// `‖μ_E − Σ_j z_j μ⁽ʲ⁾‖₂` at the SOCP's (normalised) dual multipliers `z`.
    pub margin_upper: f64,
    /// `μ⁽ⁱ⁾ = μ(π⁽ⁱ⁾)`, exact.
    pub feature_expectations: Vec<f64>,
    /// Proven `‖μ⁽ⁱ⁾ − μ(π⁽ⁱ⁾)‖∞` of the occupancy solve.
    pub feature_error: f64,
    /// Certified `‖V*_w − V^{π⁽ⁱ⁾}_w‖∞` for `w = w⁽ⁱ⁾` (policy iteration: rounding level).
    pub policy_loss_bound: f64,
    /// Projection only: the `θ` step.
    pub projection: Option<ProjectionStep>,
    /// Interior-point iterations of the round's SOCP (0 for projection).
    pub solver_iterations: u32,
}

/// The answer of [`AbbeelNg::fit`] with its evidence.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AbbeelNgOutcome {
    /// Which variant ran.
    pub method: AbbeelNgMethod,
    /// Rounds `1..` in order (`rounds[i-1]` is round `i`).
    pub rounds: Vec<AbbeelNgRound>,
    /// The mixture over `π⁽⁰⁾…π⁽ᴺ⁾` (component `j` is `π⁽ʲ⁾`; `π⁽⁰⁾` the initial policy).
    pub mixture: Mixture,
    /// `‖μ_E − μ(mixture)‖₂`.
    pub distance: f64,
    /// `D = ‖(max_s φ_j(s) − min_s φ_j(s))_j‖₂/(1−γ)`: bounds `‖μ − μ'‖₂` for all (mixed)
    /// policies, so `t⁽ⁱ⁾ ≤ D/√i` when `μ_E` is achievable.
    pub diameter: f64,
    /// `⌈D²/ε²⌉`: the round by which `t⁽ⁱ⁾ ≤ ε` is guaranteed (exact planning, achievable `μ_E`).
    pub round_bound: f64,
    /// Converged (`t ≤ ε`), MaxIterations (`max_iterations`), or Stopped (observer).
    pub termination: Termination,
    /// The last round's reward `w⁽ᴺ⁾·φ` (a state reward), for which `π⁽ᴺ⁾` is optimal.
    pub reward: LearnedReward,
    /// The mixture's stationarised Markov policy ([`Mixture::stationary`]).
    pub policy: Policy,
    /// Rounds run (`rounds.len()`).
    pub iterations: usize,
}

impl AbbeelNgOutcome {
    /// `t⁽¹⁾, t⁽²⁾, …` ([`AbbeelNgRound::margin`]).
    pub fn margins(&self) -> Vec<f64> {
        self.rounds.iter().map(|r| r.margin).collect()
    }
}

super::apprenticeship::impl_irl_method!(AbbeelNg, |s| s.method.name());

impl AbbeelNg {
    /// The projection method with default settings.
    pub fn projection() -> Self {
        AbbeelNg::default()
    }
    /// The max-margin method with default settings.
    pub fn max_margin() -> Self {
        AbbeelNg {
            method: AbbeelNgMethod::MaxMargin,
            ..AbbeelNg::default()
        }
    }
    /// Sets `epsilon`.
    pub fn with_epsilon(mut self, epsilon: f64) -> Self {
        self.epsilon = epsilon;
        self
    }
    /// Sets the most rounds.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }
    /// Sets the planner.
    pub fn with_planner(mut self, planner: Planner) -> Self {
        self.planner = planner;
        self
    }
    /// Sets `π⁽⁰⁾`.
    pub fn with_initial_policy(mut self, policy: Policy) -> Self {
        self.initial_policy = Some(policy);
        self
    }
    /// Sets clarabel's tolerance for the conic programs.
    pub fn with_conic_tolerance(mut self, tolerance: f64) -> Self {
        self.conic_tolerance = tolerance;
        self
    }

    /// Checks the settings (`epsilon`, `max_iterations`, `conic_tolerance`, the planner).
    pub fn check(&self) -> Result<()> {
        check_positive("epsilon", self.epsilon)?;
        if self.max_iterations == 0 {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
        check_positive("conic_tolerance", self.conic_tolerance)?;
        self.planner.check()
    }

    /// Runs the method on the expert's feature expectations (given, exact from a policy, or
    /// estimated from demonstrations on the model with their empirical start distribution,
    /// [`ExpertData::feature_expectations`]); see the module docs.
    pub fn fit<'a>(&self, mdp: &Mdp, expert: impl Into<ExpertData<'a>>) -> Result<AbbeelNgOutcome> {
        self.fit_observed(mdp, expert, &mut |_| ControlFlow::Continue(()))
    }

    /// [`AbbeelNg::fit`], calling `observer` after every round (it may stop the run).
    pub fn fit_observed<'a>(
        &self,
        mdp: &Mdp,
        expert: impl Into<ExpertData<'a>>,
        observer: RoundObserver<'_, AbbeelNgRound>,
    ) -> Result<AbbeelNgOutcome> {
        self.check()?;
        let given = given_or_estimated(mdp, expert.into(), self.method.name())?;
        let (mdp, expert): (&Mdp, &[f64]) = (&given.model, &given.mu);
        if let Some(p) = &self.initial_policy {
            p.check(mdp)?;
        }
        let phi = checked_features(mdp, expert, self.method.name())?;
        let method = self.method.solver_name();
        let diameter = diameter(phi, mdp.discount());
        let pi0 = self
            .initial_policy
            .clone()
            .unwrap_or_else(|| Policy::uniform(mdp));
        let m0 = measure(mdp, phi, &pi0)?;
        let mut policies = vec![pi0];
        let mut mus = vec![m0.features];
        let mut occupancies = vec![m0.state_action];
        let mut rounds: Vec<AbbeelNgRound> = Vec::new();
        // Projection state: μ̄ and λ.
        let mut point = mus[0].clone();
        let mut lambda = vec![1.0];
        // Max-margin: the last SOCP's dual mixture (a certified fallback for the final λ).
        let mut dual_mixture: Option<Vec<f64>> = None;
        let termination = loop {
            let i = rounds.len() + 1;
            let (weights, margin, margin_upper, iterations) = match self.method {
                AbbeelNgMethod::Projection => {
                    let a = sub(expert, &point);
                    let t = norm2(&a);
                    (a, t, t, 0)
                }
                AbbeelNgMethod::MaxMargin => {
                    let step = max_margin_step(expert, &mus, self.conic_tolerance)?;
                    dual_mixture = Some(step.duals);
                    (step.weights, step.margin, step.upper, step.iterations)
                }
            };
            let planned = self.planner.plan(mdp, phi, &weights)?;
            let policy = Policy::Deterministic(planned.policy);
            let measured = measure(mdp, phi, &policy)?;
            let projection = (self.method == AbbeelNgMethod::Projection).then(|| {
                let a = sub(expert, &point);
                let b = sub(&measured.features, &point);
                let bb = dot(&b, &b);
                let raw = if bb > 0.0 { dot(&a, &b) / bb } else { 0.0 };
                let theta = raw.clamp(0.0, 1.0);
                for (p, bj) in point.iter_mut().zip(&b) {
                    *p += theta * bj;
                }
                for l in &mut lambda {
                    *l *= 1.0 - theta;
                }
                lambda.push(theta);
                ProjectionStep {
                    theta,
                    theta_unclipped: raw,
                    point: point.clone(),
                }
            });
            policies.push(policy);
            mus.push(measured.features.clone());
            occupancies.push(measured.state_action);
            let round = AbbeelNgRound {
                round: i,
                weights,
                margin,
                margin_upper,
                feature_expectations: measured.features,
                feature_error: measured.error,
                policy_loss_bound: planned.loss_bound,
                projection,
                solver_iterations: iterations,
            };
            let flow = observer(&round);
            rounds.push(round);
            if margin_upper <= self.epsilon {
                break Termination::Converged;
            }
            if flow.is_break() {
                break Termination::Stopped;
            }
            if i >= self.max_iterations {
                break Termination::MaxIterations;
            }
        };
        let weights = match self.method {
            AbbeelNgMethod::Projection => lambda,
            AbbeelNgMethod::MaxMargin => {
                let (nearest, _) = nearest_mixture(expert, &mus, self.conic_tolerance)?;
                // The last SOCP's dual mixture over μ⁽⁰⁾…μ⁽ᴺ⁻¹⁾ certifies `margin_upper`; keep
                // whichever of the two is nearer, so `distance ≤ margin_upper` always holds.
                let mut fallback = dual_mixture.expect("max-margin ran at least one round");
                fallback.resize(mus.len(), 0.0);
                if mixture_distance(expert, &mus, &fallback)
                    < mixture_distance(expert, &mus, &nearest)
                {
                    fallback
                } else {
                    nearest
                }
            }
        };
        let mut mixed = vec![0.0; mdp.n_rows()];
        for (l, d) in weights.iter().zip(&occupancies) {
            if *l > 0.0 {
                for (o, x) in mixed.iter_mut().zip(d) {
                    *o += l * x;
                }
            }
        }
        let mixture = Mixture::new(mdp, policies, mus, &mixed, weights, method)?;
        let distance = norm2(&sub(expert, &mixture.feature_expectations));
        let last = rounds.last().expect("at least one round").weights.clone();
        Ok(AbbeelNgOutcome {
            method: self.method,
            reward: LearnedReward::linear(mdp, last)?,
            policy: mixture.stationary.clone(),
            iterations: rounds.len(),
            rounds,
            mixture,
            distance,
            diameter,
            round_bound: (diameter * diameter / (self.epsilon * self.epsilon)).ceil(),
            termination,
        })
    }
}

/// `‖(max_s φ_j(s) − min_s φ_j(s))_j‖₂/(1−γ)`.
fn diameter(phi: &FeatureMap, discount: f64) -> f64 {
    let k = phi.dim();
    let mut lo = vec![f64::INFINITY; k];
    let mut hi = vec![f64::NEG_INFINITY; k];
    for s in 0..phi.len() {
        for (j, &x) in phi.row(s).iter().enumerate() {
            lo[j] = lo[j].min(x);
            hi[j] = hi[j].max(x);
        }
    }
    let r2: f64 = lo.iter().zip(&hi).map(|(l, h)| (h - l) * (h - l)).sum();
    r2.sqrt() / (1.0 - discount)
}

fn mixture_distance(expert: &[f64], mus: &[Vec<f64>], lambda: &[f64]) -> f64 {
    let mut p = vec![0.0; expert.len()];
    for (l, m) in lambda.iter().zip(mus) {
        for (o, x) in p.iter_mut().zip(m) {
            *o += l * x;
        }
    }
    norm2(&sub(expert, &p))
}

/// The max-margin SOCP's answer.
struct MarginStep {
    /// Unit direction (0 when `μ_E` lies in the hull).
    weights: Vec<f64>,
    /// Certified lower value of `t`.
    margin: f64,
    /// Certified upper value of `t` (distance to the dual mixture).
    upper: f64,
    /// Normalised dual multipliers of the margin constraints: a mixture of the `μ⁽ʲ⁾`.
    duals: Vec<f64>,
    iterations: u32,
}

const MAX_MARGIN: &str = "abbeel-ng max-margin (clarabel)";

fn solve_conic_program(
    p: &CscMatrix<f64>,
    q: &[f64],
    a: &CscMatrix<f64>,
    b: &[f64],
    cones: &[SupportedConeT<f64>],
    tol: f64,
    what: &str,
) -> Result<(Vec<f64>, Vec<f64>, u32)> {
    // `AlmostSolved` (clarabel's reduced tolerances, met near degenerate optima such as μ_E on
    // the hull's boundary) is accepted because nothing downstream trusts the solver's accuracy:
    // t⁽ⁱ⁾ is reported through certificates computed from the returned w and duals, and the
    // final distance from the returned λ.
    solve_conic(
        Conic { p, q, a, b, cones },
        tol,
        Acceptance::Verified,
        MAX_MARGIN,
        what,
    )
}

/// `max t s.t. w·Δ_j ≥ t (j < m), ‖w‖₂ ≤ 1` with `Δ_j = μ_E − μ⁽ʲ⁾`, in clarabel's form
/// `min qᵀx s.t. Ax + s = b, s ∈ K` with `x = (w, t)`, `q = (0, −1)`:
/// rows `0..m` (non-negative cone) `[−Δ_j/c, 1]`, `b = 0`, so `s_j = Δ_j·w/c − t`; rows
/// `m..m+k+1` (second-order cone) `s = (1, w)`. The `Δ_j` are scaled by `c = max|Δ|` (the optimal
/// `w` is unchanged and `t` scales by `c`).
fn max_margin_step(expert: &[f64], mus: &[Vec<f64>], tol: f64) -> Result<MarginStep> {
    let (m, k) = (mus.len(), expert.len());
    let deltas: Vec<Vec<f64>> = mus.iter().map(|mu| sub(expert, mu)).collect();
    let c = deltas.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    if c == 0.0 {
        // μ_E equals every μ⁽ʲ⁾: t = 0 with w = 0.
        let mut duals = vec![0.0; m];
        duals[0] = 1.0;
        return Ok(MarginStep {
            weights: vec![0.0; k],
            margin: 0.0,
            upper: 0.0,
            duals,
            iterations: 0,
        });
    }
    let n = k + 1;
    let (mut ri, mut ci, mut vi) = (Vec::new(), Vec::new(), Vec::new());
    for (j, d) in deltas.iter().enumerate() {
        for (l, &x) in d.iter().enumerate() {
            if x != 0.0 {
                ri.push(j);
                ci.push(l);
                vi.push(-x / c);
            }
        }
        ri.push(j);
        ci.push(k);
        vi.push(1.0);
    }
    for l in 0..k {
        ri.push(m + 1 + l);
        ci.push(l);
        vi.push(-1.0);
    }
    let a = CscMatrix::new_from_triplets(m + k + 1, n, ri, ci, vi);
    let mut b = vec![0.0; m + k + 1];
    b[m] = 1.0;
    let mut q = vec![0.0; n];
    q[k] = -1.0;
    let p = CscMatrix::zeros((n, n));
    let cones = [
        SupportedConeT::NonnegativeConeT(m),
        SupportedConeT::SecondOrderConeT(k + 1),
    ];
    let (x, z, iterations) = solve_conic_program(&p, &q, &a, &b, &cones, tol, "max-margin SOCP")?;
    let w = &x[..k];
    let nw = norm2(w);
    let weights: Vec<f64> = if nw > 1e-12 {
        w.iter().map(|v| v / nw).collect()
    } else {
        vec![0.0; k]
    };
    let margin = deltas
        .iter()
        .map(|d| dot(&weights, d))
        .fold(f64::INFINITY, f64::min)
        .max(0.0);
    // Stationarity in t gives Σ_j z_j = 1: the duals are the nearest point's mixture weights.
    let duals =
        super::apprenticeship::clean_simplex(z[..m].to_vec(), MAX_MARGIN, "max-margin duals")?;
    let upper = mixture_distance(expert, mus, &duals);
    Ok(MarginStep {
        weights,
        margin,
        upper: upper.max(margin),
        duals,
        iterations,
    })
}

/// `min_λ ‖Σ_j λ_j(μ⁽ʲ⁾ − μ_E)‖₂` over the simplex as the conic program `min r` subject to
/// `Σλ = 1` (zero cone), `λ ≥ 0` (non-negative cone) and `(r, Gλ)` in the second-order cone,
/// `G = [(μ⁽ʲ⁾ − μ_E)/c]`; variables `(λ, r)`.
fn nearest_mixture(expert: &[f64], mus: &[Vec<f64>], tol: f64) -> Result<(Vec<f64>, u32)> {
    let (m, k) = (mus.len(), expert.len());
    if m == 1 {
        return Ok((vec![1.0], 0));
    }
    let g: Vec<Vec<f64>> = mus.iter().map(|mu| sub(mu, expert)).collect();
    let c = g.iter().flatten().fold(0.0f64, |a, x| a.max(x.abs()));
    if c == 0.0 {
        let mut l = vec![0.0; m];
        l[0] = 1.0;
        return Ok((l, 0));
    }
    let n = m + 1;
    let (mut ri, mut ci, mut vi) = (Vec::new(), Vec::new(), Vec::new());
    for j in 0..m {
        ri.push(0);
        ci.push(j);
        vi.push(1.0);
        ri.push(1 + j);
        ci.push(j);
        vi.push(-1.0);
    }
    ri.push(m + 1);
    ci.push(m);
    vi.push(-1.0);
    for (j, gj) in g.iter().enumerate() {
        for (l, &x) in gj.iter().enumerate() {
            if x != 0.0 {
                ri.push(m + 2 + l);
                ci.push(j);
                vi.push(-x / c);
            }
        }
    }
    let rows = m + k + 2;
    let a = CscMatrix::new_from_triplets(rows, n, ri, ci, vi);
    let mut b = vec![0.0; rows];
    b[0] = 1.0;
    let mut q = vec![0.0; n];
    q[m] = 1.0;
    let p = CscMatrix::zeros((n, n));
    let cones = [
        SupportedConeT::ZeroConeT(1),
        SupportedConeT::NonnegativeConeT(m),
        SupportedConeT::SecondOrderConeT(k + 1),
    ];
    let (x, _, iterations) = solve_conic_program(&p, &q, &a, &b, &cones, tol, "nearest mixture")?;
    let lambda =
        super::apprenticeship::clean_simplex(x[..m].to_vec(), MAX_MARGIN, "nearest mixture")?;
    Ok((lambda, iterations))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_mixture_of_two_points_is_the_projection_on_the_segment() {
        // μ_E = (1, 1), μ⁽⁰⁾ = (0, 0), μ⁽¹⁾ = (4, 0): the nearest point is (1, 0), λ = (3/4, 1/4).
        // The distance √((1 − 4λ₁)² + 1) is flat at the optimum (error 8δ² for λ₁ = ¼ + δ), so
        // a gap of 1e-10 leaves λ accurate to ≈ 1e-5 only, but the distance to ≈ 1e-10.
        let mus = [vec![0.0, 0.0], vec![4.0, 0.0]];
        let (l, _) = nearest_mixture(&[1.0, 1.0], &mus, 1e-10).unwrap();
        assert!(
            (l[0] - 0.75).abs() < 1e-4 && (l[1] - 0.25).abs() < 1e-4,
            "{l:?}"
        );
        assert!((mixture_distance(&[1.0, 1.0], &mus, &l) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn max_margin_step_on_two_points_is_the_distance_to_the_segment() {
        let s = max_margin_step(&[1.0, 1.0], &[vec![0.0, 0.0], vec![4.0, 0.0]], 1e-10).unwrap();
        // Nearest point (1, 0): t = 1, w = (0, 1), duals (3/4, 1/4).
        assert!((s.margin - 1.0).abs() < 1e-7 && (s.upper - 1.0).abs() < 1e-7);
        assert!(s.margin <= s.upper);
        assert!((s.weights[1] - 1.0).abs() < 1e-7 && s.weights[0].abs() < 1e-6);
        assert!((s.duals[0] - 0.75).abs() < 1e-6, "{:?}", s.duals);
        // μ_E inside the hull: t = 0.
        let s = max_margin_step(&[2.0, 0.0], &[vec![0.0, 0.0], vec![4.0, 0.0]], 1e-10).unwrap();
        assert!(
            s.margin == 0.0 && s.upper < 1e-6,
            "{} {}",
            s.margin,
            s.upper
        );
    }
}
