//! Soft (entropy-regularised) value iteration, discounted and finite-horizon.
//!
//! With temperature `α > 0` the soft Bellman operator is
//! `(T_α V)(s) = α log Σ_a exp(Q(s,a)/α)`, `Q = r + γ P V`, computed in log space with max
//! subtraction (`m + α log Σ_a exp((Q(s,a) − m)/α)`, `m = max_a Q(s,a)`), so no exponential
//! overflows. The soft-greedy policy is `π(a|s) = exp((Q(s,a) − V(s))/α)` with `V = T_α`-backup
//! of the same `Q`, so each state's probabilities sum to 1. This is the recursion of maximum
//! causal entropy IRL (Ziebart, Bagnell & Dey 2010; docs/theory.md §4.5 with `α = 1`) and of
//! entropy-regularised MDPs (Haarnoja et al. 2017; Geist, Scherrer & Pietquin 2019).
//!
//! **Discounted** ([`SoftValueIteration`], `proofs/soft_value_iteration.md`): log-sum-exp is
//! monotone and satisfies `lse(x + c) = lse(x) + c`, hence is a sup-norm non-expansion, so `T_α`
//! is a γ-contraction (docs/theory.md §1.1). The iteration `V_{k+1} = T_α V_k` stops when the a
//! posteriori bound `γ/(1−γ)·‖V_{k+1} − V_k‖∞ ≤ tolerance`; the returned bound is the smaller of
//! that and `‖T_α V − V‖∞/(1−γ)` at the returned `V`, plus a rounding allowance. Moreover
//! `V* ≤ V_α ≤ V* + α log A/(1−γ)` (max ≤ lse ≤ max + α log A), so `V_α → V*` as `α → 0`.
//! Cost: O(nnz) per sweep, ≈ log(ε)/log γ sweeps.
//!
//! **Finite horizon** ([`SoftFiniteHorizon`]): `V_T = 0`, `Q_t = r + γ P V_{t+1}`,
//! `V_t = α lse(Q_t/α)`, `π_t = exp((Q_t − V_t)/α)`: exact DP, O(T · nnz).
//!
//! A NaN or infinity anywhere is an error, never convergence.
//!
//! ```
//! use apprentice::mdp::{Mdp, Rewards};
//! use apprentice::plan::soft::SoftValueIteration;
//! // One state, two self-loops with rewards 0 and 1: V = (α log(1 + e^{1/α}))/(1−γ).
//! let mdp = Mdp::builder(1, 2).transition(0, 0, 0, 1.0).transition(0, 1, 0, 1.0)
//!     .rewards(Rewards::PerRow(vec![0.0, 1.0])).discount(0.5).build()?;
//! let sol = SoftValueIteration::default().with_temperature(1.0).solve(&mdp)?;
//! let exact = (1.0f64 + 1.0f64.exp()).ln() / 0.5;
//! assert!((sol.values[0] - exact).abs() <= sol.bound && sol.bound <= 1e-8);
//! let p1 = sol.policy.prob(&mdp, 0, 1);
//! assert!((p1 - 1.0f64.exp() / (1.0 + 1.0f64.exp())).abs() < 1e-8);
//! # Ok::<(), apprentice::Error>(())
//! ```

use rayon::prelude::*;

use super::bellman::PARALLEL_MIN_STATES;
use super::certificate::backup_error;
use super::finite_horizon::resolve_horizon;
use super::{Observer, Progress, Termination};
use crate::error::{check_limit, check_positive_finite, check_values_finite, Error, Result};
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};
use crate::numeric::sup_norm;

const BLOCK: usize = 4096;

/// Checks a temperature: a positive finite number.
pub fn check_temperature(alpha: f64) -> Result<()> {
    check_positive_finite("temperature", alpha)
}

