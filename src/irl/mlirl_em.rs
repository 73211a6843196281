//! EM over `K` intentions for MLIRL (Babeş-Vroman et al. 2011, docs/theory.md §4), docs/theory.md §4.6,
//! `proofs/mlirl.md`.
//!
//! **Model.** Each trajectory `ξ_i` comes from one of `K` intentions; intention `k` has prior
//! `ρ_k` and reward weights `θ_k`, and scores a trajectory by its MLIRL log-likelihood
//! `ℓ_i(θ_k) = Σ_{v∈ξ_i} w_v log π_{θ_k}(a_v|s_v)` ([`super::mlirl`]). The objective is the
//! mixture log-likelihood `F(Θ, ρ) = Σ_i log Σ_k ρ_k exp ℓ_i(θ_k)`.
//!
//! **Iteration.**
//! - E-step: responsibilities `z_ik = ρ_k e^{ℓ_i(θ_k)} / Σ_j ρ_j e^{ℓ_i(θ_j)}`, in log space
//!   (max subtraction), and `F` is recorded.
//! - M-step: `ρ_k = (1/N) Σ_i z_ik` (exact maximiser of the ρ-part), and for each cluster the
//!   weighted MLIRL problem `max_θ Σ_i z_ik ℓ_i(θ)`, solved by L-BFGS **warm-started from the
//!   current `θ_k`**. The optimiser never accepts a step that decreases its objective, and the
//!   M-step keeps the old `θ_k` if the new one is not at least as good, so the expected
//!   complete-data log-likelihood does not decrease; by Jensen's inequality neither does `F`
//!   (`proofs/mlirl.md`). The recorded `F` is therefore non-decreasing up to rounding.
//! - Stop when `F` increases by at most `tolerance·(1 + |F|)` or after `max_iterations`.
//!
//! Initialisation: `θ_k` seeded uniform in `[−init_scale, init_scale]^k`, `ρ` uniform. `F` is not
//! concave; the answer depends on the start (use several seeds). Clusters are identified only
//! up to relabelling.
//!
//! **Cost.** Per EM iteration: `K` Boltzmann solves for the E-step plus `K` weighted MLIRL fits
//! (each: evaluations × the MLIRL evaluation cost of [`super::mlirl`]), plus O(N·K) for the
//! responsibilities.
//!
//! ```
//! use apprentice::irl::mlirl::{Horizon, Mlirl, Visit};
//! use apprentice::irl::mlirl_em::MlirlEm;
//! use apprentice::mdp::{FeatureMap, Mdp, Rewards};
//! // One state, two actions with one-hot row features; half the trajectories always take
//! // action 0, half action 1: two intentions explain them perfectly.
//! let mdp = Mdp::builder(1, 2).transition(0, 0, 0, 1.0).transition(0, 1, 0, 1.0)
//!     .rewards(Rewards::PerRow(vec![0.0, 0.0])).discount(0.9).build()?;
//! let phi = FeatureMap::rows(2, 2, vec![1.0, 0.0, 0.0, 1.0])?;
//! let traj = |a: usize| (0..5).map(|t| Visit::new(t, 0, a, 1.0)).collect::<Vec<_>>();
//! let data = vec![traj(0), traj(1), traj(0), traj(1)];
//! let mlirl = Mlirl::default().with_horizon(Horizon::Finite(5)).with_features(phi);
//! let em = MlirlEm::new(2).with_mlirl(mlirl).with_seed(3).with_restarts(3);
//! let out = em.fit(&mdp, &data)?;
//! let k0 = if out.responsibilities[0][0] > 0.5 { 0 } else { 1 };
//! assert!(out.responsibilities[2][k0] > 0.99 && out.responsibilities[1][k0] < 0.01);
//! assert!(out.log_likelihood.windows(2).all(|w| w[1] >= w[0] - 1e-9));
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::mlirl::{Mlirl, Visit};
use super::penalty::check_non_negative;
use super::{ExpertData, LearnedReward, Termination};
use crate::error::{Error, Result};
use crate::mdp::{Mdp, Policy};

/// Settings of EM over intentions: `MlirlEm::new(K).with_…` (`K` has no default).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MlirlEm {
    /// Number of intentions `K ≥ 1`.
    pub intentions: usize,
    /// The per-cluster MLIRL settings (β, horizon, optimiser; its `restarts` is not used: the
    /// M-step is one warm-started run).
    pub mlirl: Mlirl,
    /// EM iteration limit. Default 100.
    pub max_iterations: usize,
    /// Stop when `F` increases by at most `tolerance·(1 + |F|)`. Default 1e-10.
    pub tolerance: f64,
    /// Half-width of the box the initial `θ_k` are drawn from. Default 1.
    pub init_scale: f64,
    /// Seed of the initial `θ_k` (restart `r` uses `seed + r`). Default 0.
    pub seed: u64,
    /// Independent EM runs from different seeds (≥ 1); the run with the largest final `F` is
    /// kept. Default 1.
    pub restarts: usize,
}

