//! Maximum-likelihood IRL (MLIRL; Babeş-Vroman, Marivate, Subramanian & Littman, ICML 2011),
//! docs/theory.md §4.6, `proofs/mlirl.md`.
//!
//! **Model.** A linear reward `R_θ(s,a) = θ·φ(s,a)`: state-action features given in
//! [`Mlirl::features`], or else the model's state features lifted to every action of the state,
//! or else one-hot state features. The Boltzmann
//! policy `π_θ(a|s) = e^{βQ_θ(s,a)}/Σ_b e^{βQ_θ(s,b)}` where `Q_θ` uses the Boltzmann-mean
//! backup `⊗_a Q(s,a) = Σ_a π(a|s)Q(s,a)`:
//! - **finite horizon** (the default, [`Horizon::Auto`] / [`Horizon::Finite`]): `V_T = 0`,
//!   `Q_t = R_θ + γPV_{t+1}`, `V_t = ⊗Q_t` for `t = T−1, …, 0` — an exact backward pass; the
//!   policy is non-stationary and a demonstration's `t`-th pair is scored by `π_t`;
//! - **discounted** ([`Horizon::Discounted`]): the fixed point `Q = R_θ + γP⊗Q`, by iteration.
//!   The Boltzmann mean is **not** a sup-norm non-expansion (Asadi & Littman 2017), so the
//!   iteration need not converge and the fixed point need not be unique. The iteration stops
//!   when `‖Q_{k+1} − Q_k‖∞ ≤ fixed_point_tolerance·max(1, ‖Q_k‖∞)`; if that has not happened
//!   after `max_sweeps` sweeps, or any value is non-finite, the result is an
//!   [`Error::Solver`] — never a silent answer.
//!
//! **Likelihood.** `L(θ) = Σ_v w_v log π_θ(a_v|s_v)` over weighted visits `v` ([`Visit`]).
//! **Gradient** (docs/theory.md §4.6 (D)): `∇ log π(a|s) = β[∇Q(s,a) − Σ_b π(b|s)∇Q(s,b)]`, and `∇Q`
//! solves the linear fixed point
//! `∇Q(s,a) = φ(s,a) + γΣ_{s'}P(s'|s,a)Σ_{a'}π(a'|s')[1 + β(Q(s',a') − ⊗Q(s'))]∇Q(s',a')`.
//! It is computed in adjoint (reverse) form, one pass for all `k` features: with
//! `D(s,a) = ∂L/∂Q(s,a)` held fixed `= β(W(s,a) − W(s)π(a|s))` (`W` the visit weights),
//! `G = D + Jᵀ G` where `J` is the Jacobian of `Q ↦ γP⊗Q`, and `∇L = Σ_{(s,a)} G(s,a)φ(s,a)`.
//! Finite horizon: a forward recursion `G_t = D_t + (∂⊗Q_t)ᵀ γPᵀ G_{t−1}` (exact). Discounted:
//! `G(s,a) = D(s,a) + b(s,a)u(s)` with `b = π[1 + β(Q − ⊗Q)]` and `u` the solution of the
//! `n × n` system `(I − γMᵀ)u = γPᵀD`, `M(s,s') = Σ_{a} b(s,a)P(s'|s,a)`; its true residual is
//! checked and a large one is an error (`I − γM` may be singular when the Boltzmann mean
//! expands).
//!
//! **Optimisation.** L-BFGS ([`crate::optim::Lbfgs`], monotone: accepted steps never decrease
//! `L`) from `restarts` starting points — `θ = 0` (or the given start) and seeded uniform draws
//! from `[−init_scale, init_scale]^k` — because `L` is not concave. The best run is kept and
//! every run is reported.
//!
//! **Cost.** One evaluation of `(L, ∇L)`: finite horizon O(T·(nnz(P) + m·k)); discounted
//! O(sweeps·nnz(P) + m·k) plus one sparse solve with the `n × n` matrix `M` (nnz ≤ nnz(P)).
//! L-BFGS needs usually one evaluation per iteration.
//!
//! ```
//! use apprentice::irl::mlirl::{Horizon, Mlirl, Visit};
//! use apprentice::mdp::{FeatureMap, Mdp, Rewards};
//! // One state, two self-loop actions with features (1) and (0): with horizon 1 the
//! // likelihood of 3× action 0 and 1× action 1 is maximised where π(0) = σ(βθ) = 3/4.
//! let mdp = Mdp::builder(1, 2).transition(0, 0, 0, 1.0).transition(0, 1, 0, 1.0)
//!     .rewards(Rewards::PerRow(vec![0.0, 0.0])).discount(0.9).build()?;
//! let visits = vec![vec![Visit::new(0, 0, 0, 3.0), Visit::new(0, 0, 1, 1.0)]];
//! let fit = Mlirl::default().with_horizon(Horizon::Finite(1)).with_restarts(1)
//!     .with_features(FeatureMap::rows(2, 1, vec![1.0, 0.0])?)
//!     .fit(&mdp, &visits)?;
//! let theta = fit.reward.weights().unwrap();
//! assert!((theta[0] - 3.0f64.ln()).abs() < 1e-5); // β = 1: θ = ln 3
//! # Ok::<(), apprentice::Error>(())
//! ```