/// `α log Σ_i exp(q_i/α)` with max subtraction. NaN in, NaN out.
#[inline]
pub fn log_sum_exp(q: &[f64], alpha: f64) -> f64 {
    let m = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if q.iter().any(|x| x.is_nan()) {
        return f64::NAN;
    }
    if !m.is_finite() {
        return m;
    }
    let s: f64 = q.iter().map(|x| ((x - m) / alpha).exp()).sum();
    m + alpha * s.ln()
}

/// Soft backup of state `s`: writes `Q(s,·)` into `q` (length `A(s)`) and returns
/// `α log Σ_a exp(Q(s,a)/α)`.
#[inline]
pub fn soft_backup_state(mdp: &Mdp, alpha: f64, s: usize, v: &[f64], q: &mut [f64]) -> f64 {
    for (qa, row) in q.iter_mut().zip(mdp.rows_of(s)) {
        *qa = mdp.backup(row, v);
    }
    log_sum_exp(q, alpha)
}

/// One application of the soft Bellman operator: `out = T_α v` (parallel for large models;
/// identical results for any thread count).
pub fn soft_bellman(mdp: &Mdp, alpha: f64, v: &[f64], out: &mut [f64]) {
    let n = mdp.n_states();
    assert!(v.len() == n && out.len() == n);
    let amax = mdp.max_actions();
    let block = |start: usize, o: &mut [f64]| {
        let mut q = vec![0.0; amax];
        for (j, x) in o.iter_mut().enumerate() {
            let s = start + j;
            *x = soft_backup_state(mdp, alpha, s, v, &mut q[..mdp.n_actions(s)]);
        }
    };
    if n < PARALLEL_MIN_STATES {
        block(0, out);
    } else {
        out.par_chunks_mut(BLOCK)
            .enumerate()
            .for_each(|(c, o)| block(c * BLOCK, o));
    }
}

/// The softmax `p_i = exp((q_i − m)/α) / Σ_j exp((q_j − m)/α)` (`m = max_j q_j`) into `p`, and
/// `m + α log Σ_j exp((q_j − m)/α) = α lse(q/α)` returned. Normalised in log space: every
/// exponent is `≤ 0` and the largest is exactly 0, so the sum is in `[1, len]` and the
/// probabilities sum to 1 within `len + 1` roundings whatever the size of `q` (forming
/// `exp((q_i − α lse)/α)` instead loses `ε·|q_i|/α` per entry, `1.8·10⁻⁹` at `|q| = 10⁷`). NaN in,
/// NaN out; a non-finite maximum gives that maximum and a NaN policy.
pub fn soft_max_into(q: &[f64], alpha: f64, p: &mut [f64]) -> f64 {
    debug_assert_eq!(q.len(), p.len());
    let m = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if q.iter().any(|x| x.is_nan()) || !m.is_finite() {
        p.fill(f64::NAN);
        return if q.iter().any(|x| x.is_nan()) {
            f64::NAN
        } else {
            m
        };
    }
    let mut sum = 0.0;
    for (pi, &qi) in p.iter_mut().zip(q) {
        *pi = ((qi - m) / alpha).exp();
        sum += *pi;
    }
    let inv = 1.0 / sum;
    for pi in p.iter_mut() {
        *pi *= inv;
    }
    m + alpha * sum.ln()
}

/// `Q = r + γPv` per row, `T_α v` per state and the soft-greedy policy `exp((Q − T_α v)/α)`,
/// normalised in log space ([`soft_max_into`]).
fn soft_greedy(mdp: &Mdp, alpha: f64, v: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = super::bellman::q_values(mdp, v);
    let mut tv = vec![0.0; mdp.n_states()];
    let mut pi = vec![0.0; mdp.n_rows()];
    for (s, t) in tv.iter_mut().enumerate() {
        let rows = mdp.rows_of(s);
        *t = soft_max_into(&q[rows.clone()], alpha, &mut pi[rows]);
    }
    (q, tv, pi)
}

