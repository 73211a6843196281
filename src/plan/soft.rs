//! Soft (entropy-regularised) value iteration, discounted and finite-horizon.
//!
//! With temperature `α > 0` the soft Bellman operator is
//! `(T_α V)(s) = α log Σ_a exp(Q(s,a)/α)`, `Q = r + γ P V`, computed in log space with max
//! subtraction (`m + α log Σ_a exp((Q(s,a) − m)/α)`, `m = max_a Q(s,a)`), so no exponential
//! overflows. The soft-greedy policy is `π(a|s) = exp((Q(s,a) − V(s))/α)` with `V = T_α`-backup
//! of the same `Q`, so each state's probabilities sum to 1. This is the recursion of maximum
//! causal entropy IRL (Ziebart, Bagnell & Dey 2010; THEORY §4.5 with `α = 1`) and of
//! entropy-regularised MDPs (Haarnoja et al. 2017; Geist, Scherrer & Pietquin 2019).
//!
//! **Discounted** ([`SoftValueIteration`], `proofs/soft_value_iteration.md`): log-sum-exp is
//! monotone and satisfies `lse(x + c) = lse(x) + c`, hence is a sup-norm non-expansion, so `T_α`
//! is a γ-contraction (THEORY §1.1). The iteration `V_{k+1} = T_α V_k` stops when the a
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
//! let sol = SoftValueIteration::new(1.0).solve(&mdp)?;
//! let exact = (1.0f64 + 1.0f64.exp()).ln() / 0.5;
//! assert!((sol.values[0] - exact).abs() <= sol.bound && sol.bound <= 1e-8);
//! let p1 = sol.policy.prob(&mdp, 0, 1);
//! assert!((p1 - 1.0f64.exp() / (1.0 + 1.0f64.exp())).abs() < 1e-8);
//! # Ok::<(), apprentice::Error>(())
//! ```

use rayon::prelude::*;

use super::bellman::{sup_norm, PARALLEL_MIN_STATES};
use super::certificate::rounding_slack;
use super::finite_horizon::resolve_horizon;
use super::stopping::StopControl;
use super::{Observer, Progress, Termination};
use crate::error::{Error, Result};
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};

const BLOCK: usize = 4096;

/// Checks a temperature: a positive finite number.
pub fn check_temperature(alpha: f64) -> Result<()> {
    if !(alpha.is_finite() && alpha > 0.0) {
        return Err(Error::setting(
            "temperature",
            format!(
                "must be a positive finite number, got {}",
                crate::error::Num(alpha)
            ),
        ));
    }
    Ok(())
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

/// `Q = r + γPv` per row, `T_α v` per state and the soft-greedy policy `exp((Q − T_α v)/α)`.
fn soft_greedy(mdp: &Mdp, alpha: f64, v: &[f64]) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let q = super::bellman::q_values(mdp, v);
    let mut tv = vec![0.0; mdp.n_states()];
    let mut pi = vec![0.0; mdp.n_rows()];
    for (s, t) in tv.iter_mut().enumerate() {
        let rows = mdp.rows_of(s);
        *t = log_sum_exp(&q[rows.clone()], alpha);
        for row in rows {
            pi[row] = ((q[row] - *t) / alpha).exp();
        }
    }
    (q, tv, pi)
}

/// Rounding allowance of one soft backup: the hard-backup slack plus the log-sum-exp's own
/// rounding (a few ulps of `|m| + α log A`).
fn soft_slack(mdp: &Mdp, alpha: f64, v: &[f64], tv: &[f64]) -> f64 {
    let a = mdp.max_actions() as f64;
    let norm = sup_norm(v).max(sup_norm(tv));
    rounding_slack(mdp, v, tv)
        + 8.0 * f64::EPSILON * (a + 2.0) * (mdp.reward_scale() + norm + alpha * a.ln())
}

