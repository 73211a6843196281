//! Ng & Russell (ICML 2000) §5: IRL from sampled trajectories with a linear reward
//! `R(s) = w·φ(s)`, `|w_i| ≤ 1` (docs/theory.md §4.1; `proofs/ng_russell.md`, section "Trajectory
//! variant").
//!
//! The expert is known only through its estimated feature expectations `μ̂_E` (unnormalised,
//! docs/theory.md §0: `μ = E[Σ_t γ^t φ(s_t)]` from `ρ`, computed by the caller from demonstrations).
//! Starting from a policy `π_1` (default: uniformly random), round `k` solves the LP
//!
//! ```text
//! maximise  Σ_{i=1}^{k} p(w·(μ̂_E − μ(π_i)))   subject to  −1 ≤ w_j ≤ 1,
//! p(x) = x if x ≥ 0, 2x otherwise  (= min(x, 2x), concave; the slope 2 is a setting)
//! ```
//!
//! linearised with `z_i ≤ x_i`, `z_i ≤ 2x_i` and objective `Σ z_i`; then adds `π_{k+1}`, an
//! optimal policy for `w_k` ([`PolicyIteration`], ties → lowest action). The paper estimates
//! `μ(π_i)` by simulation; here the model is known, so `μ(π_i)` is exact (an
//! [occupancy solve](crate::measure::occupancy()); on a model with a horizon `T` the truncated
//! `μ_T(π_i) = Σ_{t<T} γ^t E[φ(s_t)]` by forward DP, the quantity `T`-step demonstrations
//! estimate, [`crate::measure::exact_feature_expectations`]). It stops after `max_iterations` rounds, or
//! when the optimal policy for `w_k` is already in the set (the next LP would be the same).
//! Every round's `w`, objective and policy are returned; the reward is the last round's `w·φ`,
//! and [`TrajectoryOutcome::closest_policy`] names the policy whose `μ` is nearest `μ̂_E`.
//!
//! Cost per round: an LP with `k + r` variables and `2r` constraints (`r` = policies so far),
//! one policy iteration and one occupancy solve.
//!
//! ```
//! use apprentice::mdp::{FeatureMap, Mdp, Policy, Rewards};
//! use apprentice::irl::ng_russell_trajectories::NgRussellTrajectories;
//! use apprentice::measure::feature_expectations;
//! // A 3-state chain (action 0 right, action 1 back to 0) with one-hot state features.
//! let mdp = Mdp::builder(3, 2)
//!     .transition(0, 0, 1, 1.0).transition(0, 1, 0, 1.0)
//!     .transition(1, 0, 2, 1.0).transition(1, 1, 0, 1.0)
//!     .transition(2, 0, 2, 1.0).transition(2, 1, 0, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0; 3])).discount(0.9)
//!     .initial(vec![1.0, 0.0, 0.0])
//!     .features(FeatureMap::one_hot_states(3)).build()?;
//! let expert = Policy::Deterministic(vec![0, 0, 0]);
//! let mu_e = feature_expectations(&mdp, &expert)?;     // in practice: from demonstrations
//! let out = NgRussellTrajectories::default().fit(&mdp, &mu_e)?;
//! let last = out.policies.last().unwrap();
//! assert_eq!(last, &expert);                           // the expert's behaviour is found
//! assert!(out.reward.weights().unwrap().iter().all(|w| w.abs() <= 1.0 + 1e-9));
//! # Ok::<(), apprentice::Error>(())
//! ```

use std::time::{Duration, Instant};

use good_lp::{constraint, variable, Expression, ProblemVariables};

use super::apprenticeship::given_or_estimated;
use super::ng_russell::run_irl_lp;
use super::{ExpertData, LearnedReward, Termination};
use crate::error::{ensure_finite, Error, Result};
use crate::mdp::{FeatureMap, Mdp, Policy};
use crate::measure::metrics::exact_feature_expectations;
use crate::optim::conic::ClarabelControl;
use crate::plan::{LpBackend, PolicyIteration};

/// Settings of the trajectory-based Ng–Russell iteration:
/// `NgRussellTrajectories::default().with_max_iterations(40)...`, then
/// [`NgRussellTrajectories::fit`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct NgRussellTrajectories {
    /// Maximum number of rounds (LP solves), at least 1 (default 30).
    pub max_iterations: usize,
    /// Slope of `p` on negative arguments, at least 1 so that `p` is concave (default 2, the
    /// paper's).
    pub penalty: f64,
    /// The first policy `π_1` (default: uniformly random).
    pub initial_policy: Option<Policy>,
    /// LP backend (default clarabel).
    pub backend: LpBackend,
    /// Clarabel's gap and feasibility tolerances.
    pub clarabel_tolerance: Option<f64>,
    /// Clarabel's iteration limit; hitting it is an error.
    pub clarabel_max_iterations: Option<u32>,
}