/// Rounding allowance of one soft backup: the hard-backup slack plus the log-sum-exp's own
/// rounding (a few ulps of `|m| + α log A`).
fn soft_slack(mdp: &Mdp, alpha: f64, v: &[f64], tv: &[f64]) -> f64 {
    soft_slack_at(mdp, alpha, sup_norm(v).max(sup_norm(tv)))
}

/// [`soft_slack`] for a sweep whose input and output have sup norm at most `norm`
/// (non-decreasing in `norm`): `backup_error(norm) + 8(A + 2)ε(R + norm + α log A)`.
fn soft_slack_at(mdp: &Mdp, alpha: f64, norm: f64) -> f64 {
    let a = mdp.max_actions() as f64;
    backup_error(mdp, mdp.max_row_len(), norm)
        + 8.0 * f64::EPSILON * (a + 2.0) * (mdp.reward_scale() + norm + alpha * a.ln())
}

/// A priori bounds `L ≤ V_α(s) ≤ U` on every state's soft value:
/// `L = (min r + α log A_min)/(1−γ)` (the uniform policy earns the entropy `α log A(s)` at
/// every step, and `V_α` is the best policy's reward plus entropy) and
/// `U = (max r + α log A_max)/(1−γ)` (`lse ≤ max + α log A`), with `r` the per-row expected
/// rewards. For a discounted model (`γ < 1`).
pub fn soft_value_range(mdp: &Mdp, alpha: f64) -> (f64, f64) {
    let g = mdp.discount();
    let (rmin, rmax) = mdp
        .rewards()
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &r| {
            (lo.min(r), hi.max(r))
        });
    let (amin, amax) = (0..mdp.n_states()).fold((usize::MAX, 0), |(lo, hi), s| {
        (lo.min(mdp.n_actions(s)), hi.max(mdp.n_actions(s)))
    });
    let lo = (rmin + alpha * (amin as f64).ln()) / (1.0 - g);
    let hi = (rmax + alpha * (amax as f64).ln()) / (1.0 - g);
    (lo, hi)
}

/// Sweeps without a decrease of the best bound before the exact-cycle test begins (a cheap
/// filter: while the bound still decreases the iterates are not periodic).
const CYCLE_WATCH_AFTER: usize = 8;

/// Settings of discounted soft value iteration:
/// `SoftValueIteration::default().with_temperature(0.5)...`, checked by
/// [`SoftValueIteration::check`] at the start of [`SoftValueIteration::solve`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SoftValueIteration {
    /// Temperature `α > 0` (default 1).
    pub temperature: f64,
    /// Target for the certified `‖values − V_α‖∞` (absolute).
    pub tolerance: f64,
    /// Optional iteration limit (reported as [`Termination::MaxIterations`], never silent);
    /// `None` (the default) runs until the tolerance is certified or a stall is proven.
    pub max_iterations: Option<usize>,
    /// Starting values (default 0).
    pub initial_values: Option<Vec<f64>>,
}

impl Default for SoftValueIteration {
    fn default() -> Self {
        SoftValueIteration {
            temperature: 1.0,
            tolerance: 1e-8,
            max_iterations: None,
            initial_values: None,
        }
    }
}

/// The soft-optimal values, Q-values and policy with their evidence.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SoftSolution {
    /// Temperature used.
    pub temperature: f64,
    /// `V ≈ V_α`, the fixed point of `T_α`.
    pub values: Vec<f64>,
    /// `Q = r + γ P V` per row at the returned `V`.
    pub q_values: Vec<f64>,
    /// Soft-greedy policy `π(a|s) = exp((Q(s,a) − (T_α V)(s))/α)` (stochastic).
    pub policy: Policy,
    /// Sweeps of `T_α`.
    pub iterations: usize,
    /// Proven `‖values − V_α‖∞ ≤ bound`.
    pub bound: f64,
    /// `‖T_α V − V‖∞` at the returned values.
    pub residual: f64,
    /// Why the loop stopped.
    pub termination: Termination,
}

