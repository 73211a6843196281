//! Value iteration, Jacobi and Gauss–Seidel, with proven stopping rules.
//!
//! Update (Jacobi): `V_{k+1} = T V_k`; (Gauss–Seidel): states updated in order, each using the
//! values already updated in the sweep. Both operators are γ-contractions in the sup-norm with
//! fixed point `V*` (docs/theory.md §1.1–1.2).
//!
//! Stopping rules (docs/theory.md §1.3–1.4; `proofs/greedy_policy_loss.md`, `proofs/value_iteration_error.md`,
//! `proofs/macqueen_bounds.md`):
//! - [`StoppingRule::Span`] (Jacobi): with `Δ = V_{k+1} − V_k`, MacQueen's bounds give
//!   `V* ∈ [V_{k+1} + c·min Δ, V_{k+1} + c·max Δ]`, `c = γ/(1−γ)`; the midpoint is returned and
//!   the loop stops when the half-width `c·sp(Δ)/2 ≤ ε`. At γ = 0.99 this needs tens of sweeps
//!   where the sup-norm rule needs thousands.
//! - [`StoppingRule::SupNorm`]: the a posteriori bound `‖V_{k+1} − V*‖ ≤ c‖V_{k+1} − V_k‖ ≤ ε`.
//!   For Gauss–Seidel with the span rule, the MacQueen bounds of one Jacobi sweep at the
//!   Gauss–Seidel iterate are computed every 4th sweep: the loop stops on their half-width when
//!   it is the smaller bound (returning their midpoint, as Jacobi does), and otherwise goes on
//!   from that midpoint, which removes the constant part of the error that Gauss–Seidel sweeps
//!   alone remove slowly. Measured sweeps to 1e-8 (`proofs/value_iteration_error.md`): a
//!   30-state random walk at γ = 0.999, 1 636 (before: a false stall at a bound of 30);
//!   Garnet(2000, 4, 5) at γ = 0.99, 56 (before: 1 108).
//!
//! Whatever the rule, the returned bound comes from [`certify`](super::certify) at the returned
//! values (intersected with the last sweep's bounds). Iterations are never capped silently:
//! with `max_iterations` set, an early stop says [`Termination::MaxIterations`](super::Termination::MaxIterations) and reports the
//! (valid, larger) bound. Cost: O(nnz) per sweep; Jacobi sweeps run in parallel for large models.
//!
//! ```
//! use apprentice::mdp::{Mdp, Rewards};
//! use apprentice::plan::ValueIteration;
//! // Geometric state (docs/theory.md P1): V* = 1/(1−γ) = 10.
//! let mdp = Mdp::builder(1, 1).transition(0, 0, 0, 1.0)
//!     .rewards(Rewards::PerRow(vec![1.0])).discount(0.9).build()?;
//! let sol = ValueIteration::default().solve(&mdp)?;
//! assert!((sol.values[0] - 10.0).abs() <= sol.bound && sol.bound <= 1e-8);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::bellman::{gauss_seidel_sweep, greedy, sweep, SweepStats};
use super::certificate::{certify_with_prior, rounding_slack};
use super::stopping::StopControl;
use super::{Observer, Progress, Solution};
use crate::error::{check_limit, check_positive_finite, check_values_finite, Error, Result};
use crate::mdp::Mdp;

/// Order of state updates within a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sweep {
    /// All states from the previous iterate (parallel for large models).
    #[default]
    Jacobi,
    /// In place, in state order (serial).
    GaussSeidel,
}

/// When to stop (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum StoppingRule {
    /// MacQueen bounds / span seminorm.
    #[default]
    Span,
    /// A posteriori sup-norm bound.
    SupNorm,
}

/// Settings of value iteration: `ValueIteration::default().with_tolerance(1e-10)...`, checked
/// by [`ValueIteration::check`] at the start of [`ValueIteration::solve`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ValueIteration {
    /// Jacobi or Gauss–Seidel.
    pub sweep: Sweep,
    /// Stopping rule.
    pub stopping: StoppingRule,
    /// Target for the certified `‖values − V*‖∞` (absolute).
    pub tolerance: f64,
    /// Optional iteration limit (reported as [`Termination::MaxIterations`](super::Termination::MaxIterations) when hit);
    /// `None` (the default) runs until the tolerance is certified or the loop provably stalls.
    pub max_iterations: Option<usize>,
    /// Starting values (default 0).
    pub initial_values: Option<Vec<f64>>,
}

