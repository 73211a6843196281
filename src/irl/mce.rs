//! Maximum-causal-entropy IRL (Ziebart, Bagnell & Dey, ICML 2010; Ziebart's 2010 thesis;
//! docs/theory.md §4.5, `proofs/mce_irl.md`).
//!
//! **Model.** For `r_θ(s,a) = θ·f(s,a)` ([`RewardModel`](super::reward_model::RewardModel)) the causal-entropy policy is the soft
//! Bellman policy:
//! - *finite horizon* `T` (steps `t = 0..T`): `V_T = 0`, `Q_t = r_θ + γ P V_{t+1}`,
//!   `V_t(s) = log Σ_a exp Q_t(s,a)`, `π_t(a|s) = exp(Q_t(s,a) − V_t(s))`, computed in log space
//!   with max subtraction (the crate-internal `irl::soft_passes`); `γ` is the model's discount
//!   (docs/theory.md writes the undiscounted `γ = 1` case, which is a model with discount 1);
//! - *discounted* (no horizon): `V` is the fixed point of the γ-contraction
//!   `V(s) = log Σ_a exp(r_θ(s,a) + γ P V(s,a))`, found by
//!   [`SoftValueIteration`] with its contraction-based stopping rule
//!   (`γ/(1−γ)‖V_{k+1} − V_k‖∞ ≤ tolerance`) at the tolerance
//!   [`MaxCausalEntropy::inner_tolerance`]: `value_tolerance · max(1, M)` with `M` the size of
//!   the soft values *including their entropy part*, `max |r_θ + log A|/(1−γ)`, and never
//!   below the f64-attainable [`attainable_tolerance`] (`≈ 8(R_len + 2A + 6)·ε·M/(1−γ)`: the
//!   rounding allowance of one sweep, divided by `1−γ` in the a-posteriori bound); and
//!   `π = softmax(Q)` normalised in log space.
//!
//! **Dual.** `g(θ) = θ·f̃ − Σ_s ρ(s) V_0(s; θ)` (discounted: `V`), concave in `θ` (`V_0` is built
//! from log-sum-exp, expectations and affine maps). Its gradient is
//! `∇g = f̃ − μ_θ`, `μ_θ = E_{π_θ}[Σ_t γ^t f(s_t,a_t)] = Σ_{(s,a)} x_θ(s,a) f(s,a)`, with the
//! occupancy `x_θ` by the exact forward DP `d_{t+1} = Pᵀ(d_t π_t)` (finite horizon) or one sparse
//! linear solve `(I − γP_πᵀ) x = ρ` ([`OccupancyMeasure`]). If `f̃` is the exact expectation
//! under any policy `π_D`, then `g(θ) = E_{π_D}[Σ_t γ^t log π_{θ,t}(a_t|s_t)]`: maximising `g`
//! maximises the causal likelihood.
//!
//! **Cost per gradient:** finite horizon O(T · nnz) time (one backward and one forward sweep per
//! step, parallel over states for large models), O(T · rows) memory for the per-step policies;
//! discounted O(nnz) per soft-VI sweep plus one sparse solve. Nothing dense in `S × A × S`.
//! Per state and step the work is ~16 multiply-adds in each pass, 4 `exp` and one `ln`, done
//! 8 states at a time by the SIMD lane kernels (crate-internal `irl::lane_passes`) when every
//! state has the same number of actions. Measured (`cargo bench --bench mce_gradient`,
//! docs/benchmarks.md): 1.2–1.7 ms per gradient on the 32 × 32 slippery gridworld (`T = 96`),
//! 0.083 s on the 128 × 128 one (16 384 states, `T = 384`) with two free cores (≈ 0.18 s on
//! one).
//!
//! **Fitting** ([`MaxCausalEntropy::fit`]): `f̃` is the demonstrations' empirical count
//! ([`RewardModel::empirical`](super::reward_model::RewardModel::empirical), discount `γ`, cut at the horizon), the start distribution `ρ` is
//! the demonstrations' empirical one (as for the other IRL methods, so that start-state
//! sampling noise is not mistaken for behaviour), and `g(θ) − (λ/2)‖θ‖²` is maximised by
//! [`Lbfgs`](crate::optim::Lbfgs) from `θ = 0`, stopping on the gradient norm.
//!
//! **When to regularise.** The dual is bounded above only if `f̃` lies in the closure of the
//! set of achievable `μ_π` (`proofs/mce_irl.md`, item 5). Exact expectations always do;
//! *empirical* counts under stochastic dynamics usually do not (they need not satisfy the flow
//! constraints), and then `g` grows without bound along a separating direction and the fit ends
//! at `max_iterations` with a huge objective. Use `l2 > 0` for such data (the objective is then
//! strongly concave with a unique maximiser, where `f̃ − μ_θ = λθ`).
//!
//! ```
//! use apprentice::irl::mce::MaxCausalEntropy;
//! use apprentice::mdp::{Mdp, Rewards};
//! // One decision between two absorbing states, horizon 2, γ = 1, reward θ per state.
//! let mdp = Mdp::builder(3, 2)
//!     .transitions_rows(vec![vec![(1, 1.0)], vec![(2, 1.0)], vec![(1, 1.0)], vec![(1, 1.0)],
//!                            vec![(2, 1.0)], vec![(2, 1.0)]])
//!     .rewards(Rewards::PerState(vec![0.0; 3])).discount(1.0).horizon(Some(2))
//!     .initial(vec![1.0, 0.0, 0.0]).build()?;
//! let theta = [0.0, 1.0, 0.0];
//! let model = MaxCausalEntropy::default().evaluate(&mdp, &theta)?;
//! // V_1 = (·, 1 + ln 2, ln 2); π_0(a=0|0) = e/(1 + e).
//! let e = 1f64.exp();
//! assert!((model.policy_prob(&mdp, 0, 0, 0) - e / (1.0 + e)).abs() < 1e-12);
//! // The expected counts μ_θ of state 1 are π_0(0|0); the gradient at f̃ = μ_θ is 0.
//! let g = MaxCausalEntropy::default().gradient(&mdp, &model.expected_features, &theta)?;
//! assert!(g.gradient.iter().all(|x| x.abs() < 1e-12));
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::entropy_settings::{EntropyIrl, EntropyOptions};
use super::penalty::log_linear_dual;
use super::soft_passes::{bytes_of, check_budget, Passes};
use super::{ExpertData, LearnedReward};
use crate::demos::Demonstrations;
use crate::error::{ensure_finite, Error, Result};
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};
use crate::measure::{LearnerPolicy, OccupancyMeasure};
use crate::numeric::dot;
use crate::optim::OptimTermination;
use crate::plan::soft::{attainable_tolerance, soft_value_range, SoftValueIteration};
use crate::plan::Termination;