impl SoftValueIteration {
    /// Sets the temperature `α`.
    pub fn with_temperature(mut self, alpha: f64) -> Self {
        self.temperature = alpha;
        self
    }
    /// Sets the starting values (one per state).
    pub fn with_initial_values(mut self, values: Vec<f64>) -> Self {
        self.initial_values = Some(values);
        self
    }
    /// Sets the tolerance.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }
    /// Sets an iteration limit.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = Some(n);
        self
    }

    /// Checks the settings: a positive finite `temperature` and `tolerance`, `max_iterations`
    /// at least 1, finite `initial_values`. The error names the field.
    pub fn check(&self) -> Result<()> {
        check_temperature(self.temperature)?;
        check_positive_finite("tolerance", self.tolerance)?;
        check_limit("max_iterations", self.max_iterations)?;
        check_values_finite(self.initial_values.as_deref(), "initial values")
    }

    /// Checks the settings against the model: discount below 1, one starting value per state.
    fn check_model(&self, mdp: &Mdp) -> Result<()> {
        super::check_discounted_start(mdp, "soft value iteration", self.initial_values.as_deref())
    }

    /// Runs soft value iteration.
    pub fn solve(&self, mdp: &Mdp) -> Result<SoftSolution> {
        self.solve_observed(mdp, &mut super::no_observer())
    }

    /// Runs soft value iteration, reporting each sweep to `observer`.
    ///
    /// Stops when the certified bound is at most the tolerance ([`Termination::Converged`]),
    /// when the observer asks ([`Termination::Stopped`]) or at `max_iterations`
    /// ([`Termination::MaxIterations`], with a valid bound). A *stall* is an error, declared
    /// only when the tolerance provably cannot be certified in f64
    /// (`proofs/soft_value_iteration.md`, "Reachable tolerances"):
    /// - **floor**: every bound this loop reports is at least `slack(‖v‖)/(1−γ)`, the rounding
    ///   allowance of one sweep at the size of the values, and a bound `≤ tol` needs
    ///   `‖v‖ ≥ ‖V_α‖ − tol ≥ N − tol`, where `N ≤ ‖V_α‖∞` comes from [`soft_value_range`] and
    ///   from each iterate (`‖v_k‖ − bound_k`). So `slack(N − tol)/(1−γ) > tol` proves the
    ///   tolerance unreachable (checked before the first sweep and after each);
    /// - **exact cycle**: the sweep is a deterministic function of `v`, so once an iterate
    ///   repeats bit for bit the sequence is periodic and no later bound is new. After the
    ///   best bound has not decreased for a few sweeps, Brent's cycle search runs on a 64-bit
    ///   hash of each iterate; a hash match at period `p` is confirmed by keeping that iterate
    ///   and comparing it bitwise with the one `p` sweeps later (O(S) extra memory).
    ///
    /// Near `V_α` iterates typically settle within a few ulps, so any tolerance of at least
    /// [`attainable_tolerance`] is reached; between the floor and that value the loop ends by
    /// convergence, a proven cycle, or `max_iterations` (set one when a run must be bounded).
    pub fn solve_observed(&self, mdp: &Mdp, observer: Observer<'_>) -> Result<SoftSolution> {
        self.check()?;
        self.check_model(mdp)?;
        let alpha = self.temperature;
        let n = mdp.n_states();
        let g = mdp.discount();
        let c = g / (1.0 - g);
        let tol = self.tolerance;
        let floor_at = |norm: f64| soft_slack_at(mdp, alpha, norm.max(0.0)) / (1.0 - g);
        let (lo, hi) = soft_value_range(mdp, alpha);
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(Error::NonFinite {
                context: "soft value iteration: the soft values (r + α log A)/(1−γ) overflow"
                    .into(),
            });
        }
        // A lower bound N on ‖V_α‖∞.
        let mut norm_lo = if lo > 0.0 {
            lo
        } else if hi < 0.0 {
            -hi
        } else {
            0.0
        };
        let unreachable = |norm_lo: f64| -> Option<Error> {
            let floor = floor_at(norm_lo - tol);
            (floor > tol).then(|| Error::Solver {
                method: "soft value iteration",
                reason: format!(
                    "the tolerance {tol:e} cannot be certified in f64: ‖V‖∞ ≥ {norm_lo:.6e}, so every bound includes the rounding allowance {floor:.3e} of one sweep (÷ (1−γ)); ask for at least {:.3e}",
                    attainable_tolerance(mdp, alpha)
                ),
            })
        };
        if let Some(e) = unreachable(norm_lo) {
            return Err(e);
        }
        let mut v = self.initial_values.clone().unwrap_or_else(|| vec![0.0; n]);
        let mut w = vec![0.0; n];
        let mut k = 0;
        let mut best = f64::INFINITY;
        let mut since_best = 0;
        let mut cycle = CycleSearch::default();
        let (termination, last_change) = loop {
            soft_bellman(mdp, alpha, &v, &mut w);
            k += 1;
            let change = diff_norm(&w, &v);
            if !change.is_finite() || w.iter().any(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    context: format!("soft value iteration, sweep {k}"),
                });
            }
            let bound = c * change + soft_slack(mdp, alpha, &v, &w) / (1.0 - g);
            std::mem::swap(&mut v, &mut w);
            let flow = observer(&Progress {
                iteration: k,
                residual: change,
                bound,
            });
            if bound <= tol {
                break (Termination::Converged, change);
            }
            if flow.is_break() {
                break (Termination::Stopped, change);
            }
            if self.max_iterations.is_some_and(|m| k >= m) {
                break (Termination::MaxIterations, change);
            }
            norm_lo = norm_lo.max(sup_norm(&v) - bound);
            if let Some(e) = unreachable(norm_lo) {
                return Err(e);
            }
            if bound < best {
                best = bound;
                since_best = 0;
                // The search needs consecutive iterates: start it afresh.
                cycle = CycleSearch::default();
            } else {
                since_best += 1;
            }
            if since_best >= CYCLE_WATCH_AFTER {
                if let Some((period, low)) = cycle.step(&v, bound) {
                    return Err(Error::Solver {
                        method: "soft value iteration",
                        reason: format!(
                            "the iterates repeat exactly with period {period} from sweep {} (a floating-point cycle), so the bound cannot go below {low:.3e}, above the tolerance {tol:e}; ask for at least {:.3e}",
                            k - period,
                            attainable_tolerance(mdp, alpha).max(low)
                        ),
                    });
                }
            }
        };
        let (q, tv, pi) = soft_greedy(mdp, alpha, &v);
        let residual = diff_norm(&tv, &v);
        if !residual.is_finite() || pi.iter().any(|p| !p.is_finite()) {
            return Err(Error::NonFinite {
                context: "soft value iteration, final soft-greedy policy".into(),
            });
        }
        let slack = soft_slack(mdp, alpha, &v, &tv) / (1.0 - g);
        let bound = (c * last_change).min(residual / (1.0 - g)) + slack;
        Ok(SoftSolution {
            temperature: alpha,
            values: v,
            q_values: q,
            policy: Policy::Stochastic(pi),
            iterations: k,
            bound,
            residual,
            termination,
        })
    }
}