use faer::sparse::{SparseRowMat, SymbolicSparseRowMat};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::penalty::{check_l2, check_non_negative, check_positive, penalise};
use super::{ExpertData, LearnedReward, Termination};
use crate::error::{Error, Result};
use crate::mdp::features::FeatureDomain;
use crate::mdp::{FeatureMap, Mdp, NonStationaryPolicy, Policy};
use crate::numeric::dot;
use crate::optim::{Lbfgs, Maximum};
use crate::plan::linear::{solve_discounted, transpose, LinearSolver};

pub use super::expert_data::{trajectory_visits, Visit};

/// Which Boltzmann model is fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Horizon {
    /// Finite horizon: the model's horizon if it has one, otherwise the longest demonstration
    /// (`1 + max time` of the visits).
    #[default]
    Auto,
    /// Finite horizon `T ≥ 1` (every visit needs `time < T`).
    Finite(usize),
    /// The discounted fixed point (module docs; needs a discount below 1).
    Discounted,
}

/// The Boltzmann-mean model at one `θ`: `Q`, log-policy and values, per step (finite horizon:
/// `steps = T`, index `t·m + row`) or stationary (`steps = 1`).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BoltzmannModel {
    /// Number of stored steps (`T`, or 1 for the discounted model).
    pub steps: usize,
    /// Whether this is the discounted (stationary) model.
    pub discounted: bool,
    /// `Q_t(row)`.
    pub q: Vec<f64>,
    /// `log π_t(row)`.
    pub log_policy: Vec<f64>,
    /// `V_t(s) = ⊗Q_t(s)`, `steps × n`.
    pub values: Vec<f64>,
    /// Sweeps of the discounted fixed-point iteration (0 in finite horizon).
    pub sweeps: usize,
    /// Final `‖Q_{k+1} − Q_k‖∞` of the discounted iteration (0 in finite horizon).
    pub residual: f64,
}

impl BoltzmannModel {
    /// `π_t(a|s)` for a visit at step `t` (stationary models ignore `t`).
    pub fn log_prob(&self, mdp: &Mdp, t: usize, s: usize, a: usize) -> f64 {
        let t = if self.discounted { 0 } else { t };
        self.log_policy[t * mdp.n_rows() + mdp.row(s, a)]
    }

    /// The policy as a non-stationary policy (finite horizon) or a repeated stationary one.
    pub fn policy(&self, mdp: &Mdp) -> Result<NonStationaryPolicy> {
        let m = mdp.n_rows();
        let steps = (0..self.steps)
            .map(|t| {
                Policy::stochastic(
                    mdp,
                    self.log_policy[t * m..(t + 1) * m]
                        .iter()
                        .map(|x| x.exp())
                        .collect(),
                )
            })
            .collect::<std::result::Result<Vec<_>, _>>()?;
        if self.discounted {
            Ok(NonStationaryPolicy::repeat(steps[0].clone(), 1))
        } else {
            let p = NonStationaryPolicy { steps };
            Ok(p)
        }
    }

    /// The first step's (or the stationary) policy.
    pub fn first_policy(&self, mdp: &Mdp) -> Result<Policy> {
        let m = mdp.n_rows();
        Ok(Policy::stochastic(
            mdp,
            self.log_policy[..m].iter().map(|x| x.exp()).collect(),
        )?)
    }
}

