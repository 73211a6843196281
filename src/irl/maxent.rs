//! Maximum-entropy IRL (Ziebart, Maas, Bagnell & Dey, AAAI 2008; docs/theory.md §4.4,
//! `proofs/maxent_irl.md`), finite horizon, entirely in log space.
//!
//! **Paths.** A path of horizon `T` is `ζ = (s_0, a_0, s_1, …, a_{T−1}, s_T)` with features
//! `f_ζ = Σ_{t<T} f(s_t, a_t)` ([`RewardModel`](super::reward_model::RewardModel); undiscounted — MaxEnt ignores the model's `γ`).
//! Two models, named by [`PathModel`]:
//! - [`PathModel::Deterministic`] (every transition row has one successor): the exact model of
//!   the paper, `P(ζ | s_0) = exp(θ·f_ζ)/Z(s_0)` over the feasible paths from `s_0`.
//! - [`PathModel::StochasticApproximation`] (some row has several successors): the paper's
//!   approximation `P(ζ | s_0) ∝ exp(θ·f_ζ) Π_t P(s_{t+1}|s_t,a_t)`, which is *not* the
//!   distribution of any policy in the MDP: it weights an action by `E[e^{reward}]` and is
//!   risk-seeking (the risky lottery of docs/theory.md §4.4: `P(risky) ≈ 0.787` against the causal
//!   model's `≈ 0.018`).
//!
//! The same recursion serves both (for deterministic dynamics the product of probabilities is 1).
//! Start states are drawn from `ρ` and not reweighted.
//!
//! **Backward pass** (partition functions, in log space): `log Z^T = 0`,
//! `log Z^t_a(s) = r_θ(s,a) + log Σ_{s'} P(s'|s,a) exp(log Z^{t+1}(s'))` and
//! `log Z^t(s) = log Σ_a exp(log Z^t_a(s))`, each a log-sum-exp with max subtraction (no
//! exponential of an unbounded quantity is formed). The local policy is
//! `π_t(a|s) = exp(log Z^t_a(s) − log Z^t(s))`.
//!
//! **Log-likelihood** `L(θ) = θ·f̃ − Σ_s ρ(s) log Z^0(s)`, concave, with gradient
//! `∇L = f̃ − Σ_t Σ_{(s,a)} D_t(s,a) f(s,a)`, where `D_t` is the visitation of the path model
//! ([`MaxEntForward::PathModel`], the default): `D_0(s) = ρ(s)`, `D_t(s,a) = D_t(s) π_t(a|s)`,
//! and the successor is drawn with weight `P(s'|s,a) Z^{t+1}(s') / Σ_{s''} P(s''|s,a)
//! Z^{t+1}(s'')`. [`MaxEntForward::Dynamics`] instead propagates the local policy through
//! `P(s'|s,a)` alone, as in the paper's Algorithm 1; the two coincide for deterministic dynamics,
//! and under stochastic dynamics only the first is the gradient of `L`.
//!
//! For deterministic dynamics, `log Z^t` is the MCE soft value `V_t` with `γ = 1`, so the local
//! policy is exactly the maximum-causal-entropy policy of [`mce`](super::mce).
//!
//! Cost per gradient: O(T · nnz) exponentials and logarithms (the successor log-sum-exp);
//! memory O(T · rows).
//!
//! ```
//! use apprentice::irl::maxent::{MaxEnt, PathModel};
//! use apprentice::envs::theory::risky_lottery;
//! let mdp = risky_lottery()?;
//! // State rewards θ = (0, +2, −10, 0) for (start, win, lose, safe).
//! let model = MaxEnt::default().evaluate(&mdp, &[0.0, 2.0, -10.0, 0.0])?;
//! assert_eq!(model.path_model, PathModel::StochasticApproximation);
//! let risky = 0.5 * 2f64.exp() + 0.5 * (-10f64).exp();
//! assert!((model.policy_prob(&mdp, 0, 0, 1) - risky / (risky + 1.0)).abs() < 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::entropy_settings::{EntropyIrl, EntropyOptions};
use super::penalty::log_linear_dual;
use super::soft_passes::Passes;
use super::{ExpertData, LearnedReward, Termination};
use crate::error::{ensure_finite, Result};
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};
use crate::measure::LearnerPolicy;
use crate::numeric::dot;
use crate::optim::OptimTermination;