/// How much the smallest attainable tolerance exceeds the rounding floor (see
/// [`attainable_tolerance`]).
pub const ATTAINABLE_FACTOR: f64 = 4.0;

/// A tolerance soft value iteration at temperature `alpha` reaches on `mdp` in f64:
/// `4·slack(M)/(1−γ)`, with `M = max(|L|, |U|)` from [`soft_value_range`] and `slack(M)` the
/// rounding allowance of one sweep at values of size `M`,
/// `4(R_len + 2)ε(R + M) + γ·defect·M + 8(A + 2)ε(R + M + α log A)`
/// (`R` = max |r|, `R_len` the longest transition row, `A` the most actions). So it is
/// `≈ c·ε·(max|r| + α log A)/(1−γ)²` with `c ≈ 8(R_len + 2A + 6)`: one factor `1/(1−γ)` is
/// the size of the values, the other the a-posteriori bound's. A bound certifies `tol` once
/// `γ/(1−γ)‖V_{k+1} − V_k‖ ≤ tol − slack/(1−γ)`, and this leaves `3·slack/(1−γ)` for it, i.e.
/// a last change of `3(1−γ)/γ·slack/(1−γ) ≥ 24(A + 2)` ulps of `M` — far above the
/// last-bit wobble of a contraction's iterates (`proofs/soft_value_iteration.md`, "Reachable
/// tolerances"). Tolerances below `slack(N)/(1−γ)` (`N` a lower bound on `‖V_α‖∞`) are
/// refused by [`SoftValueIteration::solve`] as provably unreachable.
pub fn attainable_tolerance(mdp: &Mdp, alpha: f64) -> f64 {
    let (lo, hi) = soft_value_range(mdp, alpha);
    let m = lo.abs().max(hi.abs());
    ATTAINABLE_FACTOR * soft_slack_at(mdp, alpha, m) / (1.0 - mdp.discount())
}