/// The answer of [`MlirlEm::fit`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MlirlEmOutcome {
    /// The reward of the main intention ([`MlirlEmOutcome::main_intention`]).
    pub reward: LearnedReward,
    /// The Boltzmann policy of the main intention (first step, or stationary when discounted).
    pub policy: Policy,
    /// [`Termination::Converged`] when the tolerance was met, else
    /// [`Termination::MaxIterations`].
    pub termination: Termination,
    /// EM iterations (M-steps) done.
    pub iterations: usize,
    /// The intention with the largest prior (the first of equal ones).
    pub main_intention: usize,
    /// `θ_k·φ` per intention, as rewards ([`Mlirl::learned_reward`]).
    pub intention_rewards: Vec<LearnedReward>,
    /// `ρ_k`.
    pub priors: Vec<f64>,
    /// `z_ik` at the final parameters (trajectory × intention).
    pub responsibilities: Vec<Vec<f64>>,
    /// `F` at the start of every EM iteration and at the end (length iterations + 1).
    pub log_likelihood: Vec<f64>,
    /// Largest final gradient norm of the last M-step's cluster fits.
    pub gradient_norm: f64,
    /// Final `F` of every restart, in order (this outcome is the best of them).
    pub restart_log_likelihoods: Vec<f64>,
    /// Index of this outcome's restart.
    pub best_restart: usize,
}

impl MlirlEm {
    /// `K` intentions with default settings.
    pub fn new(intentions: usize) -> Self {
        MlirlEm {
            intentions,
            mlirl: Mlirl::default(),
            max_iterations: 100,
            tolerance: 1e-10,
            init_scale: 1.0,
            seed: 0,
            restarts: 1,
        }
    }
    /// Sets the number of restarts.
    pub fn with_restarts(mut self, restarts: usize) -> Self {
        self.restarts = restarts;
        self
    }
    /// Sets the per-cluster MLIRL settings.
    pub fn with_mlirl(mut self, mlirl: Mlirl) -> Self {
        self.mlirl = mlirl;
        self
    }
    /// Sets the seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Sets the iteration limit.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Sets the tolerance on the increase of `F`.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }
    /// Sets the half-width of the box the initial `θ_k` are drawn from.
    pub fn with_init_scale(mut self, scale: f64) -> Self {
        self.init_scale = scale;
        self
    }

    /// The kebab-case name of the method (`"mlirl-em"`).
    pub const NAME: &'static str = "mlirl-em";

    /// Checks every setting (a typed error naming the field), the per-cluster MLIRL settings
    /// included.
    pub fn check(&self) -> Result<()> {
        self.mlirl.check()?;
        if self.intentions == 0 {
            return Err(Error::setting("intentions", "must be at least 1"));
        }
        if self.restarts == 0 {
            return Err(Error::setting("restarts", "must be at least 1"));
        }
        if self.max_iterations == 0 {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
        check_non_negative("tolerance", self.tolerance)?;
        check_non_negative("init_scale", self.init_scale)?;
        Ok(())
    }

    /// Runs EM on the expert's trajectories (each trajectory is one draw of an intention),
    /// `restarts` times; returns the run with the largest final `F`. The expert:
    /// demonstrations (one trajectory each, every pair weight 1), weighted visits (one list per
    /// trajectory) or a deterministic policy (one single-visit trajectory per state); other
    /// forms are refused ([`ExpertData::visits`]).
    ///
    /// Memory: the final objective of every restart is kept (8 bytes each); a number of
    /// restarts beyond the memory budget is refused before the first.
    pub fn fit<'e>(&self, mdp: &Mdp, expert: impl Into<ExpertData<'e>>) -> Result<MlirlEmOutcome> {
        self.check()?;
        let trajectories = expert.into().visits(mdp, Self::NAME)?;
        let trajectories: &[Vec<Visit>] = &trajectories;
        crate::budget::check_budget(
            &format!(
                "MLIRL EM --restarts {} (8 bytes of final objective per restart)",
                self.restarts
            ),
            crate::budget::product(&[self.restarts, 8]),
        )?;
        let mut best: Option<(usize, EmRun)> = None;
        let mut finals = Vec::new();
        for r in 0..self.restarts {
            let out = self.fit_once(mdp, trajectories, self.seed.wrapping_add(r as u64))?;
            let f = *out.log_likelihood.last().expect("F is recorded");
            finals.push(f);
            if best
                .as_ref()
                .is_none_or(|(_, b)| f > *b.log_likelihood.last().expect("recorded"))
            {
                best = Some((r, out));
            }
        }
        let (best_restart, run) = best.expect("at least one restart");
        let main_intention = (0..self.intentions)
            .max_by(|&x, &y| run.priors[x].total_cmp(&run.priors[y]).then(y.cmp(&x)))
            .expect("K ≥ 1");
        let intention_rewards = run
            .thetas
            .iter()
            .map(|t| self.mlirl.learned_reward(mdp, t))
            .collect::<Result<Vec<_>>>()?;
        let all: Vec<Visit> = trajectories.iter().flatten().copied().collect();
        let policy = self
            .mlirl
            .problem(mdp, &all)?
            .model(&run.thetas[main_intention])?
            .first_policy(mdp)?;
        Ok(MlirlEmOutcome {
            reward: intention_rewards[main_intention].clone(),
            policy,
            termination: if run.converged {
                Termination::Converged
            } else {
                Termination::MaxIterations
            },
            iterations: run.iterations,
            main_intention,
            intention_rewards,
            priors: run.priors,
            responsibilities: run.responsibilities,
            log_likelihood: run.log_likelihood,
            gradient_norm: run.gradient_norm,
            restart_log_likelihoods: finals,
            best_restart,
        })
    }