impl Default for NgRussellTrajectories {
    fn default() -> Self {
        NgRussellTrajectories {
            max_iterations: 30,
            penalty: 2.0,
            initial_policy: None,
            backend: LpBackend::Clarabel,
            clarabel_tolerance: None,
            clarabel_max_iterations: None,
        }
    }
}

/// One round: the LP over the policies found so far, and the optimal policy for its `w`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct TrajectoryRound {
    /// `w_k`.
    pub weights: Vec<f64>,
    /// `Σ_i p(w_k·(μ̂_E − μ(π_i)))` over the policies before this round, recomputed from `w_k`.
    pub objective: f64,
    /// Index in [`TrajectoryOutcome::policies`] of the optimal policy for `w_k`.
    pub policy: usize,
    /// Whether that policy was new (false ends the iteration).
    pub new_policy: bool,
    /// Certified `‖V̂* − V*‖∞` of the planner for `w_k`.
    pub planner_bound: f64,
    /// Raw LP status.
    pub status: String,
}

/// The answer with every round.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct TrajectoryOutcome {
    /// One entry per LP solve.
    pub rounds: Vec<TrajectoryRound>,
    /// `π_1` (the initial policy), then the optimal policy of each round that was new.
    pub policies: Vec<Policy>,
    /// Exact `μ(π_i)`, same order.
    pub feature_expectations: Vec<Vec<f64>>,
    /// `‖μ̂_E − μ(π_i)‖₂`, same order.
    pub distances: Vec<f64>,
    /// Index of the policy with the smallest distance (the best match to the expert's
    /// estimated feature expectations; ties → earliest).
    pub closest_policy: usize,
    /// The last round's linear reward `w·φ` ([`LearnedReward::weights`] is `w`).
    pub reward: LearnedReward,
    /// The policy returned with it: [`closest_policy`](TrajectoryOutcome::closest_policy)'s.
    pub policy: Policy,
    /// [`Termination::NoNewPolicy`] (the optimal policy for the last `w` was already in the
    /// set) or [`Termination::MaxIterations`] (`max_iterations` rounds were run).
    pub termination: Termination,
    /// Rounds run (LP solves).
    pub iterations: usize,
    /// Wall time.
    pub elapsed: Duration,
}

super::apprenticeship::impl_irl_method!(NgRussellTrajectories, |_| "ng-russell-trajectories");

impl NgRussellTrajectories {
    /// Sets the most rounds.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }
    /// Sets the slope of `p` on negative arguments.
    pub fn with_penalty(mut self, penalty: f64) -> Self {
        self.penalty = penalty;
        self
    }
    /// Sets `π_1`.
    pub fn with_initial_policy(mut self, policy: Policy) -> Self {
        self.initial_policy = Some(policy);
        self
    }
    super::apprenticeship::lp_solver_settings!();

    /// Checks the settings.
    pub fn check(&self) -> Result<()> {
        if self.max_iterations == 0 {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
        if !(self.penalty.is_finite() && self.penalty >= 1.0) {
            return Err(Error::setting(
                "penalty",
                format!(
                    "must be finite and at least 1 (p must be concave), got {}",
                    self.penalty
                ),
            ));
        }
        self.clarabel().check()
    }

    /// Checks the model and the expert's `μ̂_E` against each other.
    fn check_inputs(&self, mdp: &Mdp, expert_mu: &[f64]) -> Result<()> {
        crate::plan::require_discounted(mdp, "Ng–Russell (trajectories)")?;
        let phi = features(mdp)?;
        if expert_mu.len() != phi.dim() {
            return Err(Error::setting(
                "expert_feature_expectations",
                format!(
                    "has length {}, the model has {} features",
                    expert_mu.len(),
                    phi.dim()
                ),
            ));
        }
        ensure_finite(expert_mu, "expert feature expectations")?;
        if let Some(p) = &self.initial_policy {
            p.check(mdp)?;
        }
        Ok(())
    }

    /// Runs the iteration on the expert's feature expectations: given, exact from a policy,
    /// or estimated from demonstrations (then on the model with the demonstrations' empirical
    /// start distribution, [`ExpertData::feature_expectations`]). Visits are refused.
    pub fn fit<'a>(
        &self,
        mdp: &Mdp,
        expert: impl Into<ExpertData<'a>>,
    ) -> Result<TrajectoryOutcome> {
        let start = Instant::now();
        self.check()?;
        let given = given_or_estimated(mdp, expert.into(), "ng-russell-trajectories")?;
        let mdp: &Mdp = &given.model;
        let expert_mu: &[f64] = &given.mu;
        self.check_inputs(mdp, expert_mu)?;
        self.iterate(mdp, expert_mu, start)
    }

