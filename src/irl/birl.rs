//! Bayesian IRL with PolicyWalk (Ramachandran & Amir, IJCAI 2007), docs/theory.md §4.7,
//! `proofs/bayesian_irl.md`.
//!
//! **Model.** A reward per state `R ∈ [−R_max, R_max]^n` (copied to every action of the state),
//! a prior `P(R)` ([`Prior`]), and demonstration pairs `O = {(s_i, a_i)}` with the
//! **per-state-normalised** Boltzmann likelihood
//! `P(O|R) = Π_i exp(αQ*(s_i,a_i;R)) / Z_i(R)`, `Z_i(R) = Σ_b exp(αQ*(s_i,b;R))`,
//! where `α` is the expert's confidence. The paper writes one constant `1/Z` in front of
//! `exp(αΣ_i Q*(s_i,a_i))`; but the normaliser of each pair depends on `R`, so dropping it
//! changes the posterior (it would, for instance, reward scaling `R` up whenever the demonstrated
//! actions are optimal, and it is not invariant to potential shaping). This module implements
//! the normalised form. Everything is in log space: `log P(O|R) = Σ_i αQ*(s_i,a_i) −
//! lse_b αQ*(s_i,b)`.
//!
//! The likelihood is computed from `Q*`, which is unique, never from a particular optimal
//! policy: when `Q*` has ties (for `R = 0` every policy is optimal) the policy kept by the walk
//! is only a device for computing `Q*` quickly.
//!
//! **PolicyWalk.** A Metropolis chain on the grid `(δℤ)^n ∩ [−R_max, R_max]^n` started at
//! `R = 0`. Each step picks a coordinate `j` and a sign uniformly and proposes `R̃ = R ± δe_j`.
//! - A proposal outside the box is **rejected** (the chain stays put and the step counts as a
//!   [boundary rejection](PolicyWalkChain::boundary_rejections)). Re-drawing among in-box
//!   neighbours instead would make the proposal asymmetric at the boundary and break detailed
//!   balance.
//! - The chain keeps a policy `π` optimal for the current `R` and `V^π(R)`. Because `V^π` is
//!   linear in `R`, `V^π(R̃) = V^π(R) ± δ·c_j` with `c_j = (I − γP_π)⁻¹e_j` (one solve per policy
//!   and coordinate, cached while `π` stays). If no `(s,a)` has `Q^π(s,a;R̃) > Q^π(s,π(s);R̃)`
//!   (beyond a rounding threshold), `π` is still optimal and `Q*(R̃) = Q^π(R̃)`; otherwise
//!   policy iteration **warm-started from `π`** under `R̃` gives `π̃` and `Q*(R̃)`.
//! - Accept with probability `min{1, P(R̃|O)/P(R|O)}`, tested as `ln u < ln P(R̃|O) − ln P(R|O)`.
//!
//! The proposal is symmetric (both directions have probability `1/(2n)`) and a rejected move
//! stays put, so the chain satisfies detailed balance with respect to the posterior restricted
//! to the grid; it is irreducible on the grid wherever the prior is positive, so its empirical
//! distribution converges to that posterior. Returns the posterior mean (over all post-burn-in
//! steps), thinned samples, the acceptance rate, boundary rejections and the number of policy
//! iteration runs.
//!
//! **Priors on the grid.** The prior is the product of per-state densities evaluated at the grid
//! points (the normaliser cancels in the acceptance ratio): uniform, Gaussian `N(0, σ²)`,
//! Laplace `(0, b)`, and Beta`(a, b)` **rescaled to the box**: `x = (R + R_max)/(2R_max) ∈
//! [0, 1]` has density `∝ x^{a−1}(1−x)^{b−1}`. Beta needs `a, b ≥ 1` so that the density is
//! finite at the box corners (which are grid points); with `a > 1` (or `b > 1`) the grid points
//! at `−R_max` (or `+R_max`) have prior zero and are never visited.
//!
//! **Cost.** Per step O(nnz(P) + m) (one gather per row for `Q̃`, one log-sum-exp per state),
//! plus, the first time a coordinate is proposed under a policy, one sparse solve (or, up to
//! [`DENSE_INVERSE_MAX_STATES`] states, one dense O(n³) LU giving every column), plus a
//! warm-started policy-iteration run when the proposal changes the optimal policy (it starts
//! from a policy optimal for a neighbouring reward). Measured (noisy, shared machine): on the
//! 8×8 macro-cell gridworld (64 states, 4 actions, 32 demonstrations of 20 steps), 21 000 steps
//! take 2–4 s, dominated by about 4000 policy-iteration runs. Memory: the column cache holds up to `n` vectors of length `n`
//! for models up to [`COLUMN_CACHE_MAX_STATES`] states; larger models evaluate `π` under `R̃`
//! directly each step. Exactly recomputed `V^π` every [`REFRESH_INTERVAL`] accepted moves, so the
//! incremental updates cannot drift.
//!
//! **Several chains and diagnostics.** [`PolicyWalk::fit`] runs
//! [`chains`](PolicyWalk::chains) `K` independent chains in parallel (stream `c` of the seeded
//! generator for chain `c`; chain 0 starts at `R = 0`, the others at uniformly drawn interior
//! grid points) and reports per state the effective
//! sample size, split-R̂ and the Monte-Carlo standard error of the pooled posterior mean
//! ([`super::mcmc_diagnostics`]: Geyer's initial monotone sequence, BDA3 split-R̂). The stored
//! draws (`chains·samples/thin` vectors of `n` rewards) are checked against the memory budget
//! before the chains run.
//!
//! Discounted models only (policy iteration).
//!
//! ```
//! use apprentice::irl::birl::{PolicyWalk, Prior};
//! use apprentice::irl::Visit;
//! use apprentice::mdp::{Mdp, Rewards};
//! // Two states; action 0 stays, action 1 switches; γ = 0.9. The expert always heads to
//! // state 1 and stays there, so the posterior should favour R(1) > R(0).
//! let mdp = Mdp::builder(2, 2)
//!     .transition(0, 0, 0, 1.0).transition(0, 1, 1, 1.0)
//!     .transition(1, 0, 1, 1.0).transition(1, 1, 0, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0, 0.0])).discount(0.9).build()?;
//! let pair = |s, a| Visit::new(0, s, a, 1.0);
//! let visits = vec![vec![pair(0, 1), pair(1, 0), pair(1, 0), pair(1, 0)]];
//! let out = PolicyWalk::default()
//!     .with_step(0.25).with_samples(4000).with_burn_in(500).with_seed(7)
//!     .with_prior(Prior::Uniform)
//!     .fit(&mdp, &visits)?;
//! let mean = out.reward.state_rewards().unwrap();
//! assert!(mean[1] > mean[0]);
//! assert!(out.chains[0].acceptance_rate > 0.0 && out.chains[0].acceptance_rate < 1.0);
//! # Ok::<(), apprentice::Error>(())
//! ```