/// Settings of discounted soft value iteration.
#[derive(Debug, Clone, PartialEq)]
pub struct SoftValueIteration {
    /// Temperature `α > 0`.
    pub temperature: f64,
    /// Target for the certified `‖values − V_α‖∞` (absolute).
    pub tolerance: f64,
    /// Optional iteration limit (reported as [`Termination::MaxIterations`], never silent).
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
    /// Soft value iteration at temperature `alpha` with default settings.
    pub fn new(alpha: f64) -> Self {
        SoftValueIteration {
            temperature: alpha,
            ..Default::default()
        }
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

    /// Checks the settings against the model.
    pub fn check(&self, mdp: &Mdp) -> Result<()> {
        check_temperature(self.temperature)?;
        super::check_tolerance("tolerance", self.tolerance)?;
        super::require_discounted(mdp, "soft value iteration")?;
        if self.max_iterations == Some(0) {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
        if let Some(v) = &self.initial_values {
            if v.len() != mdp.n_states() {
                return Err(Error::setting(
                    "initial_values",
                    format!(
                        "has length {}, the model has {} states",
                        v.len(),
                        mdp.n_states()
                    ),
                ));
            }
            crate::error::ensure_finite(v, "initial values")?;
        }
        Ok(())
    }

    /// Runs soft value iteration.
    pub fn solve(&self, mdp: &Mdp) -> Result<SoftSolution> {
        self.solve_observed(mdp, &mut super::no_observer())
    }

    /// Runs soft value iteration, reporting each sweep to `observer`.
    pub fn solve_observed(&self, mdp: &Mdp, observer: Observer<'_>) -> Result<SoftSolution> {
        self.check(mdp)?;
        let alpha = self.temperature;
        let n = mdp.n_states();
        let g = mdp.discount();
        let c = g / (1.0 - g);
        let mut v = self.initial_values.clone().unwrap_or_else(|| vec![0.0; n]);
        let mut w = vec![0.0; n];
        let mut k = 0;
        let mut stop =
            StopControl::new("soft value iteration", self.tolerance, self.max_iterations);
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
            if let Some(t) = stop.check(k, bound, flow)? {
                break (t, change);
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

/// Settings of finite-horizon soft value iteration (soft backward induction).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SoftFiniteHorizon {
    /// Temperature `α > 0`.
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
}

impl SoftFiniteHorizon {
    /// Soft backward induction at temperature `alpha` for the model's horizon.
    pub fn new(alpha: f64) -> Self {
        SoftFiniteHorizon {
            temperature: alpha,
            horizon: None,
        }
    }
    /// Sets the horizon explicitly.
    pub fn with_horizon(mut self, horizon: usize) -> Self {
        self.horizon = Some(horizon);
        self
    }

    /// Checks the settings against the model and returns the horizon to use.
    pub fn check(&self, mdp: &Mdp) -> Result<usize> {
        check_temperature(self.temperature)?;
        resolve_horizon(mdp, self.horizon)
    }

    /// Runs soft backward induction.
    pub fn solve(&self, mdp: &Mdp) -> Result<SoftFiniteHorizonSolution> {
        let horizon = self.check(mdp)?;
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
            let e = SoftValueIteration::new(a).solve(&m).unwrap_err();
            assert!(matches!(
                e,
                Error::Setting {
                    name: "temperature",
                    ..
                }
            ));
            let e = SoftFiniteHorizon::new(a)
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
        assert!(SoftValueIteration::new(1.0)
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
            SoftValueIteration::new(1.0).solve(&m),
            Err(Error::NonFinite { .. })
        ));
        let fh = m.with_horizon(Some(3)).unwrap();
        assert!(matches!(
            SoftFiniteHorizon::new(1.0).solve(&fh),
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
        let s = SoftValueIteration::new(1e-300).solve(&m).unwrap();
        assert!((s.values[0] - 2.0).abs() <= s.bound + 1e-15);
        assert_eq!(s.policy.prob(&m, 0, 1), 1.0);
    }

    #[test]
    fn max_iterations_is_reported_with_a_valid_bound() {
        let m = two_arms(0.9);
        let s = SoftValueIteration::new(1.0)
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
        let s = SoftFiniteHorizon::new(1.0).solve(&m).unwrap();
        let l = (1.0f64 + 1.0f64.exp()).ln();
        for t in 0..=4 {
            assert!((s.values[t][0] - (4 - t) as f64 * l).abs() < 1e-12);
        }
        assert_eq!(s.policy.steps.len(), 4);
        s.policy.check(&m, 4).unwrap();
    }
}