/// Settings of MLIRL (see the module docs): `Mlirl::default().with_…`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Mlirl {
    /// Boltzmann inverse temperature `β > 0`. Default 1.
    pub beta: f64,
    /// Finite horizon (default, [`Horizon::Auto`]) or discounted.
    pub horizon: Horizon,
    /// Discounted model: relative stopping threshold of the fixed-point iteration. Default 1e-12.
    pub fixed_point_tolerance: f64,
    /// Discounted model: sweep limit, beyond which the iteration is reported as not converged.
    /// Default 100 000.
    pub max_sweeps: usize,
    /// Number of starting points (≥ 1). Default 4.
    pub restarts: usize,
    /// Half-width of the box the random starting points are drawn from. Default 1.
    pub init_scale: f64,
    /// Seed of the random starting points. Default 0.
    pub seed: u64,
    /// First starting point (default `θ = 0`).
    pub initial: Option<Vec<f64>>,
    /// The optimiser (its `max_iterations` bounds each run: [`Mlirl::with_max_iterations`]).
    pub optimiser: Lbfgs,
    /// Features to use instead of the model's (over rows or states). Default `None`.
    pub features: Option<FeatureMap>,
    /// L2 penalty `λ ≥ 0` of [`fit`](Mlirl::fit): it maximises `L(θ) − (λ/2)‖θ‖²`. Default 0.
    /// With deterministic demonstrations `L` has no finite maximiser (θ grows until the
    /// gradient tolerance stops it); a small `λ` makes the maximiser unique and finite.
    pub l2: f64,
}

impl Default for Mlirl {
    fn default() -> Self {
        Mlirl {
            beta: 1.0,
            horizon: Horizon::Auto,
            fixed_point_tolerance: 1e-12,
            max_sweeps: 100_000,
            restarts: 4,
            init_scale: 1.0,
            seed: 0,
            initial: None,
            optimiser: Lbfgs::default().with_gradient_tolerance(1e-8),
            features: None,
            l2: 0.0,
        }
    }
}

/// One optimiser run from one starting point.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MlirlRun {
    /// The starting point.
    pub start: Vec<f64>,
    /// The optimiser's answer (`x` = θ, `value` = the penalised objective
    /// `L(θ) − (λ/2)‖θ‖²`, which is `L(θ)` when `λ = 0`).
    pub maximum: Maximum,
    /// `L(θ)` itself (unpenalised) at the run's final θ.
    pub log_likelihood: f64,
}

/// The answer of [`Mlirl::fit`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MlirlOutcome {
    /// The best run's reward `θ·φ`: linear in the features used (the given ones, or the
    /// model's), or — with one-hot state features — a state reward `r(s) = θ_s`
    /// ([`Mlirl::learned_reward`]).
    pub reward: LearnedReward,
    /// The Boltzmann policy of the best `θ`: the first step's (finite horizon) or the
    /// stationary one (discounted).
    pub policy: Policy,
    /// Why the best run stopped (its optimiser's termination).
    pub termination: Termination,
    /// The best run's optimiser iterations.
    pub iterations: usize,
    /// `L(θ)` (unpenalised).
    pub log_likelihood: f64,
    /// `L(θ) − (λ/2)‖θ‖²`, the objective the runs maximised (equal to `log_likelihood` when
    /// `λ = 0`); the best run is the one with the largest.
    pub penalised_objective: f64,
    /// `‖∇(L − (λ/2)‖θ‖²)‖₂`, the norm the optimiser stopped on (`‖∇L‖₂` when `λ = 0`).
    pub gradient_norm: f64,
    /// Index of the best run in `runs`.
    pub best_run: usize,
    /// Every run, in order.
    pub runs: Vec<MlirlRun>,
    /// The horizon used (`None`: discounted).
    pub horizon: Option<usize>,
}

impl MlirlOutcome {
    /// The best `θ` (the weights of the linear reward; with one-hot state features, the state
    /// values), as [`MlirlProblem::model`] takes it.
    pub fn theta(&self) -> &[f64] {
        super::reward_model::theta_of(&self.reward)
    }
}

/// A fitted problem: the model, the lifted features and the resolved horizon.
#[derive(Debug, Clone)]
pub struct MlirlProblem<'a> {
    mdp: &'a Mdp,
    /// Row features, `m × k` row-major.
    phi: Vec<f64>,
    k: usize,
    beta: f64,
    /// `None` for the discounted model.
    horizon: Option<usize>,
    fixed_point_tolerance: f64,
    max_sweeps: usize,
}