impl Default for ValueIteration {
    fn default() -> Self {
        ValueIteration {
            sweep: Sweep::Jacobi,
            stopping: StoppingRule::Span,
            tolerance: 1e-8,
            max_iterations: None,
            initial_values: None,
        }
    }
}

/// Gauss–Seidel checks the Jacobi MacQueen bounds this often under the span rule.
const GS_CHECK_EVERY: usize = 4;

impl ValueIteration {
    /// Gauss–Seidel value iteration with otherwise default settings.
    pub fn gauss_seidel() -> Self {
        ValueIteration {
            sweep: Sweep::GaussSeidel,
            ..Default::default()
        }
    }
    /// Sets the tolerance.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }
    /// Sets the stopping rule.
    pub fn with_stopping(mut self, rule: StoppingRule) -> Self {
        self.stopping = rule;
        self
    }
    /// Sets an iteration limit.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = Some(n);
        self
    }
    /// Sets the sweep order (Jacobi or Gauss–Seidel).
    pub fn with_sweep(mut self, sweep: Sweep) -> Self {
        self.sweep = sweep;
        self
    }
    /// Sets the starting values (one per state).
    pub fn with_initial_values(mut self, values: Vec<f64>) -> Self {
        self.initial_values = Some(values);
        self
    }

    /// Checks the settings: a positive finite `tolerance`, `max_iterations` at least 1, finite
    /// `initial_values`. The error names the field.
    pub fn check(&self) -> Result<()> {
        check_positive_finite("tolerance", self.tolerance)?;
        check_limit("max_iterations", self.max_iterations)?;
        check_values_finite(self.initial_values.as_deref(), "initial values")
    }

    /// Checks the settings against the model: discount below 1, one starting value per state.
    fn check_model(&self, mdp: &Mdp) -> Result<()> {
        super::check_discounted_start(mdp, "value iteration", self.initial_values.as_deref())
    }

    /// Runs value iteration.
    pub fn solve(&self, mdp: &Mdp) -> Result<Solution> {
        self.solve_observed(mdp, &mut super::no_observer())
    }

    /// Runs value iteration, reporting each sweep to `observer`.
    pub fn solve_observed(&self, mdp: &Mdp, observer: Observer<'_>) -> Result<Solution> {
        self.check()?;
        self.check_model(mdp)?;
        match self.sweep {
            Sweep::Jacobi => self.jacobi(mdp, observer),
            Sweep::GaussSeidel => self.gauss_seidel_run(mdp, observer),
        }
    }

    fn jacobi(&self, mdp: &Mdp, observer: Observer<'_>) -> Result<Solution> {
        let n = mdp.n_states();
        let g = mdp.discount();
        let c = g / (1.0 - g);
        let mut v = self.initial_values.clone().unwrap_or_else(|| vec![0.0; n]);
        let mut w = vec![0.0; n];
        let mut pol = vec![0u32; n];
        let mut k = 0;
        let mut stop = StopControl::new(self.tolerance, self.max_iterations);
        let (termination, st) = loop {
            let st = sweep(mdp, &v, &mut w, &mut pol);
            k += 1;
            if !st.is_finite() {
                return Err(Error::NonFinite {
                    context: format!("value iteration, sweep {k}"),
                });
            }
            let slack = rounding_slack(mdp, &v, &w) / (1.0 - g);
            let (statistic, kappa) = match self.stopping {
                StoppingRule::Span => (st.span(), 4.0),
                StoppingRule::SupNorm => (st.sup_norm(), 2.0),
            };
            let bound = slack
                + match self.stopping {
                    StoppingRule::Span => 0.5 * c * statistic,
                    StoppingRule::SupNorm => c * statistic,
                };
            std::mem::swap(&mut v, &mut w); // v = T v_old, w = v_old
            let flow = observer(&Progress {
                iteration: k,
                residual: st.sup_norm(),
                bound,
            });
            if let Some(t) = stop.check_floor(k, bound, statistic, kappa * slack, flow) {
                break (t, st);
            }
        };
        // v = T v_{k-1} (w = v_{k-1}); MacQueen bounds from the last sweep.
        let slack = rounding_slack(mdp, &w, &v) / (1.0 - g);
        let lower: Vec<f64> = v.iter().map(|x| x + c * st.min_delta - slack).collect();
        let upper: Vec<f64> = v.iter().map(|x| x + c * st.max_delta + slack).collect();
        if self.stopping == StoppingRule::Span {
            let shift = 0.5 * c * (st.max_delta + st.min_delta);
            for x in &mut v {
                *x += shift;
            }
        }
        let bounds = certify_with_prior(mdp, &v, Some((&lower, &upper)))?;
        Ok(Solution::from_certificate("vi", v, k, termination, bounds))
    }

    fn gauss_seidel_run(&self, mdp: &Mdp, observer: Observer<'_>) -> Result<Solution> {
        let n = mdp.n_states();
        let g = mdp.discount();
        let c = g / (1.0 - g);
        let mut v = self.initial_values.clone().unwrap_or_else(|| vec![0.0; n]);
        let mut pol = vec![0u32; n];
        let mut k = 0;
        let mut stop = StopControl::new(self.tolerance, self.max_iterations);
        let mut change;
        let mut prev_norm;
        // The last MacQueen check when it gave the better bound: (T v, Δ stats, slack).
        let mut macqueen: Option<(Vec<f64>, SweepStats, f64)>;
        let termination = loop {
            prev_norm = crate::plan::bellman::sup_norm(&v);
            change = gauss_seidel_sweep(mdp, &mut v, &mut pol);
            k += 1;
            if !change.is_finite() {
                return Err(Error::NonFinite {
                    context: format!("Gauss–Seidel value iteration, sweep {k}"),
                });
            }
            let slack = gs_slack(mdp, &v, prev_norm) / (1.0 - g);
            let mut bound = c * change + slack;
            let (mut statistic, mut floor) = (change, 2.0 * slack);
            macqueen = None;
            if self.stopping == StoppingRule::Span && k % GS_CHECK_EVERY == 0 {
                // One Jacobi sweep at the Gauss–Seidel iterate: MacQueen's bounds put V* in
                // [T v + c·min Δ, T v + c·max Δ]; their midpoint is within c·sp(Δ)/2.
                let (_, tv, st) = greedy(mdp, &v);
                if !st.is_finite() {
                    return Err(Error::NonFinite {
                        context: format!("Gauss–Seidel value iteration, check at sweep {k}"),
                    });
                }
                let js = rounding_slack(mdp, &v, &tv) / (1.0 - g);
                let mid = 0.5 * c * st.span() + js;
                if mid < bound {
                    bound = mid;
                    statistic = st.span();
                    floor = 4.0 * js;
                }
                macqueen = Some((tv, st, js));
            }
            let flow = observer(&Progress {
                iteration: k,
                residual: change,
                bound,
            });
            let stopped = stop.check_floor(k, bound, statistic, floor, flow);
            if let Some(t) = stopped {
                if macqueen.as_ref().is_some_and(|m| {
                    0.5 * c * m.1.span() + m.2
                        > c * change + gs_slack(mdp, &v, prev_norm) / (1.0 - g)
                }) {
                    macqueen = None; // the Gauss–Seidel bound is the better one
                }
                break t;
            }
            // Go on from the midpoint of MacQueen's bounds: one Jacobi step plus the shift
            // that removes the constant part of the error (any start is valid for the sweeps).
            if let Some((tv, st, _)) = macqueen.take() {
                let shift = 0.5 * c * (st.max_delta + st.min_delta);
                for (x, t) in v.iter_mut().zip(&tv) {
                    *x = t + shift;
                }
            }
        };
        let (v, lower, upper) = match macqueen {
            Some((tv, st, js)) => {
                let lower: Vec<f64> = tv.iter().map(|x| x + c * st.min_delta - js).collect();
                let upper: Vec<f64> = tv.iter().map(|x| x + c * st.max_delta + js).collect();
                let shift = 0.5 * c * (st.max_delta + st.min_delta);
                let mid: Vec<f64> = tv.iter().map(|x| x + shift).collect();
                (mid, lower, upper)
            }
            None => {
                let slack = gs_slack(mdp, &v, prev_norm) / (1.0 - g);
                let lower: Vec<f64> = v.iter().map(|x| x - c * change - slack).collect();
                let upper: Vec<f64> = v.iter().map(|x| x + c * change + slack).collect();
                (v, lower, upper)
            }
        };
        let bounds = certify_with_prior(mdp, &v, Some((&lower, &upper)))?;
        Ok(Solution::from_certificate("gs", v, k, termination, bounds))
    }
}

/// Rounding allowance of a Gauss–Seidel sweep whose inputs had norm `prev_norm`.
fn gs_slack(mdp: &Mdp, v: &[f64], prev_norm: f64) -> f64 {
    let norm = crate::plan::bellman::sup_norm(v).max(prev_norm);
    crate::plan::certificate::backup_error(mdp, mdp.max_row_len(), norm)
}