    fn fit_once(&self, mdp: &Mdp, trajectories: &[Vec<Visit>], seed: u64) -> Result<EmRun> {
        if trajectories.is_empty() {
            return Err(Error::setting("trajectories", "need at least one"));
        }
        let all: Vec<Visit> = trajectories.iter().flatten().copied().collect();
        let problem = self.mlirl.problem(mdp, &all)?;
        let k_dim = problem.features().1;
        let (kk, n_traj) = (self.intentions, trajectories.len());
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut thetas: Vec<Vec<f64>> = (0..kk)
            .map(|_| {
                (0..k_dim)
                    .map(|_| self.init_scale * (2.0 * rng.random::<f64>() - 1.0))
                    .collect()
            })
            .collect();
        let mut priors = vec![1.0 / kk as f64; kk];
        let mut history = Vec::new();
        let mut resp = vec![vec![0.0; kk]; n_traj];
        let mut converged = false;
        let mut iterations = 0;
        let mut gradient_norm = 0.0f64;

        // E-step: per-trajectory log-likelihoods, responsibilities and F.
        let e_step = |thetas: &[Vec<f64>], priors: &[f64], resp: &mut [Vec<f64>]| -> Result<f64> {
            let mut ell = vec![vec![0.0; kk]; n_traj];
            for (k, th) in thetas.iter().enumerate() {
                let model = problem.model(th)?;
                for (i, tr) in trajectories.iter().enumerate() {
                    ell[i][k] = problem.log_likelihood(&model, tr);
                }
            }
            let mut f = 0.0;
            for i in 0..n_traj {
                let logs: Vec<f64> = (0..kk).map(|k| priors[k].ln() + ell[i][k]).collect();
                let m = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if !m.is_finite() {
                    return Err(Error::NonFinite {
                        context: format!("EM log-likelihood of trajectory {i}"),
                    });
                }
                let z: f64 = logs.iter().map(|x| (x - m).exp()).sum();
                let lz = m + z.ln();
                for k in 0..kk {
                    resp[i][k] = (logs[k] - lz).exp();
                }
                f += lz;
            }
            Ok(f)
        };

        let mut f = e_step(&thetas, &priors, &mut resp)?;
        history.push(f);
        while iterations < self.max_iterations {
            // M-step.
            for (k, p) in priors.iter_mut().enumerate() {
                *p = resp.iter().map(|z| z[k]).sum::<f64>() / n_traj as f64;
            }
            gradient_norm = 0.0;
            for k in 0..kk {
                let weighted: Vec<Visit> = trajectories
                    .iter()
                    .zip(&resp)
                    .flat_map(|(tr, z)| {
                        tr.iter().map(move |v| Visit {
                            weight: v.weight * z[k],
                            ..*v
                        })
                    })
                    .collect();
                if priors[k] == 0.0 {
                    continue;
                }
                let old = problem.value_and_gradient(&thetas[k], &weighted)?.0;
                let max = self.mlirl.optimiser.maximise(
                    |x, grad| {
                        let (v, g) = problem.value_and_gradient(x, &weighted)?;
                        grad.copy_from_slice(&g);
                        Ok(v)
                    },
                    thetas[k].clone(),
                )?;
                if max.value >= old {
                    thetas[k] = max.x;
                    gradient_norm = gradient_norm.max(max.gradient_norm);
                }
            }
            iterations += 1;
            let f_new = e_step(&thetas, &priors, &mut resp)?;
            history.push(f_new);
            let gain = f_new - f;
            f = f_new;
            if gain <= self.tolerance * (1.0 + f.abs()) {
                converged = true;
                break;
            }
        }
        Ok(EmRun {
            thetas,
            priors,
            responsibilities: resp,
            log_likelihood: history,
            iterations,
            converged,
            gradient_norm,
        })
    }
}

impl MlirlEmOutcome {
    /// `θ_k` of intention `k` (as [`MlirlOutcome::theta`](super::mlirl::MlirlOutcome::theta)).
    pub fn theta(&self, k: usize) -> &[f64] {
        super::reward_model::theta_of(&self.intention_rewards[k])
    }
}

/// One EM run's parameters and history (before the best run is made an outcome).
struct EmRun {
    thetas: Vec<Vec<f64>>,
    priors: Vec<f64>,
    responsibilities: Vec<Vec<f64>>,
    log_likelihood: Vec<f64>,
    iterations: usize,
    converged: bool,
    gradient_norm: f64,
}

super::fit_method::impl_irl_method!(MlirlEm);