/// Row features: `features` (or else the model's feature map) lifted to rows, or one-hot
/// states. Errors if the map's length does not fit the model.
pub fn row_features(mdp: &Mdp, features: Option<&FeatureMap>) -> Result<(Vec<f64>, usize)> {
    let f = features.or(mdp.features());
    if let Some(f) = f {
        let expected = match f.domain() {
            FeatureDomain::Rows => mdp.n_rows(),
            FeatureDomain::States => mdp.n_states(),
        };
        if f.len() != expected {
            return Err(Error::Shape {
                what: "features",
                expected,
                found: f.len(),
            });
        }
    }
    Ok(match f {
        Some(f) => {
            let k = f.dim();
            match f.domain() {
                FeatureDomain::Rows => (f.data().to_vec(), k),
                FeatureDomain::States => {
                    let mut out = Vec::with_capacity(mdp.n_rows() * k);
                    for s in 0..mdp.n_states() {
                        for _ in mdp.rows_of(s) {
                            out.extend_from_slice(f.row(s));
                        }
                    }
                    (out, k)
                }
            }
        }
        None => {
            let n = mdp.n_states();
            let mut out = vec![0.0; mdp.n_rows() * n];
            for row in 0..mdp.n_rows() {
                out[row * n + mdp.state_of_row(row)] = 1.0;
            }
            (out, n)
        }
    })
}

/// Checks visits against the model (and the horizon); returns `1 + max time`.
fn check_visits(mdp: &Mdp, visits: &[Visit], horizon: Option<usize>) -> Result<usize> {
    let mut t_max = 0;
    for (i, v) in visits.iter().enumerate() {
        if v.state >= mdp.n_states() || v.action >= mdp.n_actions(v.state) {
            return Err(Error::setting(
                "visits",
                format!(
                    "visit {i}: state {}, action {} does not exist in the model",
                    v.state, v.action
                ),
            ));
        }
        if !(v.weight.is_finite() && v.weight >= 0.0) {
            return Err(Error::setting(
                "visits",
                format!(
                    "visit {i}: weight {} is not a finite non-negative number",
                    v.weight
                ),
            ));
        }
        if let Some(h) = horizon {
            if v.time >= h {
                return Err(Error::setting(
                    "visits",
                    format!("visit {i}: step {} is beyond the horizon {h}", v.time),
                ));
            }
        }
        t_max = t_max.max(v.time + 1);
    }
    Ok(t_max)
}

fn lse(beta: f64, q: &[f64]) -> f64 {
    let m = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    m + q.iter().map(|x| (beta * (x - m)).exp()).sum::<f64>().ln() / beta
}

/// The Boltzmann policy of one state: writes `log π` and returns `⊗Q`.
fn boltzmann_state(beta: f64, q: &[f64], log_pi: &mut [f64]) -> f64 {
    let z = lse(beta, q);
    let mut v = 0.0;
    for (lp, &x) in log_pi.iter_mut().zip(q) {
        *lp = beta * (x - z);
        v += lp.exp() * x;
    }
    v
}

impl<'a> MlirlProblem<'a> {
    /// The lifted features of this problem (`m × k`, row-major) and `k`.
    pub fn features(&self) -> (&[f64], usize) {
        (&self.phi, self.k)
    }

    /// The horizon (`None`: discounted).
    pub fn horizon(&self) -> Option<usize> {
        self.horizon
    }

    /// `R_θ(row) = θ·φ(row)`.
    pub fn rewards(&self, theta: &[f64]) -> Vec<f64> {
        self.phi
            .chunks_exact(self.k)
            .map(|f| f.iter().zip(theta).map(|(a, b)| a * b).sum())
            .collect()
    }