/// Which of Ziebart's path models the dynamics give (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathModel {
    /// Every row has a single successor: `P(ζ|s_0) = exp(θ·f_ζ)/Z(s_0)`, exact.
    Deterministic,
    /// Some row has several successors: `P(ζ|s_0) ∝ exp(θ·f_ζ) Π_t P(s_{t+1}|s_t,a_t)`.
    StochasticApproximation,
}

impl PathModel {
    /// The model of `mdp`'s dynamics.
    pub fn of(mdp: &Mdp) -> PathModel {
        if mdp.max_row_len() <= 1 {
            PathModel::Deterministic
        } else {
            PathModel::StochasticApproximation
        }
    }
    /// Short name (`"deterministic"`, `"stochastic-approximation"`).
    pub fn name(self) -> &'static str {
        match self {
            PathModel::Deterministic => "deterministic",
            PathModel::StochasticApproximation => "stochastic-approximation",
        }
    }
}

/// How the forward pass draws successors (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum MaxEntForward {
    /// The path model's own successor weights: the visitation is exact and the gradient is
    /// `∇L`.
    #[default]
    PathModel,
    /// The dynamics `P(s'|s,a)` (Ziebart et al. 2008, Algorithm 1).
    Dynamics,
}

/// MaxEnt's own options inside [`EntropyIrl`].
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct MaxEntOptions {
    /// Forward-pass rule (default [`MaxEntForward::PathModel`]).
    pub forward: MaxEntForward,
}

impl EntropyOptions for MaxEntOptions {
    fn check(&self) -> Result<()> {
        Ok(())
    }
}

/// Settings of MaxEnt IRL (see the module docs): the shared [`EntropyIrl`] settings (reward
/// model, horizon — required, the model's if not given —, `λ`, optimiser) and
/// [`MaxEntOptions`]. Build with `MaxEnt::default().with_…`.
pub type MaxEnt = EntropyIrl<MaxEntOptions>;

/// The log-likelihood and its gradient at one `θ`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MaxEntGradient {
    /// `L(θ) − (λ/2)‖θ‖²`.
    pub objective: f64,
    /// `f̃ − Σ_t D_t·f − λθ`.
    pub gradient: Vec<f64>,
    /// `Σ_t D_t·f`, the expected path features.
    pub expected_features: Vec<f64>,
}

/// The MaxEnt path distribution of one `θ`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MaxEntModel {
    /// Which path model the dynamics give.
    pub path_model: PathModel,
    /// The horizon `T`.
    pub horizon: usize,
    /// `log Z^0(s)` per state.
    pub log_partition_per_state: Vec<f64>,
    /// `Σ_s ρ(s) log Z^0(s)`.
    pub log_partition: f64,
    /// Local policies `π_t(a|s)`, flat (`t·rows + row`).
    policies: Vec<f64>,
    /// `Σ_{t<T} D_t(s,a)` per row.
    pub visitation: Vec<f64>,
    /// `Σ_{t<T} Σ_{(s,a)} D_t(s,a) f(s,a)`.
    pub expected_features: Vec<f64>,
}

/// The answer of [`MaxEnt::fit`] with its evidence.
///
/// ```
/// use apprentice::demos::Sampling;
/// use apprentice::envs::Garnet;
/// use apprentice::irl::{maxent::MaxEnt, Termination};
/// // Demonstrations of a uniform policy on a deterministic Garnet (b = 1); with a small L2
/// // penalty the maximiser is unique and L-BFGS stops on the gradient norm.
/// let mdp = Garnet::new(6, 2, 1).seed(2).build()?.with_horizon(Some(5))?;
/// let pi = apprentice::Policy::uniform(&mdp);
/// let demos = Sampling::new(40, 5).with_seed(1).sample(&mdp, &pi)?;
/// let fit = MaxEnt::default().with_l2(1e-2).fit(&mdp, &demos)?;
/// assert!(fit.termination == Termination::Converged && fit.gradient_norm <= 1e-6);
/// assert_eq!(fit.non_stationary_policy.steps.len(), 5);
/// # Ok::<(), apprentice::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MaxEntFit {
    /// The fitted reward `r_θ` in the form of the reward model ([`RewardModel::learned`]:
    /// state, state-action, or linear with weights `θ`).
    ///
    /// [`RewardModel::learned`]: super::reward_model::RewardModel::learned
    pub reward: LearnedReward,
    /// The first step's local policy `π_0` (the one written to files as `policy_probs`).
    pub policy: Policy,
    /// The local policies `π_t` of `θ`, `t = 0..T`.
    pub non_stationary_policy: NonStationaryPolicy,
    /// The path distribution at `θ`.
    pub model: MaxEntModel,
    /// `L(θ) − (λ/2)‖θ‖²` at `θ`.
    pub objective: f64,
    /// `‖∇‖₂` at `θ`.
    pub gradient_norm: f64,
    /// Optimiser iterations.
    pub iterations: usize,
    /// Objective-and-gradient evaluations.
    pub evaluations: usize,
    /// Why the fit stopped (from [`MaxEntFit::optimiser_termination`]).
    pub termination: Termination,
    /// Why the optimiser stopped, in its own terms (written to files as `termination`).
    pub optimiser_termination: OptimTermination,
}