    fn iterate(&self, mdp: &Mdp, expert_mu: &[f64], start: Instant) -> Result<TrajectoryOutcome> {
        let phi = features(mdp)?;
        let first = self
            .initial_policy
            .clone()
            .unwrap_or_else(|| Policy::uniform(mdp));
        let mut policies = vec![first];
        let mut mus = vec![exact_feature_expectations(mdp, &policies[0])?];
        let mut rounds = Vec::new();
        let control = self.clarabel();
        let termination = loop {
            let (w, status) = self.lp(expert_mu, &mus, control)?;
            let objective = mus
                .iter()
                .map(|mu| {
                    self.p(w
                        .iter()
                        .zip(expert_mu.iter().zip(mu))
                        .map(|(wj, (e, m))| wj * (e - m))
                        .sum())
                })
                .sum();
            let reward = phi.linear(&w);
            let sol = PolicyIteration::default().solve(&mdp.with_state_rewards(&reward)?)?;
            let candidate = Policy::Deterministic(sol.policy);
            let known = policies.iter().position(|p| *p == candidate);
            let (index, new_policy) = match known {
                Some(i) => (i, false),
                None => {
                    mus.push(exact_feature_expectations(mdp, &candidate)?);
                    policies.push(candidate);
                    (policies.len() - 1, true)
                }
            };
            rounds.push(TrajectoryRound {
                weights: w,
                objective,
                policy: index,
                new_policy,
                planner_bound: sol.bound,
                status,
            });
            if !new_policy {
                break Termination::NoNewPolicy;
            }
            if rounds.len() >= self.max_iterations {
                break Termination::MaxIterations;
            }
        };
        let distances = mus
            .iter()
            .map(|mu| {
                mu.iter()
                    .zip(expert_mu)
                    .map(|(m, e)| (m - e) * (m - e))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect::<Vec<f64>>();
        let closest_policy =
            crate::mdp::policy::argmax(&distances.iter().map(|d| -d).collect::<Vec<f64>>());
        let weights = rounds.last().map(|r| r.weights.clone()).unwrap_or_default();
        let reward = LearnedReward::linear(mdp, weights)?;
        Ok(TrajectoryOutcome {
            iterations: rounds.len(),
            rounds,
            policy: policies[closest_policy].clone(),
            policies,
            feature_expectations: mus,
            distances,
            closest_policy,
            reward,
            termination,
            elapsed: start.elapsed(),
        })
    }

    /// `p(x) = x` for `x ≥ 0`, `penalty·x` otherwise.
    fn p(&self, x: f64) -> f64 {
        if x >= 0.0 {
            x
        } else {
            self.penalty * x
        }
    }

    /// One LP: `max Σ_i z_i` s.t. `z_i ≤ x_i`, `z_i ≤ penalty·x_i`, `x_i = w·(μ̂_E − μ_i)`,
    /// `|w_j| ≤ 1`. Returns `w` clamped into the box.
    fn lp(
        &self,
        expert_mu: &[f64],
        mus: &[Vec<f64>],
        control: ClarabelControl,
    ) -> Result<(Vec<f64>, String)> {
        let k = expert_mu.len();
        let mut vars = ProblemVariables::new();
        let w = vars.add_vector(variable().min(-1.0).max(1.0), k);
        let z = vars.add_vector(variable(), mus.len());
        let mut constraints = Vec::with_capacity(2 * mus.len());
        for (mu, &zi) in mus.iter().zip(&z) {
            let mut x = Expression::with_capacity(k);
            for ((&wj, e), m) in w.iter().zip(expert_mu).zip(mu) {
                if e - m != 0.0 {
                    x.add_mul(e - m, wj);
                }
            }
            let x2 = self.penalty * x.clone();
            constraints.push(constraint!(zi - x <= 0.0));
            constraints.push(constraint!(zi - x2 <= 0.0));
        }
        let objective: Expression = z.iter().copied().sum();
        let run = run_irl_lp(
            vars,
            objective,
            constraints,
            &w,
            self.backend,
            control,
            "ng-russell trajectories",
        )?;
        ensure_finite(&run.values, "Ng–Russell (trajectories) weights")?;
        let w = run.values.iter().map(|x| x.clamp(-1.0, 1.0)).collect();
        Ok((w, run.status))
    }
}

fn features(mdp: &Mdp) -> Result<&FeatureMap> {
    mdp.features().ok_or_else(|| {
        Error::Unsupported(
            "Ng–Russell with trajectories needs state features φ, and the model has none (MdpBuilder::features)".into(),
        )
    })
}