/// Brent's cycle search over the iterates' hashes, with bitwise confirmation.
#[derive(Default)]
struct CycleSearch {
    started: bool,
    saved: u64,
    power: usize,
    lam: usize,
    /// A candidate: the iterate, its period, sweeps left until the comparison, and the
    /// smallest bound seen since.
    confirm: Option<(Vec<f64>, usize, usize, f64)>,
}

impl CycleSearch {
    /// Feeds the next iterate and its bound; `Some((period, smallest bound))` once a cycle is
    /// proven.
    fn step(&mut self, v: &[f64], bound: f64) -> Option<(usize, f64)> {
        if let Some((saved, period, left, low)) = &mut self.confirm {
            *low = low.min(bound);
            *left -= 1;
            if *left > 0 {
                return None;
            }
            let same = saved.iter().zip(v).all(|(a, b)| a.to_bits() == b.to_bits());
            let found = (*period, *low);
            self.confirm = None;
            if same {
                return Some(found);
            }
            // A hash collision: restart the search from here.
            self.started = false;
        }
        let h = hash_bits(v);
        if !self.started {
            *self = CycleSearch {
                started: true,
                saved: h,
                power: 1,
                lam: 0,
                confirm: None,
            };
            return None;
        }
        self.lam += 1;
        if h == self.saved {
            self.confirm = Some((v.to_vec(), self.lam, self.lam, f64::INFINITY));
            self.started = false;
        } else if self.lam == self.power {
            self.saved = h;
            self.power *= 2;
            self.lam = 0;
        }
        None
    }
}

fn hash_bits(v: &[f64]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for x in v {
        x.to_bits().hash(&mut h);
    }
    h.finish()
}

/// Settings of finite-horizon soft value iteration (soft backward induction):
/// `SoftFiniteHorizon::default().with_temperature(0.5)...`, checked by
/// [`SoftFiniteHorizon::check`] at the start of [`SoftFiniteHorizon::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct SoftFiniteHorizon {
    /// Temperature `α > 0` (default 1).
    pub temperature: f64,
    /// Horizon `T`; `None` uses the model's.
    pub horizon: Option<usize>,
}

impl Default for SoftFiniteHorizon {
    fn default() -> Self {
        SoftFiniteHorizon {
            temperature: 1.0,
            horizon: None,
        }
    }
}