impl MaxEntFit {
    /// The fitted `θ` (the weights of a linear reward, else the state or state-action values).
    pub fn theta(&self) -> &[f64] {
        super::reward_model::theta_of(&self.reward)
    }
}

impl MaxEntModel {
    /// The local policy `π_t(a|s)`.
    pub fn policy_prob(&self, mdp: &Mdp, t: usize, s: usize, a: usize) -> f64 {
        self.policies[t * mdp.n_rows() + mdp.row(s, a)]
    }
    /// The local policies as a non-stationary policy.
    pub fn local_policy(&self) -> NonStationaryPolicy {
        let rows = self.policies.len() / self.horizon;
        NonStationaryPolicy {
            steps: (0..self.horizon)
                .map(|t| Policy::Stochastic(self.policies[t * rows..(t + 1) * rows].to_vec()))
                .collect(),
        }
    }
}

impl MaxEnt {
    /// The kebab-case name of the method (`"maxent"`).
    pub const NAME: &'static str = "maxent";

    /// Sets the forward-pass rule.
    pub fn with_forward(mut self, forward: MaxEntForward) -> Self {
        self.options.forward = forward;
        self
    }

    /// Checks the settings ([`EntropyIrl::check`]) and their fit to the model, and returns
    /// the horizon.
    fn resolve(&self, mdp: &Mdp) -> Result<usize> {
        self.check()?;
        self.reward.dim(mdp)?;
        let t = crate::plan::finite_horizon::resolve_horizon(mdp, self.horizon)?;
        // log Z^t_a and π_t per row and step, log Z^t per state and step (f64), checked
        // before anything is allocated.
        let (rows, states) = (mdp.n_rows() as u64, mdp.n_states() as u64);
        super::soft_passes::check_budget(
            &format!(
                "MaxEnt IRL with horizon {t} ({t} steps × ({} state-action rows × 2 + {} states))",
                rows, states
            ),
            super::soft_passes::bytes_of(t as u64, 8 * (2 * rows + states)),
        )?;
        Ok(t)
    }

    /// The path distribution of `θ` on `mdp` from the model's `ρ` (module docs).
    pub fn evaluate(&self, mdp: &Mdp, theta: &[f64]) -> Result<MaxEntModel> {
        let horizon = self.resolve(mdp)?;
        self.evaluate_with(mdp, &Passes::new(mdp), horizon, theta)
    }

    pub(crate) fn evaluate_with(
        &self,
        mdp: &Mdp,
        passes: &Passes<'_>,
        horizon: usize,
        theta: &[f64],
    ) -> Result<MaxEntModel> {
        let rewards = self.reward.row_rewards(mdp, theta)?;
        let (log_z, log_za) = passes.log_partition_backward(&rewards, horizon)?;
        let reweight = self.options.forward == MaxEntForward::PathModel;
        let visitation =
            passes.maxent_forward(&rewards, &log_z, &log_za, mdp.initial(), reweight)?;
        let expected_features = self.reward.expected_features(mdp, &visitation)?;
        ensure_finite(&expected_features, "expected path features")?;
        // π_t(a|s) = Z^t_a(s)/Z^t(s), normalised in log space (max subtraction, then division
        // by the sum), so each state's probabilities sum to 1 within a few roundings
        // whatever the size of log Z.
        let mut policies = vec![0.0; horizon * mdp.n_rows()];
        for (za, pol) in log_za.iter().zip(policies.chunks_mut(mdp.n_rows().max(1))) {
            for s in 0..mdp.n_states() {
                let rows = mdp.rows_of(s);
                crate::plan::soft::soft_max_into(&za[rows.clone()], 1.0, &mut pol[rows]);
            }
        }
        let log_partition = dot(mdp.initial(), &log_z[0]);
        Ok(MaxEntModel {
            path_model: PathModel::of(mdp),
            horizon,
            log_partition_per_state: log_z.into_iter().next().unwrap_or_default(),
            log_partition,
            policies,
            visitation,
            expected_features,
        })
    }

