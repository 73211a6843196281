//! Maximum-entropy IRL (Ziebart, Maas, Bagnell & Dey, AAAI 2008; docs/theory.md §4.4,
//! `proofs/maxent_irl.md`), finite horizon, entirely in log space.
//!
//! **Paths.** A path of horizon `T` is `ζ = (s_0, a_0, s_1, …, a_{T−1}, s_T)` with features
//! `f_ζ = Σ_{t<T} f(s_t, a_t)` ([`RewardModel`]; undiscounted — MaxEnt ignores the model's `γ`).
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
//! let model = MaxEnt::new().evaluate(&mdp, &[0.0, 2.0, -10.0, 0.0])?;
//! assert_eq!(model.path_model, PathModel::StochasticApproximation);
//! let risky = 0.5 * 2f64.exp() + 0.5 * (-10f64).exp();
//! assert!((model.policy_prob(&mdp, 0, 0, 1) - risky / (risky + 1.0)).abs() < 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::penalty::{check_l2, log_linear_dual};
use super::reward_model::RewardModel;
use super::soft_passes::Passes;
use crate::demos::{empirical_initial, Demonstrations};
use crate::error::{ensure_finite, Error, Result};
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};
use crate::numeric::dot;
use crate::optim::{Lbfgs, OptimTermination};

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

/// Settings of MaxEnt IRL (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct MaxEnt {
    /// Reward parameterisation (default [`RewardModel::States`]).
    pub reward: RewardModel,
    /// Horizon `T`; `None` uses the model's (required).
    pub horizon: Option<usize>,
    /// Forward-pass rule (default [`MaxEntForward::PathModel`]).
    pub forward: MaxEntForward,
    /// L2 regularisation `λ ≥ 0`: the fit maximises `L(θ) − (λ/2)‖θ‖²` (default 0).
    pub l2: f64,
    /// Stop the fit when `‖∇‖₂ ≤ gradient_tolerance` (default 1e-6).
    pub gradient_tolerance: f64,
    /// Most optimiser iterations (default 1000).
    pub max_iterations: usize,
    /// L-BFGS memory (default 10; 0 is plain gradient ascent).
    pub memory: usize,
}

impl Default for MaxEnt {
    fn default() -> Self {
        MaxEnt {
            reward: RewardModel::States,
            horizon: None,
            forward: MaxEntForward::PathModel,
            l2: 0.0,
            gradient_tolerance: 1e-6,
            max_iterations: 1000,
            memory: 10,
        }
    }
}