/// The inner soft value iteration's sweep limit at discount `γ`: ten times the
/// `ln ε_mach / ln γ` sweeps in which a γ-contraction shrinks any error by `ε_mach`
/// (plus 1000), far more than a certified tolerance needs from a warm start; reaching it is
/// an error of the gradient, never a silent approximation.
fn inner_sweep_limit(g: f64) -> usize {
    let per_epsilon = (f64::EPSILON.ln() / g.ln()).ceil();
    (10.0 * per_epsilon).min(1e12) as usize + 1000
}

/// Soft Bellman sweeps (α = 1) from `v` until the sup-norm change is 0 or has not decreased
/// for 3 sweeps (at most `limit`): the iterates then wobble at rounding level around the
/// floating-point fixed point.
fn polish(mdp: &Mdp, mut v: Vec<f64>, limit: usize) -> Vec<f64> {
    let mut w = vec![0.0; v.len()];
    let mut best = f64::INFINITY;
    let mut stale = 0;
    for _ in 0..limit {
        crate::plan::soft::soft_bellman(mdp, 1.0, &v, &mut w);
        let change = v
            .iter()
            .zip(&w)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        std::mem::swap(&mut v, &mut w);
        if !change.is_finite() || change == 0.0 {
            break;
        }
        if change < best {
            best = change;
            stale = 0;
        } else {
            stale += 1;
            if stale >= 3 {
                break;
            }
        }
    }
    v
}

/// MCE's own options inside [`EntropyIrl`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MceOptions {
    /// Discounted only: soft value iteration's certified tolerance relative to
    /// `max(1, M)`, `M` the a priori size of the soft values `(r_θ + log A)/(1−γ)`, and never
    /// below what f64 can certify ([`MaxCausalEntropy::inner_tolerance`]; default 1e-12).
    pub value_tolerance: f64,
}