    /// The regularised log-likelihood `L(θ) − (λ/2)‖θ‖²` and its gradient for the target
    /// counts `target = f̃` (undiscounted, over `T` steps), from the model's `ρ`.
    pub fn gradient(&self, mdp: &Mdp, target: &[f64], theta: &[f64]) -> Result<MaxEntGradient> {
        let horizon = self.resolve(mdp)?;
        self.check_target(mdp, target)?;
        let model = self.evaluate_with(mdp, &Passes::new(mdp), horizon, theta)?;
        Ok(self.likelihood(target, theta, &model))
    }

    /// Fits `θ` to the expert, starting at `θ = 0`:
    /// - demonstrations: `f̃` is their undiscounted count over the first `T` steps
    ///   ([`RewardModel::empirical`](super::reward_model::RewardModel::empirical) with `γ = 1`,
    ///   cut `T`) and `ρ` their empirical start distribution;
    /// - feature expectations: `f̃` itself (undiscounted, over `T` steps, in the reward model's
    ///   coordinates) from the model's `ρ`.
    ///
    /// Either way it maximises `L(θ) − (λ/2)‖θ‖²`. Other forms of the expert are refused
    /// ([`crate::Error::Unsupported`]).
    pub fn fit<'e>(&self, mdp: &Mdp, expert: impl Into<ExpertData<'e>>) -> Result<MaxEntFit> {
        let horizon = self.resolve(mdp)?;
        let (learn, target) =
            self.expert_target(mdp, expert.into(), Some(horizon), 1.0, Self::NAME)?;
        self.fit_target(&learn, &target)
    }

    fn fit_target(&self, mdp: &Mdp, target: &[f64]) -> Result<MaxEntFit> {
        let horizon = self.resolve(mdp)?;
        self.check_target(mdp, target)?;
        let passes = Passes::new(mdp);
        let max = self.optimiser().maximise(
            |theta, grad| {
                let model = self.evaluate_with(mdp, &passes, horizon, theta)?;
                let d = self.likelihood(target, theta, &model);
                grad.copy_from_slice(&d.gradient);
                Ok(d.objective)
            },
            vec![0.0; target.len()],
        )?;
        let model = self.evaluate_with(mdp, &passes, horizon, &max.x)?;
        let non_stationary_policy = model.local_policy();
        Ok(MaxEntFit {
            reward: self.reward.learned(mdp, &max.x)?,
            policy: non_stationary_policy.steps[0].clone(),
            non_stationary_policy,
            objective: max.value,
            gradient_norm: max.gradient_norm,
            iterations: max.iterations,
            evaluations: max.evaluations,
            termination: max.termination.into(),
            optimiser_termination: max.termination,
            model,
        })
    }

    pub(crate) fn likelihood(
        &self,
        target: &[f64],
        theta: &[f64],
        model: &MaxEntModel,
    ) -> MaxEntGradient {
        let (objective, gradient) = log_linear_dual(
            self.l2,
            target,
            theta,
            model.log_partition,
            &model.expected_features,
        );
        MaxEntGradient {
            objective,
            gradient,
            expected_features: model.expected_features.clone(),
        }
    }
}

super::fit_method::impl_irl_method!(MaxEnt);

impl MaxEntFit {
    /// The full policy as a [`LearnerPolicy`] (always non-stationary).
    pub fn learner_policy(&self) -> LearnerPolicy {
        LearnerPolicy::NonStationary(self.non_stationary_policy.clone())
    }
}