use std::sync::atomic::{AtomicU64, Ordering};

use faer::linalg::solvers::Solve;
use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::penalty::{check_non_negative, check_positive};
use super::{ExpertData, LearnedReward, Termination};
use crate::error::{Error, Result};
use crate::mdp::{Mdp, Policy};
use crate::plan::linear::{solve_discounted, LinearSolver};
use crate::plan::{q_from_v, PolicyIteration};

/// Steps of one chain between two calls of the progress observer
/// ([`PolicyWalk::fit_observed`]).
pub const PROGRESS_STEPS: usize = 1024;

/// Models up to this many states cache the columns `(I − γP_π)⁻¹e_j`.
pub const COLUMN_CACHE_MAX_STATES: usize = 2048;
/// Models up to this many states compute all columns at once by one dense LU per policy
/// (O(n³), cheaper than a sparse factorisation per column at this size).
pub const DENSE_INVERSE_MAX_STATES: usize = 256;
/// `V^π(R)` is recomputed by an exact solve after this many incremental updates.
pub const REFRESH_INTERVAL: usize = 1000;

/// A prior over rewards, a product of identical per-state densities (module docs). Written to
/// files as `{"kind": "gaussian", "std_dev": σ}` (kebab-case kinds).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Prior {
    /// Uniform on the box `[−R_max, R_max]^n`.
    Uniform,
    /// `N(0, σ²)` per state, truncated to the box.
    Gaussian {
        /// `σ > 0`.
        std_dev: f64,
    },
    /// Laplace `∝ exp(−|R|/b)` per state, truncated to the box.
    Laplace {
        /// `b > 0`.
        scale: f64,
    },
    /// Beta`(a, b)` rescaled from `[0, 1]` to `[−R_max, R_max]`; `a, b ≥ 1`.
    Beta {
        /// `a ≥ 1`.
        a: f64,
        /// `b ≥ 1`.
        b: f64,
    },
}