    /// The Boltzmann-mean model at `θ` (errors if the discounted iteration does not converge).
    pub fn model(&self, theta: &[f64]) -> Result<BoltzmannModel> {
        if theta.len() != self.k {
            return Err(Error::Shape {
                what: "theta",
                expected: self.k,
                found: theta.len(),
            });
        }
        crate::error::ensure_finite(theta, "MLIRL θ")?;
        let mdp = self.mdp;
        let (n, m, g, beta) = (mdp.n_states(), mdp.n_rows(), mdp.discount(), self.beta);
        let r = self.rewards(theta);
        match self.horizon {
            Some(t_len) => {
                let mut q = vec![0.0; t_len * m];
                let mut lp = vec![0.0; t_len * m];
                let mut values = vec![0.0; t_len * n];
                let mut next = vec![0.0; n];
                for t in (0..t_len).rev() {
                    let (qt, lpt) = (&mut q[t * m..(t + 1) * m], &mut lp[t * m..(t + 1) * m]);
                    for row in 0..m {
                        qt[row] = r[row] + g * mdp.expect(row, &next);
                    }
                    for s in 0..n {
                        let rows = mdp.rows_of(s);
                        values[t * n + s] =
                            boltzmann_state(beta, &qt[rows.clone()], &mut lpt[rows]);
                    }
                    next.copy_from_slice(&values[t * n..(t + 1) * n]);
                }
                if q.iter().chain(&lp).any(|x| !x.is_finite()) {
                    return Err(Error::NonFinite {
                        context: "MLIRL finite-horizon Boltzmann backup".into(),
                    });
                }
                Ok(BoltzmannModel {
                    steps: t_len,
                    discounted: false,
                    q,
                    log_policy: lp,
                    values,
                    sweeps: 0,
                    residual: 0.0,
                })
            }
            None => {
                let mut q = vec![0.0; m];
                let mut lp = vec![0.0; m];
                let mut v = vec![0.0; n];
                let mut sweeps = 0;
                loop {
                    for (s, vs) in v.iter_mut().enumerate() {
                        let rows = mdp.rows_of(s);
                        *vs = boltzmann_state(beta, &q[rows.clone()], &mut lp[rows]);
                    }
                    let mut diff = 0.0f64;
                    let mut scale = 0.0f64;
                    for row in 0..m {
                        let x = r[row] + g * mdp.expect(row, &v);
                        diff = diff.max((x - q[row]).abs());
                        scale = scale.max(q[row].abs());
                        q[row] = x;
                    }
                    sweeps += 1;
                    if !diff.is_finite() {
                        return Err(Error::NonFinite {
                            context: format!(
                                "MLIRL discounted Boltzmann iteration, sweep {sweeps}"
                            ),
                        });
                    }
                    if diff <= self.fixed_point_tolerance * scale.max(1.0) {
                        for (s, vs) in v.iter_mut().enumerate() {
                            let rows = mdp.rows_of(s);
                            *vs = boltzmann_state(beta, &q[rows.clone()], &mut lp[rows]);
                        }
                        return Ok(BoltzmannModel {
                            steps: 1,
                            discounted: true,
                            q,
                            log_policy: lp,
                            values: v,
                            sweeps,
                            residual: diff,
                        });
                    }
                    if sweeps >= self.max_sweeps {
                        return Err(Error::Solver {
                            method: "MLIRL",
                            reason: format!(
                                "the discounted Boltzmann-mean iteration did not converge in {sweeps} sweeps (last change {diff:e}); the Boltzmann mean is not a non-expansion — lower β or the reward scale, or use a finite horizon"
                            ),
                        });
                    }
                }
            }
        }
    }

    /// Dense visit weights `W_t(row)` (`steps × m`).
    fn weights(&self, visits: &[Visit], steps: usize) -> Vec<f64> {
        let m = self.mdp.n_rows();
        let mut w = vec![0.0; steps * m];
        for v in visits {
            let t = if self.horizon.is_some() { v.time } else { 0 };
            w[t * m + self.mdp.row(v.state, v.action)] += v.weight;
        }
        w
    }

    /// `L = Σ_v w_v log π(a_v|s_v)` under `model`.
    pub fn log_likelihood(&self, model: &BoltzmannModel, visits: &[Visit]) -> f64 {
        visits
            .iter()
            .filter(|v| v.weight != 0.0)
            .map(|v| v.weight * model.log_prob(self.mdp, v.time, v.state, v.action))
            .sum()
    }

    /// `(L(θ), ∇L(θ))` (module docs: the adjoint of the linear fixed point).
    pub fn value_and_gradient(&self, theta: &[f64], visits: &[Visit]) -> Result<(f64, Vec<f64>)> {
        let model = self.model(theta)?;
        let ll = self.log_likelihood(&model, visits);
        let grad = self.gradient(&model, visits)?;
        if !ll.is_finite() {
            return Err(Error::NonFinite {
                context: "MLIRL log-likelihood".into(),
            });
        }
        Ok((ll, grad))
    }