/// Soft values, Q-values and the non-stationary soft-greedy policy of a finite horizon.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SoftFiniteHorizonSolution {
    /// Temperature used.
    pub temperature: f64,
    /// The horizon `T`.
    pub horizon: usize,
    /// `V_t` for `t = 0..=T` (`values[T]` is 0).
    pub values: Vec<Vec<f64>>,
    /// `Q_t` per row for `t = 0..T`.
    pub q_values: Vec<Vec<f64>>,
    /// `π_t(a|s) = exp((Q_t(s,a) − V_t(s))/α)`, stochastic, one per step.
    pub policy: NonStationaryPolicy,
    /// `ρᵀ V_0`.
    pub objective: f64,
    /// Proven rounding allowance on every `values[t]` (sup-norm).
    pub bound: f64,
    /// Backward steps done (the horizon).
    pub iterations: usize,
    /// Always [`super::Termination::Direct`]: soft backward induction is a
    /// direct method.
    pub termination: super::Termination,
}

impl SoftFiniteHorizon {
    /// Sets the temperature `α`.
    pub fn with_temperature(mut self, alpha: f64) -> Self {
        self.temperature = alpha;
        self
    }
    /// Sets the horizon explicitly.
    pub fn with_horizon(mut self, horizon: usize) -> Self {
        self.horizon = Some(horizon);
        self
    }

    /// Checks the settings: a positive finite `temperature`, a `horizon` (when given) of at
    /// least 1. The error names the field.
    pub fn check(&self) -> Result<()> {
        check_temperature(self.temperature)?;
        check_limit("horizon", self.horizon)
    }

    /// Runs soft backward induction.
    pub fn solve(&self, mdp: &Mdp) -> Result<SoftFiniteHorizonSolution> {
        self.check()?;
        let horizon = resolve_horizon(mdp, self.horizon)?;
        let alpha = self.temperature;
        let n = mdp.n_states();
        let g = mdp.discount();
        let mut values = vec![vec![0.0; n]; horizon + 1];
        let mut q_values = vec![Vec::new(); horizon];
        let mut steps = vec![Policy::Stochastic(Vec::new()); horizon];
        let mut err = 0.0f64;
        for t in (0..horizon).rev() {
            let (q, tv, pi) = soft_greedy(mdp, alpha, &values[t + 1]);
            if let Some(s) = tv.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    context: format!("soft backward induction, step {t}, state {s}"),
                });
            }
            if pi.iter().any(|p| !p.is_finite()) {
                return Err(Error::NonFinite {
                    context: format!("soft backward induction, policy at step {t}"),
                });
            }
            err = soft_slack(mdp, alpha, &values[t + 1], &tv) + g * err;
            values[t] = tv;
            q_values[t] = q;
            steps[t] = Policy::Stochastic(pi);
        }
        let objective = mdp
            .initial()
            .iter()
            .zip(&values[0])
            .map(|(a, b)| a * b)
            .sum();
        Ok(SoftFiniteHorizonSolution {
            temperature: alpha,
            horizon,
            values,
            q_values,
            policy: NonStationaryPolicy { steps },
            objective,
            bound: err,
            iterations: horizon,
            termination: Termination::Direct,
        })
    }
}