impl Default for MceOptions {
    fn default() -> Self {
        MceOptions {
            value_tolerance: 1e-12,
        }
    }
}

impl EntropyOptions for MceOptions {
    fn check(&self) -> Result<()> {
        crate::plan::check_tolerance("value_tolerance", self.value_tolerance)
    }
}

/// Settings of maximum-causal-entropy IRL (see the module docs): the shared [`EntropyIrl`]
/// settings (reward model; horizon — the model's if not given, and a model without one is
/// solved discounted —; `λ`; optimiser) and [`MceOptions`]. Build with
/// `MaxCausalEntropy::default().with_…`.
pub type MaxCausalEntropy = EntropyIrl<MceOptions>;

/// The dual value and gradient at one `θ`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MceGradient {
    /// `g(θ) − (λ/2)‖θ‖²`.
    pub objective: f64,
    /// `f̃ − μ_θ − λθ`.
    pub gradient: Vec<f64>,
    /// `μ_θ`, the model's expected feature counts.
    pub expected_features: Vec<f64>,
}

/// The soft-optimal model of one `θ`: values, policy, occupancy and expected features.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MceModel {
    /// `Some(T)` for the finite-horizon model, `None` for the discounted one.
    pub horizon: Option<usize>,
    /// `V_0` (finite horizon) or `V` (discounted), per state.
    pub values: Vec<f64>,
    /// `ρ·V_0` (or `ρ·V`): the log-partition term of the dual.
    pub log_partition: f64,
    /// `π_t(a|s)` for `t = 0..T`, flat (`t·rows + row`); one step when discounted.
    policies: Vec<f64>,
    /// `Σ_t γ^t d_t(s,a)` (finite horizon) or `x(s,a) = d(s,a)/(1−γ)` (discounted), per row.
    pub occupancy: Vec<f64>,
    /// `μ_θ = Σ_{(s,a)} occupancy(s,a) f(s,a)`.
    pub expected_features: Vec<f64>,
    /// Discounted only: soft value iteration's sweeps (0 for finite horizon).
    pub sweeps: usize,
}

/// The dual of one model and target, with reusable buffers ([`MaxCausalEntropy::problem`]).
///
/// ```
/// use apprentice::envs::SlipperyGridworld;
/// use apprentice::irl::mce::MaxCausalEntropy;
/// // 4×4 slippery grid, horizon 12: at θ = 0 the policy is uniform, so for the target
/// // f̃ = μ_0 the gradient vanishes, and the dual equals E[Σ_t γ^t log(1/4)] (docs/theory.md §4.5).
/// let mdp = SlipperyGridworld::new(4).horizon(Some(12)).build()?;
/// let settings = MaxCausalEntropy::default();
/// let mu0 = settings.evaluate(&mdp, &[0.0; 16])?.expected_features;
/// let mut problem = settings.problem(&mdp, &mu0)?;
/// let g = problem.gradient(&[0.0; 16])?;
/// assert!(g.gradient.iter().all(|x| x.abs() < 1e-12));
/// let steps: f64 = (0..12).map(|t| 0.9f64.powi(t)).sum();
/// assert!((g.objective - steps * 0.25f64.ln()).abs() < 1e-10);
/// # Ok::<(), apprentice::Error>(())
/// ```
pub struct MceProblem<'a> {
    settings: MaxCausalEntropy,
    mdp: &'a Mdp,
    horizon: Option<usize>,
    target: Vec<f64>,
    passes: Passes<'a>,
    buffer: Vec<f64>,
    warm: Option<Vec<f64>>,
}

impl MceProblem<'_> {
    /// The regularised dual and its gradient at `θ` (as [`MaxCausalEntropy::gradient`]).
    pub fn gradient(&mut self, theta: &[f64]) -> Result<MceGradient> {
        let mut model = self.evaluate(theta, true)?;
        let out = self.settings.dual(&self.target, theta, &model);
        self.buffer = std::mem::take(&mut model.policies);
        if self.horizon.is_none() {
            self.warm = Some(model.values);
        }
        Ok(out)
    }

    /// The soft-optimal model of `θ` (as [`MaxCausalEntropy::evaluate`]).
    pub fn model(&mut self, theta: &[f64]) -> Result<MceModel> {
        self.evaluate(theta, false)
    }

    fn evaluate(&mut self, theta: &[f64], prune: bool) -> Result<MceModel> {
        self.settings.evaluate_with(
            self.mdp,
            &self.passes,
            self.horizon,
            theta,
            self.warm.clone(),
            std::mem::take(&mut self.buffer),
            prune,
        )
    }
}