    /// `∇L` at the model's `θ`.
    pub fn gradient(&self, model: &BoltzmannModel, visits: &[Visit]) -> Result<Vec<f64>> {
        let mdp = self.mdp;
        let (n, m, g, beta) = (mdp.n_states(), mdp.n_rows(), mdp.discount(), self.beta);
        let w = self.weights(visits, model.steps);
        // D_t(row) = β(W_t(row) − W_t(s)π_t(row)).
        let direct = |t: usize, out: &mut [f64]| {
            for s in 0..n {
                let rows = mdp.rows_of(s);
                let ws: f64 = w[t * m + rows.start..t * m + rows.end].iter().sum();
                for row in rows {
                    out[row] = beta * (w[t * m + row] - ws * model.log_policy[t * m + row].exp());
                }
            }
        };
        // b_t(row) = π_t(row)[1 + β(Q_t(row) − V_t(s))], the derivative of ⊗.
        let bmean = |t: usize, row: usize, s: usize| {
            let i = t * m + row;
            model.log_policy[i].exp() * (1.0 + beta * (model.q[i] - model.values[t * n + s]))
        };
        let mut total = vec![0.0; m]; // Σ_t G_t(row)
        let mut gt = vec![0.0; m];
        if !model.discounted {
            let mut u = vec![0.0; n];
            for t in 0..model.steps {
                direct(t, &mut gt);
                if t > 0 {
                    for (s, &us) in u.iter().enumerate() {
                        for row in mdp.rows_of(s) {
                            gt[row] += us * bmean(t, row, s);
                        }
                    }
                }
                for (a, b) in total.iter_mut().zip(&gt) {
                    *a += b;
                }
                // u_{t+1}(s') = γ Σ_row G_t(row) P(s'|row).
                u.iter_mut().for_each(|x| *x = 0.0);
                for (row, &x) in gt.iter().enumerate() {
                    if x != 0.0 {
                        let (idx, p) = mdp.successors(row);
                        for (&j, &pj) in idx.iter().zip(p) {
                            u[j as usize] += g * pj * x;
                        }
                    }
                }
            }
        } else {
            direct(0, &mut gt);
            let mut rhs = vec![0.0; n];
            for (row, &x) in gt.iter().enumerate() {
                let (idx, p) = mdp.successors(row);
                for (&j, &pj) in idx.iter().zip(p) {
                    rhs[j as usize] += g * pj * x;
                }
            }
            let mmat = boltzmann_transition(mdp, |row, s| bmean(0, row, s))?;
            let mt = transpose(&mmat);
            let target = 1e-12 * rhs.iter().fold(1.0f64, |a, x| a.max(x.abs()));
            let (u, rep) = solve_discounted(&mt, g, &rhs, LinearSolver::Auto, target)?;
            let allowed = 1e-8 * rhs.iter().fold(1.0f64, |a, x| a.max(x.abs()));
            if rep.residual.is_nan() || rep.residual > allowed {
                return Err(Error::Solver {
                    method: "MLIRL",
                    reason: format!(
                        "the gradient's linear system (I − γMᵀ)u = γPᵀD left residual {:e}; the Boltzmann-mean Jacobian may be singular here",
                        rep.residual
                    ),
                });
            }
            for (s, &us) in u.iter().enumerate() {
                for row in mdp.rows_of(s) {
                    gt[row] += us * bmean(0, row, s);
                }
            }
            total.copy_from_slice(&gt);
        }
        let mut grad = vec![0.0; self.k];
        for (row, &x) in total.iter().enumerate() {
            if x != 0.0 {
                for (gi, f) in grad
                    .iter_mut()
                    .zip(&self.phi[row * self.k..(row + 1) * self.k])
                {
                    *gi += x * f;
                }
            }
        }
        crate::error::ensure_finite(&grad, "MLIRL gradient")?;
        Ok(grad)
    }
}

/// `M(s, s') = Σ_{row ∈ rows(s)} b(row, s)·P(s'|row)` as a sparse `n × n` matrix (row sums 1,
/// entries possibly negative).
fn boltzmann_transition(
    mdp: &Mdp,
    b: impl Fn(usize, usize) -> f64,
) -> Result<SparseRowMat<u32, f64>> {
    let n = mdp.n_states();
    let mut row_ptr = Vec::with_capacity(n + 1);
    row_ptr.push(0u32);
    let mut cols: Vec<u32> = Vec::new();
    let mut vals: Vec<f64> = Vec::new();
    let mut pairs: Vec<(u32, f64)> = Vec::new();
    for s in 0..n {
        pairs.clear();
        for row in mdp.rows_of(s) {
            let c = b(row, s);
            let (idx, p) = mdp.successors(row);
            pairs.extend(idx.iter().zip(p).map(|(&j, &pj)| (j, c * pj)));
        }
        pairs.sort_by_key(|x| x.0);
        let start = cols.len();
        for &(j, x) in &pairs {
            if cols.len() > start && *cols.last().expect("non-empty") == j {
                *vals.last_mut().expect("non-empty") += x;
            } else {
                cols.push(j);
                vals.push(x);
            }
        }
        row_ptr.push(cols.len() as u32);
    }
    let sym = SymbolicSparseRowMat::new_checked(n, n, row_ptr, None, cols);
    Ok(SparseRowMat::new(sym, vals))
}