fn diff_norm(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| {
        let d = (x - y).abs();
        if d.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(d)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::Rewards;

    fn two_arms(g: f64) -> Mdp {
        Mdp::builder(1, 2)
            .transition(0, 0, 0, 1.0)
            .transition(0, 1, 0, 1.0)
            .rewards(Rewards::PerRow(vec![0.0, 1.0]))
            .discount(g)
            .build()
            .unwrap()
    }

    #[test]
    fn bad_temperatures_are_setting_errors() {
        let m = two_arms(0.9);
        for a in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = SoftValueIteration::default()
                .with_temperature(a)
                .solve(&m)
                .unwrap_err();
            assert!(matches!(
                e,
                Error::Setting {
                    name: "temperature",
                    ..
                }
            ));
            let e = SoftFiniteHorizon::default()
                .with_temperature(a)
                .with_horizon(3)
                .solve(&m)
                .unwrap_err();
            assert!(matches!(
                e,
                Error::Setting {
                    name: "temperature",
                    ..
                }
            ));
        }
        assert!(SoftValueIteration::default()
            .with_temperature(1.0)
            .with_tolerance(0.0)
            .solve(&m)
            .is_err());
        let wrong = SoftValueIteration {
            initial_values: Some(vec![0.0, 0.0]),
            ..Default::default()
        };
        assert!(matches!(
            wrong.solve(&m),
            Err(Error::Setting {
                name: "initial_values",
                ..
            })
        ));
        let nan = SoftValueIteration {
            initial_values: Some(vec![f64::NAN]),
            ..Default::default()
        };
        assert!(matches!(nan.solve(&m), Err(Error::NonFinite { .. })));
    }

    #[test]
    fn overflow_is_an_error_never_convergence() {
        // r = 1.5e308 with γ = 0.9: V* = 1.5e309 overflows to infinity.
        let m = Mdp::builder(1, 2)
            .transition(0, 0, 0, 1.0)
            .transition(0, 1, 0, 1.0)
            .rewards(Rewards::PerRow(vec![1.5e308, 1.5e308]))
            .discount(0.9)
            .build()
            .unwrap();
        assert!(matches!(
            SoftValueIteration::default()
                .with_temperature(1.0)
                .solve(&m),
            Err(Error::NonFinite { .. })
        ));
        let fh = m.with_horizon(Some(3)).unwrap();
        assert!(matches!(
            SoftFiniteHorizon::default()
                .with_temperature(1.0)
                .solve(&fh),
            Err(Error::NonFinite { .. })
        ));
    }

    #[test]
    fn log_sum_exp_is_stable() {
        // Huge values would overflow a naive exp.
        let q = [1000.0, 1000.0];
        assert!((log_sum_exp(&q, 1.0) - (1000.0 + 2f64.ln())).abs() < 1e-12);
        assert!((log_sum_exp(&[-1e300, 0.0], 1e-3)).abs() < 1e-300);
        assert!(log_sum_exp(&[f64::NAN, 0.0], 1.0).is_nan());
    }

    #[test]
    fn tiny_temperature_overflow_is_avoided() {
        // α = 1e-300 would overflow exp(Q/α) without max subtraction.
        let m = two_arms(0.5);
        let s = SoftValueIteration::default()
            .with_temperature(1e-300)
            .solve(&m)
            .unwrap();
        assert!((s.values[0] - 2.0).abs() <= s.bound + 1e-15);
        assert_eq!(s.policy.prob(&m, 0, 1), 1.0);
    }

    #[test]
    fn max_iterations_is_reported_with_a_valid_bound() {
        let m = two_arms(0.9);
        let s = SoftValueIteration::default()
            .with_temperature(1.0)
            .with_max_iterations(3)
            .solve(&m)
            .unwrap();
        assert_eq!(s.termination, Termination::MaxIterations);
        let exact = (1.0f64 + 1.0f64.exp()).ln() / 0.1;
        assert!((s.values[0] - exact).abs() <= s.bound);
    }

    #[test]
    fn finite_horizon_one_state() {
        // V_t = (T − t)·lse(0, 1) with γ = 1.
        let m = two_arms(0.9)
            .with_horizon(Some(4))
            .unwrap()
            .with_discount(1.0)
            .unwrap();
        let s = SoftFiniteHorizon::default()
            .with_temperature(1.0)
            .solve(&m)
            .unwrap();
        let l = (1.0f64 + 1.0f64.exp()).ln();
        for t in 0..=4 {
            assert!((s.values[t][0] - (4 - t) as f64 * l).abs() < 1e-12);
        }
        assert_eq!(s.policy.steps.len(), 4);
        s.policy.check(&m, 4).unwrap();
    }
}