/// The answer of [`MaxCausalEntropy::fit`] with its evidence.
///
/// ```
/// use apprentice::envs::Garnet;
/// use apprentice::irl::{mce::MaxCausalEntropy, Termination};
/// // Counts generated by the MCE policy of some θ* are matched by the fit (docs/theory.md §4.5 check 4).
/// let mdp = Garnet::new(5, 2, 2).seed(3).build()?.with_horizon(Some(4))?;
/// let settings = MaxCausalEntropy::default().with_gradient_tolerance(1e-9);
/// let target = settings.evaluate(&mdp, &[0.5, -1.0, 0.0, 2.0, 1.0])?.expected_features;
/// let fit = settings.fit(&mdp, &target)?;
/// assert_eq!(fit.termination, Termination::Converged);
/// for (m, f) in fit.model.expected_features.iter().zip(&target) {
///     assert!((m - f).abs() < 1e-8);
/// }
/// # Ok::<(), apprentice::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MceFit {
    /// The fitted reward `r_θ` in the form of the reward model
    /// ([`RewardModel::learned`](super::reward_model::RewardModel::learned): state,
    /// state-action, or linear with weights `θ`).
    pub reward: LearnedReward,
    /// The soft-optimal policy: the stationary one (discounted), or the first step's `π_0`
    /// (finite horizon) — the one written to files as `policy_probs`.
    pub policy: Policy,
    /// The soft-optimal policy of `θ` in full: non-stationary (finite horizon) or stationary.
    pub learner_policy: LearnerPolicy,
    /// The model at `θ` (values, occupancy, expected features `μ_θ`).
    pub model: MceModel,
    /// `g(θ) − (λ/2)‖θ‖²` at `θ`.
    pub objective: f64,
    /// `‖∇‖₂` at `θ`.
    pub gradient_norm: f64,
    /// Optimiser iterations.
    pub iterations: usize,
    /// Objective-and-gradient evaluations.
    pub evaluations: usize,
    /// Why the fit stopped (from [`MceFit::optimiser_termination`]).
    pub termination: super::Termination,
    /// Why the optimiser stopped, in its own terms (written to files as `termination`).
    pub optimiser_termination: OptimTermination,
}

impl MceFit {
    /// The fitted `θ` (the weights of a linear reward, else the state or state-action values).
    pub fn theta(&self) -> &[f64] {
        super::reward_model::theta_of(&self.reward)
    }
}

impl MceModel {
    /// `π_t(a|s)` (`t` is ignored for the discounted model).
    pub fn policy_prob(&self, mdp: &Mdp, t: usize, s: usize, a: usize) -> f64 {
        let t = if self.horizon.is_some() { t } else { 0 };
        self.policies[t * mdp.n_rows() + mdp.row(s, a)]
    }

    /// The per-row probabilities of step `t` (`t` ignored when discounted).
    pub fn step_probs(&self, t: usize) -> &[f64] {
        let rows = self.policies.len() / self.horizon.unwrap_or(1);
        let t = if self.horizon.is_some() { t } else { 0 };
        &self.policies[t * rows..(t + 1) * rows]
    }

    /// The finite-horizon policy (`None` when discounted).
    pub fn non_stationary_policy(&self) -> Option<NonStationaryPolicy> {
        let t = self.horizon?;
        Some(NonStationaryPolicy {
            steps: (0..t)
                .map(|i| Policy::Stochastic(self.step_probs(i).to_vec()))
                .collect(),
        })
    }