impl Mlirl {
    /// The kebab-case name of the method (`"mlirl"`).
    pub const NAME: &'static str = "mlirl";

    /// Sets `β`.
    pub fn with_beta(mut self, beta: f64) -> Self {
        self.beta = beta;
        self
    }
    /// Sets the horizon mode.
    pub fn with_horizon(mut self, horizon: Horizon) -> Self {
        self.horizon = horizon;
        self
    }
    /// Sets the number of starting points.
    pub fn with_restarts(mut self, restarts: usize) -> Self {
        self.restarts = restarts;
        self
    }
    /// Sets the seed of the random starting points.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Sets the first starting point.
    pub fn with_initial(mut self, theta: Vec<f64>) -> Self {
        self.initial = Some(theta);
        self
    }
    /// Uses these features instead of the model's.
    pub fn with_features(mut self, features: FeatureMap) -> Self {
        self.features = Some(features);
        self
    }
    /// Sets the optimiser.
    pub fn with_optimiser(mut self, optimiser: Lbfgs) -> Self {
        self.optimiser = optimiser;
        self
    }

    /// Sets the L2 penalty `λ` of [`fit`](Self::fit).
    pub fn with_l2(mut self, l2: f64) -> Self {
        self.l2 = l2;
        self
    }
    /// Sets the optimiser's iteration limit (per run).
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.optimiser = self.optimiser.with_max_iterations(n);
        self
    }
    /// Sets the half-width of the box of random starting points.
    pub fn with_init_scale(mut self, scale: f64) -> Self {
        self.init_scale = scale;
        self
    }

    /// Checks every setting (a typed error naming the field): `β`, the fixed-point tolerance,
    /// `λ`, the sweep limit, the restarts, the starting box, the optimiser and a finite horizon
    /// `≥ 1`. (The starting point's length and the visits are checked against the model by
    /// [`problem`](Self::problem).)
    pub fn check(&self) -> Result<()> {
        check_positive("beta", self.beta)?;
        check_positive("fixed_point_tolerance", self.fixed_point_tolerance)?;
        check_l2(self.l2)?;
        if self.max_sweeps == 0 {
            return Err(Error::setting("max_sweeps", "must be at least 1"));
        }
        if self.restarts == 0 {
            return Err(Error::setting("restarts", "must be at least 1"));
        }
        check_non_negative("init_scale", self.init_scale)?;
        self.optimiser.check()?;
        if self.horizon == Horizon::Finite(0) {
            return Err(Error::setting("horizon", "must be at least 1"));
        }
        Ok(())
    }

    /// Checks the settings, resolves the horizon against the model and the visits, and lifts
    /// the features.
    pub fn problem<'a>(&self, mdp: &'a Mdp, visits: &[Visit]) -> Result<MlirlProblem<'a>> {
        self.check()?;
        let horizon = match self.horizon {
            Horizon::Finite(h) => Some(h),
            Horizon::Discounted => {
                crate::plan::require_discounted(mdp, "discounted MLIRL")?;
                None
            }
            Horizon::Auto => Some(match mdp.horizon() {
                Some(h) => h,
                None => check_visits(mdp, visits, None)?.max(1),
            }),
        };
        check_visits(mdp, visits, horizon)?;
        let steps = horizon.unwrap_or(1);
        crate::budget::check_budget(
            &format!(
                "MLIRL with horizon {steps} on {} states and {} state-action rows (horizon·(3·rows + states)·8 bytes of Q_t, log π_t, V_t and visit weights per evaluation)",
                mdp.n_states(),
                mdp.n_rows()
            ),
            crate::budget::product(&[steps, 3 * mdp.n_rows() + mdp.n_states(), 8]),
        )?;
        let (phi, k) = row_features(mdp, self.features.as_ref())?;
        if let Some(init) = &self.initial {
            if init.len() != k {
                return Err(Error::Shape {
                    what: "initial θ",
                    expected: k,
                    found: init.len(),
                });
            }
            crate::error::ensure_finite(init, "initial θ")?;
        }
        Ok(MlirlProblem {
            mdp,
            phi,
            k,
            beta: self.beta,
            horizon,
            fixed_point_tolerance: self.fixed_point_tolerance,
            max_sweeps: self.max_sweeps,
        })
    }

    /// Refuses a number of restarts whose starting points and results (`restarts·(2k·8 + 128)`
    /// bytes) exceed the memory budget.
    pub fn check_restarts_memory(&self, k: usize) -> Result<()> {
        crate::budget::check_budget(
            &format!(
                "MLIRL --restarts {} with {k} reward parameters (restarts·(16·parameters + 128) bytes of starting points and results)",
                self.restarts
            ),
            crate::budget::product(&[self.restarts, 16 * k + 128]),
        )
    }

    /// The starting points: `initial` (or 0) and `restarts − 1` seeded uniform draws.
    pub fn starts(&self, k: usize) -> Vec<Vec<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut out = vec![self.initial.clone().unwrap_or_else(|| vec![0.0; k])];
        for _ in 1..self.restarts {
            out.push(
                (0..k)
                    .map(|_| self.init_scale * (2.0 * rng.random::<f64>() - 1.0))
                    .collect(),
            );
        }
        out
    }

    /// Maximises `L(θ) − (λ/2)‖θ‖²` over the visits from every starting point; keeps the best.
    /// The runs' `maximum.value` and the outcome's `penalised_objective` are that penalised
    /// objective; `log_likelihood` (of the runs and of the outcome) is `L` itself.
    ///
    /// The expert: demonstrations (every pair weight 1, `time` = step), weighted visits, or a
    /// deterministic policy (one visit per state); other forms are refused
    /// ([`ExpertData::visits`]). The trajectories' visits are pooled.
    ///
    /// Memory: refuses `restarts` whose runs would exceed the memory budget
    /// ([`crate::budget::check_budget`]) before any run.
    pub fn fit<'e>(&self, mdp: &Mdp, expert: impl Into<ExpertData<'e>>) -> Result<MlirlOutcome> {
        let trajectories = expert.into().visits(mdp, Self::NAME)?;
        let visits: Vec<Visit> = trajectories.iter().flatten().copied().collect();
        let visits = visits.as_slice();
        let problem = self.problem(mdp, visits)?;
        self.check_restarts_memory(problem.k)?;
        let mut runs = Vec::new();
        for start in self.starts(problem.k) {
            let maximum = self.optimiser.maximise(
                |x, grad| {
                    let (v, g) = problem.value_and_gradient(x, visits)?;
                    grad.copy_from_slice(&g);
                    Ok(penalise(self.l2, x, v, grad))
                },
                start.clone(),
            )?;
            let log_likelihood = maximum.value + 0.5 * self.l2 * dot(&maximum.x, &maximum.x);
            runs.push(MlirlRun {
                start,
                maximum,
                log_likelihood,
            });
        }
        let best_run = (0..runs.len())
            .max_by(|&a, &b| {
                runs[a]
                    .maximum
                    .value
                    .total_cmp(&runs[b].maximum.value)
                    .then(b.cmp(&a))
            })
            .expect("at least one run");
        let best = &runs[best_run].maximum;
        Ok(MlirlOutcome {
            reward: self.learned_reward(mdp, &best.x)?,
            policy: problem.model(&best.x)?.first_policy(mdp)?,
            termination: best.termination.into(),
            iterations: best.iterations,
            log_likelihood: runs[best_run].log_likelihood,
            penalised_objective: best.value,
            gradient_norm: best.gradient_norm,
            best_run,
            horizon: problem.horizon,
            runs,
        })
    }

    /// The reward `θ·φ` as a [`LearnedReward`]: linear in [`Mlirl::features`] when given, or
    /// in the model's features, and otherwise (one-hot state features) the state reward
    /// `r(s) = θ_s`.
    pub fn learned_reward(&self, mdp: &Mdp, theta: &[f64]) -> Result<LearnedReward> {
        match (&self.features, mdp.features()) {
            (Some(f), _) => LearnedReward::linear_in(mdp, f, theta.to_vec()),
            (None, Some(_)) => LearnedReward::linear(mdp, theta.to_vec()),
            (None, None) => LearnedReward::state(mdp, theta.to_vec()),
        }
    }
}

super::fit_method::impl_irl_method!(Mlirl);