/// The log-likelihood and its gradient at one `θ`.
#[derive(Debug, Clone, PartialEq)]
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
/// use apprentice::irl::maxent::MaxEnt;
/// // Demonstrations of a uniform policy on a deterministic Garnet (b = 1); with a small L2
/// // penalty the maximiser is unique and L-BFGS stops on the gradient norm.
/// let mdp = Garnet::new(6, 2, 1).seed(2).build()?.with_horizon(Some(5))?;
/// let pi = apprentice::Policy::uniform(&mdp);
/// let demos = Sampling::new(40, 5).with_seed(1).sample(&mdp, &pi)?;
/// let fit = MaxEnt::new().with_l2(1e-2).fit(&mdp, &demos)?;
/// assert!(fit.termination.converged() && fit.gradient_norm <= 1e-6);
/// assert_eq!(fit.policy.steps.len(), 5);
/// # Ok::<(), apprentice::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MaxEntFit {
    /// The fitted `θ`.
    pub theta: Vec<f64>,
    /// `r_θ(s,a)` per state-action row.
    pub rewards: Vec<f64>,
    /// `r_θ(s)` per state, when the reward does not depend on the action.
    pub state_rewards: Option<Vec<f64>>,
    /// The local policies `π_t` of `θ`.
    pub policy: NonStationaryPolicy,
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
    /// Why the optimiser stopped.
    pub termination: OptimTermination,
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
    /// Default settings (see the field docs).
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets the reward parameterisation.
    pub fn with_reward(mut self, reward: RewardModel) -> Self {
        self.reward = reward;
        self
    }
    /// Sets the horizon explicitly.
    pub fn with_horizon(mut self, horizon: usize) -> Self {
        self.horizon = Some(horizon);
        self
    }
    /// Sets the forward-pass rule.
    pub fn with_forward(mut self, forward: MaxEntForward) -> Self {
        self.forward = forward;
        self
    }
    /// Sets the L2 regularisation `λ`.
    pub fn with_l2(mut self, l2: f64) -> Self {
        self.l2 = l2;
        self
    }
    /// Sets the optimiser's gradient tolerance.
    pub fn with_gradient_tolerance(mut self, tol: f64) -> Self {
        self.gradient_tolerance = tol;
        self
    }
    /// Sets the optimiser's iteration limit.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Checks the settings against the model and returns the horizon.
    pub fn check(&self, mdp: &Mdp) -> Result<usize> {
        check_l2(self.l2)?;
        crate::plan::check_tolerance("gradient_tolerance", self.gradient_tolerance)?;
        if self.max_iterations == 0 {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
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
        let horizon = self.check(mdp)?;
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
        let reweight = self.forward == MaxEntForward::PathModel;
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

    pub(crate) fn check_target(&self, mdp: &Mdp, target: &[f64]) -> Result<()> {
        let k = self.reward.dim(mdp)?;
        if target.len() != k {
            return Err(Error::Shape {
                what: "target feature counts",
                expected: k,
                found: target.len(),
            });
        }
        ensure_finite(target, "target feature counts f̃")
    }

    /// The regularised log-likelihood `L(θ) − (λ/2)‖θ‖²` and its gradient for the target
    /// counts `target = f̃` (undiscounted, over `T` steps), from the model's `ρ`.
    pub fn gradient(&self, mdp: &Mdp, target: &[f64], theta: &[f64]) -> Result<MaxEntGradient> {
        let horizon = self.check(mdp)?;
        self.check_target(mdp, target)?;
        let model = self.evaluate_with(mdp, &Passes::new(mdp), horizon, theta)?;
        Ok(self.likelihood(target, theta, &model))
    }

    /// The optimiser settings of the fit.
    pub fn optimiser(&self) -> Lbfgs {
        Lbfgs::default()
            .with_memory(self.memory)
            .with_gradient_tolerance(self.gradient_tolerance)
            .with_max_iterations(self.max_iterations)
    }

    /// Fits `θ` to demonstrations: `f̃` is their undiscounted count over the first `T` steps
    /// ([`RewardModel::empirical`] with `γ = 1`, cut `T`) and `ρ` their empirical start
    /// distribution.
    pub fn fit(&self, mdp: &Mdp, demos: &Demonstrations) -> Result<MaxEntFit> {
        let horizon = self.check(mdp)?;
        let target = self.reward.empirical(mdp, demos, Some(horizon), 1.0)?;
        let learn = mdp.with_initial(empirical_initial(mdp, demos)?)?;
        self.fit_target(&learn, &target)
    }

    /// Maximises `L(θ) − (λ/2)‖θ‖²` for given target counts `f̃` from the model's `ρ`,
    /// starting at `θ = 0`.
    pub fn fit_target(&self, mdp: &Mdp, target: &[f64]) -> Result<MaxEntFit> {
        let horizon = self.check(mdp)?;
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
        Ok(MaxEntFit {
            rewards: self.reward.row_rewards(mdp, &max.x)?,
            state_rewards: self.reward.state_rewards(mdp, &max.x)?,
            theta: max.x,
            policy: model.local_policy(),
            objective: max.value,
            gradient_norm: max.gradient_norm,
            iterations: max.iterations,
            evaluations: max.evaluations,
            termination: max.termination,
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