    /// The causal log-likelihood `Σ_traj Σ_t log π_t(a_t|s_t)` of `demos` under this model
    /// (finite horizon: the steps `t < T`, as the empirical counts are cut at the horizon;
    /// discounted: every step, under the stationary policy). Used to compare regularisation
    /// weights on held-out data ([`select_l2`](super::mce_selection::select_l2)).
    ///
    /// Errors: demonstrations that do not fit the model (state or action out of range), and a
    /// demonstrated action of probability 0 (the likelihood would be −∞), naming the
    /// trajectory and step.
    pub fn log_likelihood(&self, mdp: &Mdp, demos: &Demonstrations) -> Result<f64> {
        match self.log_likelihood_or_impossible(mdp, demos)? {
            Ok(l) => Ok(l),
            Err((i, t, s, a)) => Err(Error::NonFinite {
                context: format!(
                    "log-likelihood: trajectory {i}, step {t}: π(a = {a} | s = {s}) = 0 \
                     (the likelihood is −∞)"
                ),
            }),
        }
    }

    /// [`log_likelihood`](Self::log_likelihood), or the first `(trajectory, step, state,
    /// action)` whose demonstrated action has probability 0.
    #[allow(clippy::type_complexity)]
    pub(crate) fn log_likelihood_or_impossible(
        &self,
        mdp: &Mdp,
        demos: &Demonstrations,
    ) -> Result<std::result::Result<f64, (usize, usize, u32, u32)>> {
        demos.validate(mdp)?;
        let mut total = 0.0;
        for (i, traj) in demos.trajectories().iter().enumerate() {
            for (t, (s, a)) in traj.pairs().enumerate() {
                if self.horizon.is_some_and(|h| t >= h) {
                    break;
                }
                let p = self.policy_prob(mdp, t, s as usize, a as usize);
                if p == 0.0 {
                    return Ok(Err((i, t, s, a)));
                }
                total += p.ln();
            }
        }
        ensure_finite(&[total], "log-likelihood")?;
        Ok(Ok(total))
    }

    /// The discounted policy (`None` for finite horizon).
    pub fn stationary_policy(&self) -> Option<Policy> {
        self.horizon
            .is_none()
            .then(|| Policy::Stochastic(self.policies.clone()))
    }
}

impl MaxCausalEntropy {
    /// The kebab-case name of the method (`"mce"`).
    pub const NAME: &'static str = "mce";

    /// Sets the inner soft value iteration's relative tolerance (discounted models).
    pub fn with_value_tolerance(mut self, tolerance: f64) -> Self {
        self.options.value_tolerance = tolerance;
        self
    }

    /// Checks the settings ([`EntropyIrl::check`]) and their fit to the model, and returns
    /// the horizon (`None`: discounted).
    fn resolve(&self, mdp: &Mdp) -> Result<Option<usize>> {
        self.check()?;
        self.reward.dim(mdp)?;
        match self.horizon.or(mdp.horizon()) {
            Some(0) => Err(Error::setting("horizon", "must be at least 1")),
            Some(t) => {
                // The per-step policies (T · rows f64), checked before anything is allocated.
                check_budget(
                    &format!(
                        "maximum causal entropy IRL with horizon {t} ({t} steps × {} state-action rows)",
                        mdp.n_rows()
                    ),
                    bytes_of(t as u64, 8 * mdp.n_rows() as u64),
                )?;
                Ok(Some(t))
            }
            None if mdp.discount() < 1.0 => Ok(None),
            None => Err(Error::Unsupported(
                "maximum causal entropy IRL needs a horizon or a discount below 1".into(),
            )),
        }
    }

    /// The soft-optimal model of `θ` on `mdp` (module docs), from the model's `ρ`.
    pub fn evaluate(&self, mdp: &Mdp, theta: &[f64]) -> Result<MceModel> {
        let horizon = self.resolve(mdp)?;
        self.evaluate_with(
            mdp,
            &Passes::new(mdp),
            horizon,
            theta,
            None,
            Vec::new(),
            false,
        )
    }