impl Prior {
    /// Checks the parameters.
    pub fn check(&self) -> Result<()> {
        match *self {
            Prior::Uniform => Ok(()),
            Prior::Gaussian { std_dev } => check_positive("prior.std_dev", std_dev),
            Prior::Laplace { scale } => check_positive("prior.scale", scale),
            Prior::Beta { a, b } => {
                for (name, x) in [("prior.a", a), ("prior.b", b)] {
                    if !(x.is_finite() && x >= 1.0) {
                        return Err(Error::setting(
                            name,
                            format!("must be a finite number ≥ 1 (the density must be finite at the box corners), got {x}"),
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// Unnormalised log density of one coordinate `r ∈ [−R_max, R_max]` (`−∞` where the density
    /// is zero).
    pub fn log_density(&self, r: f64, r_max: f64) -> f64 {
        match *self {
            Prior::Uniform => 0.0,
            Prior::Gaussian { std_dev } => -0.5 * (r / std_dev).powi(2),
            Prior::Laplace { scale } => -r.abs() / scale,
            Prior::Beta { a, b } => {
                let x = ((r + r_max) / (2.0 * r_max)).clamp(0.0, 1.0);
                let term = |e: f64, y: f64| if e == 0.0 { 0.0 } else { e * y.ln() };
                term(a - 1.0, x) + term(b - 1.0, 1.0 - x)
            }
        }
    }
}

/// Settings of PolicyWalk (see the module docs): `PolicyWalk::default().with_…`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PolicyWalk {
    /// Expert confidence `α > 0`. Default 1.
    pub confidence: f64,
    /// Box half-width `R_max > 0`. Default 1.
    pub r_max: f64,
    /// Grid step `δ ∈ (0, R_max]`. Default 0.1.
    pub step: f64,
    /// Prior. Default uniform.
    pub prior: Prior,
    /// Steps after burn-in (each contributes to the mean). Default 10 000.
    pub samples: usize,
    /// Steps discarded first. Default 1000.
    pub burn_in: usize,
    /// Keep every `thin`-th post-burn-in state in [`PolicyWalkChain::samples`]. Default 1.
    pub thin: usize,
    /// Seed of the `ChaCha8` generator. Default 0.
    pub seed: u64,
    /// Record the first this many steps in [`PolicyWalkChain::trace`]. Default 0.
    pub record_steps: usize,
    /// Relative threshold (times `R_max/(1−γ)`) below which an action is not "better" than the
    /// policy's; also passed to policy iteration. Default 1e-12.
    pub improvement_threshold: f64,
    /// Independent chains `K ≥ 1`, run in parallel (module docs). Default 1.
    pub chains: usize,
}

impl Default for PolicyWalk {
    fn default() -> Self {
        PolicyWalk {
            confidence: 1.0,
            r_max: 1.0,
            step: 0.1,
            prior: Prior::Uniform,
            samples: 10_000,
            burn_in: 1_000,
            thin: 1,
            seed: 0,
            record_steps: 0,
            improvement_threshold: 1e-12,
            chains: 1,
        }
    }
}

/// One recorded step of the chain.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct WalkStep {
    /// The reward before the step.
    pub from: Vec<f64>,
    /// The proposed reward (may lie outside the box).
    pub proposal: Vec<f64>,
    /// `ln P(R̃|O) − ln P(R|O)` (`−∞` for a boundary rejection or a zero prior).
    pub log_ratio: f64,
    /// Whether the proposal left the box (and was rejected).
    pub boundary: bool,
    /// Whether policy iteration ran to find `Q*(R̃)`.
    pub ran_policy_iteration: bool,
    /// Whether the proposal was accepted.
    pub accepted: bool,
}

/// One chain of [`PolicyWalk::fit`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PolicyWalkChain {
    /// This chain's posterior mean estimate: the average reward over its post-burn-in steps.
    pub mean: Vec<f64>,
    /// Every `thin`-th post-burn-in reward.
    pub samples: Vec<Vec<f64>>,
    /// Total steps (burn-in + samples).
    pub steps: usize,
    /// Accepted proposals.
    pub accepted: usize,
    /// `accepted / steps`.
    pub acceptance_rate: f64,
    /// Proposals rejected because they left the box.
    pub boundary_rejections: usize,
    /// Warm-started policy-iteration runs (proposals under which `π` was no longer optimal).
    pub policy_iterations: usize,
    /// The final reward of the chain.
    pub final_reward: Vec<f64>,
    /// A policy optimal for the final reward.
    pub final_policy: Vec<u32>,
    /// The first [`PolicyWalk::record_steps`] steps.
    pub trace: Vec<WalkStep>,
}

/// The answer of [`PolicyWalk::fit`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PolicyWalkOutcome {
    /// The posterior mean estimate, a state reward: the average of the chains' means (all
    /// chains have the same length, so this is the mean over every post-burn-in step of every
    /// chain).
    pub reward: LearnedReward,
    /// An optimal policy of the posterior mean (policy iteration).
    pub policy: Policy,
    /// [`Termination::Completed`]: the chains ran their fixed length (whether they mixed is
    /// for [`PolicyWalkOutcome::diagnostics`] to say).
    pub termination: Termination,
    /// MCMC steps of all chains together (burn-in included).
    pub iterations: usize,
    /// Every chain, in order (chain 0 starts at `R = 0`).
    pub chains: Vec<PolicyWalkChain>,
    /// Per state: ESS, split-R̂, MCSE, mean and sd of the stored draws of all chains
    /// ([`crate::irl::mcmc_diagnostics`]); `None` when each chain stored fewer than 4 draws.
    pub diagnostics: Option<Vec<super::mcmc_diagnostics::Diagnostics>>,
}

/// Counts of demonstrated pairs per model row, and their totals per state.
struct PairCounts {
    rows: Vec<f64>,
    states: Vec<f64>,
}

fn pair_counts(mdp: &Mdp, pairs: &[(usize, usize)]) -> Result<PairCounts> {
    let mut rows = vec![0.0; mdp.n_rows()];
    let mut states = vec![0.0; mdp.n_states()];
    for (i, &(s, a)) in pairs.iter().enumerate() {
        if s >= mdp.n_states() || a >= mdp.n_actions(s) {
            return Err(Error::setting(
                "pairs",
                format!(
                    "pair {i} = (state {s}, action {a}) does not exist in the model ({} states)",
                    mdp.n_states()
                ),
            ));
        }
        rows[mdp.row(s, a)] += 1.0;
        states[s] += 1.0;
    }
    Ok(PairCounts { rows, states })
}

/// `Σ_i αQ(s_i,a_i) − ln Σ_b exp(αQ(s_i,b))` from per-row `Q`.
fn log_likelihood_from_q(mdp: &Mdp, q: &[f64], counts: &PairCounts, alpha: f64) -> f64 {
    let mut ll = 0.0;
    for s in 0..mdp.n_states() {
        if counts.states[s] == 0.0 {
            continue;
        }
        let rows = mdp.rows_of(s);
        let qs = &q[rows.clone()];
        let m = qs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let lse = m + qs.iter().map(|x| (alpha * (x - m)).exp()).sum::<f64>().ln() / alpha;
        for (row, &x) in rows.zip(qs) {
            let c = counts.rows[row];
            if c != 0.0 {
                ll += c * alpha * (x - lse);
            }
        }
    }
    ll
}

fn check_confidence(alpha: f64) -> Result<()> {
    check_positive("confidence", alpha)
}

/// The BIRL log-likelihood `Σ_i αQ*(s_i,a_i) − ln Z_i` of `pairs` under the model's own (per-row)
/// rewards, from `Q*` computed by a fresh policy-iteration solve. Cost: one PI solve, O(m).
///
/// ```
/// use apprentice::irl::birl::log_likelihood;
/// use apprentice::mdp::{Mdp, Rewards};
/// // One state, two self-loops with rewards 0 and 1, γ = ½: Q* = (1, 2), so with α = 1 the
/// // pair (0, 1) has likelihood e²/(e + e²).
/// let mdp = Mdp::builder(1, 2).transition(0, 0, 0, 1.0).transition(0, 1, 0, 1.0)
///     .rewards(Rewards::PerRow(vec![0.0, 1.0])).discount(0.5).build()?;
/// let ll = log_likelihood(&mdp, &[(0, 1)], 1.0)?;
/// let e = 1.0f64.exp();
/// assert!((ll - (e * e / (e + e * e)).ln()).abs() < 1e-12);
/// # Ok::<(), apprentice::Error>(())
/// ```
pub fn log_likelihood(mdp: &Mdp, pairs: &[(usize, usize)], confidence: f64) -> Result<f64> {
    check_confidence(confidence)?;
    let counts = pair_counts(mdp, pairs)?;
    let sol = PolicyIteration::default().solve(mdp)?;
    let q = q_from_v(mdp, &sol.values);
    crate::error::ensure_finite(&q, "BIRL Q*")?;
    Ok(log_likelihood_from_q(mdp, &q, &counts, confidence))
}

/// The chain's current point: reward on the grid, a policy optimal for it, its values and `Q*`.
struct Point {
    k: Vec<i64>,
    policy: Vec<u32>,
    values: Vec<f64>,
    q: Vec<f64>,
    log_post: f64,
}

impl PolicyWalk {
    /// The kebab-case name of the method (`"birl"`).
    pub const NAME: &'static str = "birl";

    /// Sets the confidence `α`.
    pub fn with_confidence(mut self, alpha: f64) -> Self {
        self.confidence = alpha;
        self
    }
    /// Sets `R_max`.
    pub fn with_r_max(mut self, r_max: f64) -> Self {
        self.r_max = r_max;
        self
    }
    /// Sets the grid step `δ`.
    pub fn with_step(mut self, step: f64) -> Self {
        self.step = step;
        self
    }
    /// Sets the prior.
    pub fn with_prior(mut self, prior: Prior) -> Self {
        self.prior = prior;
        self
    }
    /// Sets the number of post-burn-in steps.
    pub fn with_samples(mut self, samples: usize) -> Self {
        self.samples = samples;
        self
    }
    /// Sets the burn-in.
    pub fn with_burn_in(mut self, burn_in: usize) -> Self {
        self.burn_in = burn_in;
        self
    }
    /// Sets the thinning interval.
    pub fn with_thin(mut self, thin: usize) -> Self {
        self.thin = thin;
        self
    }
    /// Sets the seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Records the first `n` steps.
    pub fn with_record_steps(mut self, n: usize) -> Self {
        self.record_steps = n;
        self
    }
    /// Sets the number of independent chains.
    pub fn with_chains(mut self, chains: usize) -> Self {
        self.chains = chains;
        self
    }
    /// Sets the relative improvement threshold.
    pub fn with_improvement_threshold(mut self, threshold: f64) -> Self {
        self.improvement_threshold = threshold;
        self
    }

    /// Checks every setting (a typed error naming the field).
    pub fn check(&self) -> Result<()> {
        self.grid_max().map(|_| ())
    }

    /// Checks the settings; returns the largest grid index `K` (grid points `kδ`, `|k| ≤ K`).
    fn grid_max(&self) -> Result<i64> {
        if self.chains == 0 {
            return Err(Error::setting("chains", "must be at least 1"));
        }
        check_confidence(self.confidence)?;
        self.prior.check()?;
        check_positive("r_max", self.r_max)?;
        check_positive("step", self.step)?;
        let ratio = self.r_max / self.step;
        if ratio < 1.0 - 1e-12 {
            return Err(Error::setting(
                "step",
                format!(
                    "δ = {} exceeds R_max = {}: the grid would be the single point 0",
                    self.step, self.r_max
                ),
            ));
        }
        if ratio > 1e9 {
            return Err(Error::setting(
                "step",
                format!("R_max/δ = {ratio:e} grid points per side is too many"),
            ));
        }
        if self.samples == 0 {
            return Err(Error::setting("samples", "must be at least 1"));
        }
        if self.thin == 0 {
            return Err(Error::setting("thin", "must be at least 1"));
        }
        check_non_negative("improvement_threshold", self.improvement_threshold)?;
        Ok((ratio * (1.0 + 1e-12)).floor() as i64)
    }

    /// Refuses chains whose stored draws would exceed the memory budget
    /// ([`crate::budget::check_budget`]): `chains·⌈samples/thin⌉` vectors of `n`
    /// rewards.
    fn check_memory(&self, n: usize, chains: usize) -> Result<()> {
        let kept = self.samples.div_ceil(self.thin.max(1));
        crate::budget::check_budget(
            &format!(
                "BIRL with {chains} chain(s) of {} samples (thin {}) on {n} states (chains·samples·(8·states + 24) bytes of stored draws)",
                self.samples, self.thin
            ),
            crate::budget::product(&[chains, kept, 8 * n + 24]),
        )
    }

    /// Runs [`chains`](Self::chains) `K ≥ 1` independent chains on the expert's
    /// demonstrated pairs, in parallel (rayon). The expert: demonstrations, unweighted visits
    /// or a deterministic policy (one pair per state) — [`ExpertData::pairs`]; weighted visits,
    /// feature expectations and stochastic policies are refused ([`Error::Unsupported`]).
    ///
    /// Chain `c` draws from the `ChaCha8` generator seeded with [`seed`](Self::seed) on stream
    /// `c`; chain 0 starts at `R = 0`, chain `c ≥ 1` at a grid point drawn uniformly from the
    /// interior `|k| ≤ K − 1` of the grid by its own generator (over-dispersed starts make
    /// split-R̂ informative; every prior here is positive on the interior). The result is the
    /// same for any number of threads. Diagnostics per state ([`crate::irl::mcmc_diagnostics`])
    /// are computed on the stored draws (every post-burn-in step when `thin = 1`) when each
    /// chain stored at least 4. Discounted models only.
    pub fn fit<'e>(
        &self,
        mdp: &Mdp,
        expert: impl Into<ExpertData<'e>>,
    ) -> Result<PolicyWalkOutcome> {
        self.fit_observed(mdp, expert, &|_| {})
    }

    /// [`fit`](Self::fit), calling `progress(steps)` with the number of steps done by all
    /// chains together (burn-in included; out of `chains · (burn_in + samples)`) every
    /// [`PROGRESS_STEPS`] steps of each chain. The observer only watches: the draws are the
    /// same as without it.
    pub fn fit_observed<'e>(
        &self,
        mdp: &Mdp,
        expert: impl Into<ExpertData<'e>>,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<PolicyWalkOutcome> {
        use rayon::prelude::*;
        crate::plan::require_discounted(mdp, "PolicyWalk")?;
        let kmax = self.grid_max()?;
        let pairs = expert.into().pairs(mdp, Self::NAME)?;
        let chains = self.chains;
        self.check_memory(mdp.n_states(), chains)?;
        let counts = pair_counts(mdp, &pairs)?;
        let done = AtomicU64::new(0);
        let runs = (0..chains)
            .into_par_iter()
            .map(|c| self.run_chain(mdp, &counts, kmax, c, &done, progress))
            .collect::<Result<Vec<_>>>()?;
        let n = mdp.n_states();
        let mean: Vec<f64> = (0..n)
            .map(|s| runs.iter().map(|r| r.mean[s]).sum::<f64>() / chains as f64)
            .collect();
        let diagnostics = if runs[0].samples.len() >= 4 {
            let mut out = Vec::with_capacity(n);
            let mut columns: Vec<Vec<f64>> = vec![Vec::new(); chains];
            for s in 0..n {
                for (col, r) in columns.iter_mut().zip(&runs) {
                    col.clear();
                    col.extend(r.samples.iter().map(|x| x[s]));
                }
                let refs: Vec<&[f64]> = columns.iter().map(|c| c.as_slice()).collect();
                out.push(super::mcmc_diagnostics::diagnose(&refs)?);
            }
            Some(out)
        } else {
            None
        };
        let greedy = PolicyIteration::default().solve(&mdp.with_state_rewards(&mean)?)?;
        Ok(PolicyWalkOutcome {
            reward: LearnedReward::state(mdp, mean)?,
            policy: Policy::Deterministic(greedy.policy),
            termination: Termination::Completed,
            iterations: runs.iter().map(|r| r.steps).sum(),
            chains: runs,
            diagnostics,
        })
    }

    fn run_chain(
        &self,
        mdp: &Mdp,
        counts: &PairCounts,
        kmax: i64,
        chain: usize,
        done: &AtomicU64,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<PolicyWalkChain> {
        let n = mdp.n_states();
        let g = mdp.discount();
        let delta = self.step;
        let alpha = self.confidence;
        let threshold = self.improvement_threshold * self.r_max / (1.0 - g);
        let pi_settings = PolicyIteration {
            improvement_threshold: self.improvement_threshold,
            ..PolicyIteration::default()
        };
        let reward_of = |k: &[i64]| -> Vec<f64> { k.iter().map(|&x| x as f64 * delta).collect() };
        let log_prior = |k: &[i64]| -> f64 {
            k.iter()
                .map(|&x| self.prior.log_density(x as f64 * delta, self.r_max))
                .sum()
        };

        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(chain as u64);
        let mut cur = if chain == 0 || kmax < 2 {
            // Start at R = 0: every policy is optimal and Q* = 0.
            let k = vec![0i64; n];
            let policy = vec![0u32; n];
            let values = vec![0.0; n];
            let q = vec![0.0; mdp.n_rows()];
            let lp = log_prior(&k) + log_likelihood_from_q(mdp, &q, counts, alpha);
            Point {
                k,
                policy,
                values,
                q,
                log_post: lp,
            }
        } else {
            // An over-dispersed start: a uniform interior grid point, solved by PI.
            let k: Vec<i64> = (0..n)
                .map(|_| rng.random_range(-(kmax - 1)..=kmax - 1))
                .collect();
            let m = mdp.with_state_rewards(&reward_of(&k))?;
            let sol = pi_settings.solve(&m)?;
            let q = q_from_v(&m, &sol.values);
            let lp = log_prior(&k) + log_likelihood_from_q(mdp, &q, counts, alpha);
            Point {
                k,
                policy: sol.policy,
                values: sol.values,
                q,
                log_post: lp,
            }
        };
        if !cur.log_post.is_finite() {
            return Err(Error::setting(
                "prior",
                format!("the prior density is zero at the starting reward of chain {chain}"),
            ));
        }

        let cache_columns = n <= COLUMN_CACHE_MAX_STATES;
        let mut columns: Vec<Option<Vec<f64>>> = vec![None; if cache_columns { n } else { 0 }];
        let total = self.burn_in + self.samples;
        let mut out = PolicyWalkChain {
            mean: vec![0.0; n],
            samples: Vec::new(),
            steps: total,
            accepted: 0,
            acceptance_rate: 0.0,
            boundary_rejections: 0,
            policy_iterations: 0,
            final_reward: Vec::new(),
            final_policy: Vec::new(),
            trace: Vec::new(),
        };
        let mut since_refresh = 0usize;
        let mut q_new = vec![0.0; mdp.n_rows()];
        let mut v_new = vec![0.0; n];

        for step in 0..total {
            if (step + 1) % PROGRESS_STEPS == 0 {
                let steps = PROGRESS_STEPS as u64;
                progress(done.fetch_add(steps, Ordering::Relaxed) + steps);
            }
            let j = rng.random_range(0..n);
            let up: bool = rng.random();
            let mut k_new = cur.k.clone();
            k_new[j] += if up { 1 } else { -1 };
            let from = (step < self.record_steps).then(|| reward_of(&cur.k));
            let boundary = k_new[j].abs() > kmax;
            let mut ran_pi = false;
            let mut log_ratio = f64::NEG_INFINITY;
            let mut accepted = false;
            let mut new_policy: Option<Vec<u32>> = None;
            if boundary {
                out.boundary_rejections += 1;
            } else {
                let d_prior = self.prior.log_density(k_new[j] as f64 * delta, self.r_max)
                    - self.prior.log_density(cur.k[j] as f64 * delta, self.r_max);
                if d_prior > f64::NEG_INFINITY {
                    let r_new = reward_of(&k_new);
                    // V^π(R̃) = V^π(R) ± δ c_j (or a direct evaluation on large models).
                    let sign = if up { delta } else { -delta };
                    if cache_columns {
                        if columns[j].is_none() {
                            if n <= DENSE_INVERSE_MAX_STATES {
                                for (c, col) in
                                    columns.iter_mut().zip(dense_columns(mdp, &cur.policy)?)
                                {
                                    *c = Some(col);
                                }
                            } else {
                                columns[j] = Some(policy_column(mdp, &cur.policy, j)?);
                            }
                        }
                        let c = columns[j].as_ref().expect("filled above");
                        for s in 0..n {
                            v_new[s] = cur.values[s] + sign * c[s];
                        }
                    } else {
                        let m = mdp.with_state_rewards(&r_new)?;
                        v_new = crate::plan::evaluate_policy(
                            &m,
                            &Policy::Deterministic(cur.policy.clone()),
                        )?
                        .values;
                    }
                    let mut still_optimal = true;
                    for (s, &rs) in r_new.iter().enumerate() {
                        let mut at_policy = 0.0;
                        let mut best = f64::NEG_INFINITY;
                        for (a, row) in mdp.rows_of(s).enumerate() {
                            let x = rs + g * mdp.expect(row, &v_new);
                            q_new[row] = x;
                            best = best.max(x);
                            if a == cur.policy[s] as usize {
                                at_policy = x;
                            }
                        }
                        if best > at_policy + threshold {
                            still_optimal = false;
                        }
                    }
                    if !still_optimal {
                        let m = mdp.with_state_rewards(&r_new)?;
                        let (sol, trace) = PolicyIteration {
                            initial_policy: Some(cur.policy.clone()),
                            ..pi_settings.clone()
                        }
                        .solve_traced(&m, &mut |_| std::ops::ControlFlow::Continue(()))?;
                        out.policy_iterations += 1;
                        ran_pi = true;
                        v_new.copy_from_slice(&sol.values);
                        q_new = q_from_v(&m, &sol.values);
                        new_policy = Some(trace.policies.last().expect("PI records π").clone());
                    }
                    if q_new.iter().any(|x| !x.is_finite()) {
                        return Err(Error::NonFinite {
                            context: format!("PolicyWalk Q* at step {step}"),
                        });
                    }
                    let lp_new =
                        log_prior(&k_new) + log_likelihood_from_q(mdp, &q_new, counts, alpha);
                    if lp_new.is_nan() {
                        return Err(Error::NonFinite {
                            context: format!("PolicyWalk log posterior at step {step}"),
                        });
                    }
                    log_ratio = lp_new - cur.log_post;
                    let u: f64 = rng.random();
                    if u.ln() < log_ratio {
                        accepted = true;
                        out.accepted += 1;
                        cur.k = k_new.clone();
                        std::mem::swap(&mut cur.values, &mut v_new);
                        std::mem::swap(&mut cur.q, &mut q_new);
                        cur.log_post = lp_new;
                        if let Some(p) = new_policy.take() {
                            if p != cur.policy && cache_columns {
                                columns.iter_mut().for_each(|c| *c = None);
                            }
                            cur.policy = p;
                            since_refresh = 0;
                        } else {
                            since_refresh += 1;
                            if since_refresh >= REFRESH_INTERVAL {
                                let m = mdp.with_state_rewards(&reward_of(&cur.k))?;
                                cur.values = crate::plan::evaluate_policy(
                                    &m,
                                    &Policy::Deterministic(cur.policy.clone()),
                                )?
                                .values;
                                cur.q = q_from_v(&m, &cur.values);
                                since_refresh = 0;
                            }
                        }
                    }
                }
            }
            if let Some(from) = from {
                out.trace.push(WalkStep {
                    from,
                    proposal: reward_of(&k_new),
                    log_ratio,
                    boundary,
                    ran_policy_iteration: ran_pi,
                    accepted,
                });
            }
            if step >= self.burn_in {
                for (m, &x) in out.mean.iter_mut().zip(&cur.k) {
                    *m += x as f64 * delta;
                }
                if (step - self.burn_in).is_multiple_of(self.thin) {
                    out.samples.push(reward_of(&cur.k));
                }
            }
        }
        for m in &mut out.mean {
            *m /= self.samples as f64;
        }
        out.acceptance_rate = out.accepted as f64 / total as f64;
        out.final_reward = reward_of(&cur.k);
        out.final_policy = cur.policy;
        Ok(out)
    }
}

super::fit_method::impl_irl_method!(PolicyWalk);

/// Every column of `(I − γP_π)⁻¹` by one dense LU, each checked by its true residual.
fn dense_columns(mdp: &Mdp, policy: &[u32]) -> Result<Vec<Vec<f64>>> {
    let p = Policy::Deterministic(policy.to_vec()).transition_matrix(mdp);
    let (n, g) = (mdp.n_states(), mdp.discount());
    let (rp, ci, pv) = (p.symbolic().row_ptr(), p.symbolic().col_idx(), p.val());
    let mut a = Mat::<f64>::identity(n, n);
    for i in 0..n {
        for k in rp[i] as usize..rp[i + 1] as usize {
            a[(i, ci[k] as usize)] -= g * pv[k];
        }
    }
    let x = a.partial_piv_lu().solve(Mat::<f64>::identity(n, n));
    let mut cols = Vec::with_capacity(n);
    for j in 0..n {
        let c: Vec<f64> = (0..n).map(|i| x[(i, j)]).collect();
        let scale = c.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            let mut r = c[i] - if i == j { 1.0 } else { 0.0 };
            for k in rp[i] as usize..rp[i + 1] as usize {
                r -= g * pv[k] * c[ci[k] as usize];
            }
            if r.is_nan() || r.abs() > 1e-10 * scale {
                return Err(Error::Solver {
                    method: "PolicyWalk",
                    reason: format!(
                        "the dense solve for (I − γP_π)⁻¹e_{j} left residual {r:e} in state {i}"
                    ),
                });
            }
        }
        cols.push(c);
    }
    Ok(cols)
}

/// `c = (I − γP_π)⁻¹ e_j`, the change of `V^π` per unit of `R(j)`.
fn policy_column(mdp: &Mdp, policy: &[u32], j: usize) -> Result<Vec<f64>> {
    let p = Policy::Deterministic(policy.to_vec()).transition_matrix(mdp);
    let mut e = vec![0.0; mdp.n_states()];
    e[j] = 1.0;
    let (c, rep) = solve_discounted(&p, mdp.discount(), &e, LinearSolver::Auto, 1e-13)?;
    if rep.residual > 1e-10 {
        return Err(Error::Solver {
            method: "PolicyWalk",
            reason: format!(
                "the solve for (I − γP_π)⁻¹e_{j} left residual {:e}",
                rep.residual
            ),
        });
    }
    Ok(c)
}