    /// Evaluates `θ`, reusing `buffer` (any length) for the per-step policies. With `prune`
    /// (gradients only) the finite-horizon passes skip the states that cannot be occupied at
    /// each step: `log_partition`, `occupancy` and `expected_features` are bitwise unchanged,
    /// but `values` off the support of `ρ` and the policies of unreachable (step, state) pairs
    /// are unspecified.
    #[allow(clippy::too_many_arguments)]
    fn evaluate_with(
        &self,
        mdp: &Mdp,
        passes: &Passes<'_>,
        horizon: Option<usize>,
        theta: &[f64],
        warm: Option<Vec<f64>>,
        buffer: Vec<f64>,
        prune: bool,
    ) -> Result<MceModel> {
        let rewards = self.reward.row_rewards(mdp, theta)?;
        let g = mdp.discount();
        let (values, policies, occupancy, sweeps) = match horizon {
            Some(t) => {
                let mut pol = buffer;
                // Every entry is overwritten by the backward pass.
                pol.resize(t * mdp.n_rows(), 0.0);
                // Both passes run on a thread of the pool: their per-step parallel sweeps then
                // share the work by stealing, instead of each step being handed to the pool
                // from outside it and waited for (several µs per step, which is most of a
                // step's time on a 32 × 32 grid).
                let (v0, occ) = rayon::scope(|_| -> Result<_> {
                    let v0 = passes.soft_backward(&rewards, t, g, &mut pol, prune)?;
                    let occ = passes.forward(&pol, mdp.initial(), t, g, prune)?;
                    Ok((v0, occ))
                })?;
                if !prune {
                    // The policies are returned to the user (gradients only reuse the buffer).
                    passes.policies_in_row_order(&mut pol);
                }
                (v0, pol, occ, 0)
            }
            None => {
                let learned = mdp.with_rewards(rewards)?;
                let tolerance = self.inner_tolerance(&learned)?;
                let limit = inner_sweep_limit(g);
                let first = SoftValueIteration {
                    initial_values: warm,
                    ..SoftValueIteration::default()
                        .with_tolerance(tolerance)
                        .with_max_iterations(limit)
                }
                .solve(&learned)?;
                if first.termination != Termination::Converged {
                    return Err(Error::Solver {
                        method: "maximum causal entropy IRL",
                        reason: format!(
                            "soft value iteration did not certify {tolerance:.3e} in {} sweeps (bound {:.3e})",
                            first.iterations, first.bound
                        ),
                    });
                }
                // Polish: the certified tolerance rests on the worst-case rounding of a sweep,
                // but the iterates keep contracting until they settle within a few ulps of the
                // floating-point fixed point (error ≈ ε‖V‖/(1−γ), far below the certificate at
                // high γ). The dual objective's noise is what limits L-BFGS, so sweep on until
                // the change stops decreasing (or is 0), then certify once more.
                let polished = polish(&learned, first.values, limit);
                let sol = SoftValueIteration {
                    initial_values: Some(polished),
                    ..SoftValueIteration::default()
                        .with_tolerance(tolerance)
                        .with_max_iterations(1)
                }
                .solve(&learned)?;
                if sol.bound > tolerance {
                    return Err(Error::Solver {
                        method: "maximum causal entropy IRL",
                        reason: format!(
                            "soft value iteration did not certify {tolerance:.3e} in {} sweeps (bound {:.3e})",
                            sol.iterations, sol.bound
                        ),
                    });
                }
                let occ = OccupancyMeasure::default().compute(&learned, &sol.policy)?;
                let pol = match sol.policy {
                    Policy::Stochastic(p) => p,
                    Policy::Deterministic(_) => unreachable!("soft policies are stochastic"),
                };
                (
                    sol.values,
                    pol,
                    occ.unnormalised_state_action(),
                    sol.iterations,
                )
            }
        };
        let expected_features = self.reward.expected_features(mdp, &occupancy)?;
        ensure_finite(&expected_features, "expected feature counts μ_θ")?;
        let log_partition = dot(mdp.initial(), &values);
        Ok(MceModel {
            horizon,
            values,
            log_partition,
            policies,
            occupancy,
            expected_features,
            sweeps,
        })
    }

    /// The certified tolerance of the inner soft value iteration for the model with the
    /// rewards `r_θ` (discounted only): `value_tolerance · max(1, M)` with
    /// `M = max(|L|, |U|)` the a priori size of the soft values
    /// ([`soft_value_range`]: `(r + log A)/(1−γ)`, the entropy part included), and never
    /// below the f64-attainable [`attainable_tolerance`] (`≈ 8(R_len + 2A + 6)·ε·M/(1−γ)`),
    /// so that the inner solve can always certify it (`proofs/mce_irl.md`, item 9).
    pub fn inner_tolerance(&self, learned: &Mdp) -> Result<f64> {
        let (lo, hi) = soft_value_range(learned, 1.0);
        let size = lo.abs().max(hi.abs());
        let floor = attainable_tolerance(learned, 1.0);
        if !(size.is_finite() && floor.is_finite()) {
            return Err(Error::NonFinite {
                context: "soft values: (max|r_θ| + log A)/(1−γ) overflows".into(),
            });
        }
        Ok((self.options.value_tolerance * size.max(1.0)).max(floor))
    }

    /// The regularised dual `g(θ) − (λ/2)‖θ‖²` and its gradient `f̃ − μ_θ − λθ` for the target
    /// counts `target = f̃`, from the model's `ρ`. Cost: module docs. For many gradients on
    /// one model use [`MaxCausalEntropy::problem`], which keeps its buffers.
    pub fn gradient(&self, mdp: &Mdp, target: &[f64], theta: &[f64]) -> Result<MceGradient> {
        self.problem(mdp, target)?.gradient(theta)
    }

    /// A reusable dual for `mdp` and target counts `f̃`: the transposed transitions and the
    /// per-step policy buffer (`T · rows` f64) are allocated once, and discounted evaluations
    /// warm-start soft value iteration at the previous `V`.
    pub fn problem<'a>(&self, mdp: &'a Mdp, target: &[f64]) -> Result<MceProblem<'a>> {
        let horizon = self.resolve(mdp)?;
        self.check_target(mdp, target)?;
        Ok(MceProblem {
            settings: self.clone(),
            mdp,
            horizon,
            target: target.to_vec(),
            passes: Passes::new(mdp),
            buffer: Vec::new(),
            warm: None,
        })
    }

    /// Fits `θ` to the expert, starting at `θ = 0` (module docs):
    /// - demonstrations: `f̃` is their empirical count with the model's `γ`, cut at the
    ///   horizon, and `ρ` their empirical start distribution;
    /// - feature expectations: `f̃` itself (discount `γ`, over the horizon if there is one, in
    ///   the reward model's coordinates) from the model's `ρ`.
    ///
    /// Either way it maximises `g(θ) − (λ/2)‖θ‖²`. Other forms of the expert are refused
    /// ([`crate::Error::Unsupported`]).
    pub fn fit<'e>(&self, mdp: &Mdp, expert: impl Into<ExpertData<'e>>) -> Result<MceFit> {
        let horizon = self.resolve(mdp)?;
        let (learn, target) =
            self.expert_target(mdp, expert.into(), horizon, mdp.discount(), Self::NAME)?;
        self.fit_target(&learn, &target)
    }

    fn fit_target(&self, mdp: &Mdp, target: &[f64]) -> Result<MceFit> {
        let mut problem = self.problem(mdp, target)?;
        let max = self.optimiser().maximise(
            |theta, grad| {
                let d = problem.gradient(theta)?;
                grad.copy_from_slice(&d.gradient);
                Ok(d.objective)
            },
            vec![0.0; target.len()],
        )?;
        let model = problem.model(&max.x)?;
        let (policy, learner_policy) = match model.horizon {
            Some(_) => {
                let p = model.non_stationary_policy().expect("finite horizon");
                (p.steps[0].clone(), LearnerPolicy::NonStationary(p))
            }
            None => {
                let p = model.stationary_policy().expect("discounted");
                (p.clone(), LearnerPolicy::Stationary(p))
            }
        };
        Ok(MceFit {
            reward: self.reward.learned(mdp, &max.x)?,
            objective: max.value,
            gradient_norm: max.gradient_norm,
            iterations: max.iterations,
            evaluations: max.evaluations,
            termination: max.termination.into(),
            optimiser_termination: max.termination,
            policy,
            learner_policy,
            model,
        })
    }

    fn dual(&self, target: &[f64], theta: &[f64], model: &MceModel) -> MceGradient {
        let (objective, gradient) = log_linear_dual(
            self.l2,
            target,
            theta,
            model.log_partition,
            &model.expected_features,
        );
        MceGradient {
            objective,
            gradient,
            expected_features: model.expected_features.clone(),
        }
    }
}

super::fit_method::impl_irl_method!(MaxCausalEntropy);
