//! Howard's policy iteration and modified policy iteration (Puterman & Shin 1978).
//!
//! **PI** (docs/theory.md §1.5, `proofs/policy_iteration.md`): evaluate `π_k` exactly, switch each state
//! to a greedy action only where it is *strictly* better (by more than
//! `improvement_threshold · R_max/(1−γ)`, so rounding noise cannot cycle between tied actions),
//! stop when nothing switches. Monotone: `V^{π_{k+1}} ≥ T V^{π_k} ≥ V^{π_k}`. An iteration is an
//! improvement step that changes the policy; the final confirming evaluation is not counted.
//! Cost per iteration: one exact evaluation plus one sweep.
//!
//! **MPI** (docs/theory.md §1.6, `proofs/modified_policy_iteration.md`): `π_{k+1}` greedy w.r.t. `u_k`,
//! `u_{k+1} = T_{π_{k+1}}^m u_k`. From `u_0 = (min r/(1−γ))·1` (so `T u_0 ≥ u_0`) the iterates
//! satisfy `T^k u_0 ≤ u_k ≤ V^{π_k} ≤ V*`. `m = 1` is value iteration (bit for bit). It stops by
//! the same MacQueen/span rule as [`ValueIteration`](super::ValueIteration).
//!
//! ```
//! use apprentice::mdp::{Mdp, Rewards};
//! use apprentice::plan::PolicyIteration;
//! // State 0: action 0 stays (reward 0), action 1 moves to the absorbing state 1 (reward 1/step).
//! let mdp = Mdp::builder(2, 2)
//!     .transition(0, 0, 0, 1.0).transition(0, 1, 1, 1.0)
//!     .transition(1, 0, 1, 1.0).transition(1, 1, 1, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0, 1.0])).discount(0.9).build()?;
//! let sol = PolicyIteration::default().solve(&mdp)?;
//! assert_eq!(sol.policy[0], 1);
//! assert!((sol.values[0] - 9.0).abs() <= sol.bound + 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::bellman::{best_backup, policy_sweep, sweep};
use super::certificate::{certify, certify_with_prior, rounding_slack};
use super::evaluate::PolicyEvaluation;
use super::stopping::StopControl;
use super::value_iteration::StoppingRule;
use super::{Observer, Progress, Solution, Termination};
use crate::error::{
    check_limit, check_non_negative_finite, check_positive_finite, check_values_finite, Error,
    Result,
};
use crate::mdp::{Mdp, Policy};

/// Settings of Howard's policy iteration: `PolicyIteration::default().with_...`, checked by
/// [`PolicyIteration::check`] at the start of [`PolicyIteration::solve`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PolicyIteration {
    /// Starting policy (default: greedy for the immediate reward).
    pub initial_policy: Option<Vec<u32>>,
    /// How each policy is evaluated.
    pub evaluation: PolicyEvaluation,
    /// A switch needs an advantage above this times `R_max/(1−γ)`.
    pub improvement_threshold: f64,
    /// Optional limit on improvement steps (reported, never silent); `None` (the default)
    /// runs until the policy is stable.
    pub max_iterations: Option<usize>,
}

impl Default for PolicyIteration {
    fn default() -> Self {
        PolicyIteration {
            initial_policy: None,
            evaluation: PolicyEvaluation::default(),
            improvement_threshold: 1e-12,
            max_iterations: None,
        }
    }
}

/// The sequence of policies and values visited by policy iteration.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct PolicyIterationTrace {
    /// `π_0, π_1, …` (the last is the returned, stable policy).
    pub policies: Vec<Vec<u32>>,
    /// `V^{π_0}, V^{π_1}, …`.
    pub values: Vec<Vec<f64>>,
    /// Number of states switched at each improvement step.
    pub switched: Vec<usize>,
}

/// Policy greedy for the immediate reward (ties → lowest action).
pub fn myopic_policy(mdp: &Mdp) -> Vec<u32> {
    let r = mdp.rewards();
    (0..mdp.n_states())
        .map(|s| crate::mdp::policy::argmax(&r[mdp.rows_of(s)]) as u32)
        .collect()
}

/// One improvement step: switch `policy[s]` to the lowest greedy action w.r.t. `values` where
/// that is better than the current action by more than `threshold`. Returns the count switched.
pub fn improve(mdp: &Mdp, values: &[f64], policy: &mut [u32], threshold: f64) -> usize {
    let mut switched = 0;
    for (s, a) in policy.iter_mut().enumerate() {
        let (best, arg) = best_backup(mdp, s, values);
        let current = mdp.backup(mdp.row(s, *a as usize), values);
        if arg != *a && best > current + threshold {
            *a = arg;
            switched += 1;
        }
    }
    switched
}

impl PolicyIteration {
    /// Sets a limit on improvement steps (reported as
    /// [`Termination::MaxIterations`] when hit, with the certified bound of the last policy).
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = Some(n);
        self
    }

    /// Sets the starting policy (one action per state).
    pub fn with_initial_policy(mut self, policy: Vec<u32>) -> Self {
        self.initial_policy = Some(policy);
        self
    }
    /// Sets how each policy is evaluated.
    pub fn with_evaluation(mut self, evaluation: PolicyEvaluation) -> Self {
        self.evaluation = evaluation;
        self
    }
    /// Sets the improvement threshold (relative to `R_max/(1−γ)`).
    pub fn with_improvement_threshold(mut self, threshold: f64) -> Self {
        self.improvement_threshold = threshold;
        self
    }

    /// Checks the settings: the evaluation's, a finite non-negative `improvement_threshold`,
    /// `max_iterations` at least 1. The error names the field.
    pub fn check(&self) -> Result<()> {
        self.evaluation.check()?;
        check_non_negative_finite("improvement_threshold", self.improvement_threshold)?;
        check_limit("max_iterations", self.max_iterations)
    }

    /// Checks the settings against the model: discount below 1, a starting policy that fits.
    fn check_model(&self, mdp: &Mdp) -> Result<()> {
        super::require_discounted(mdp, "policy iteration")?;
        if let Some(p) = &self.initial_policy {
            Policy::Deterministic(p.clone()).check(mdp)?;
        }
        Ok(())
    }

    /// Runs policy iteration.
    pub fn solve(&self, mdp: &Mdp) -> Result<Solution> {
        Ok(self.solve_traced(mdp, &mut super::no_observer())?.0)
    }

    /// Runs policy iteration, reporting each improvement step to `observer` (its `bound` is
    /// infinite until the final certificate); keeps no trace.
    pub fn solve_observed(&self, mdp: &Mdp, observer: Observer<'_>) -> Result<Solution> {
        Ok(self.run(mdp, observer, false)?.0)
    }

    /// Runs policy iteration and also returns every policy and value function visited.
    pub fn solve_traced(
        &self,
        mdp: &Mdp,
        observer: Observer<'_>,
    ) -> Result<(Solution, PolicyIterationTrace)> {
        self.run(mdp, observer, true)
    }

    fn run(
        &self,
        mdp: &Mdp,
        observer: Observer<'_>,
        record: bool,
    ) -> Result<(Solution, PolicyIterationTrace)> {
        self.check()?;
        self.check_model(mdp)?;
        let g = mdp.discount();
        let threshold = self.improvement_threshold * mdp.reward_scale() / (1.0 - g);
        let mut policy = self
            .initial_policy
            .clone()
            .unwrap_or_else(|| myopic_policy(mdp));
        let mut trace = PolicyIterationTrace::default();
        let mut k = 0;
        let mut last = Vec::new();
        let termination = loop {
            let ev = self
                .evaluation
                .solve(mdp, &Policy::Deterministic(policy.clone()))?;
            if record {
                trace.policies.push(policy.clone());
                trace.values.push(ev.values.clone());
            }
            let switched = improve(mdp, &ev.values, &mut policy, threshold);
            if switched == 0 {
                last = ev.values;
                break Termination::PolicyStable;
            }
            if record {
                trace.switched.push(switched);
            }
            k += 1;
            let flow = observer(&Progress {
                iteration: k,
                residual: ev.residual,
                bound: f64::INFINITY,
            });
            if flow.is_break() {
                break Termination::Stopped;
            }
            if self.max_iterations.is_some_and(|m| k >= m) {
                break Termination::MaxIterations;
            }
        };
        let values = if termination == Termination::PolicyStable {
            last
        } else {
            let ev = self
                .evaluation
                .solve(mdp, &Policy::Deterministic(policy.clone()))?;
            if record {
                trace.policies.push(policy.clone());
                trace.values.push(ev.values.clone());
            }
            ev.values
        };
        let bounds = certify(mdp, &values)?;
        Ok((
            Solution::from_certificate("pi", values, k, termination, bounds),
            trace,
        ))
    }
}

/// Settings of modified policy iteration: `ModifiedPolicyIteration::default().with_...`,
/// checked by [`ModifiedPolicyIteration::check`] at the start of
/// [`ModifiedPolicyIteration::solve`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ModifiedPolicyIteration {
    /// Partial-evaluation sweeps per iteration (`m ≥ 1`; 1 is value iteration).
    pub sweeps: usize,
    /// Target for the certified `‖values − V*‖∞`.
    pub tolerance: f64,
    /// Stopping rule (as for value iteration).
    pub stopping: StoppingRule,
    /// Starting values (default `(min r/(1−γ))·1`, which makes the iterates monotone).
    pub initial_values: Option<Vec<f64>>,
    /// Optional iteration limit (reported, never silent); `None` (the default) runs until the
    /// tolerance is certified or the loop provably stalls.
    pub max_iterations: Option<usize>,
}

impl Default for ModifiedPolicyIteration {
    fn default() -> Self {
        ModifiedPolicyIteration {
            sweeps: 5,
            tolerance: 1e-8,
            stopping: StoppingRule::Span,
            initial_values: None,
            max_iterations: None,
        }
    }
}

/// Iterates of modified policy iteration, for the theory tests.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct MpiTrace {
    /// `u_0, u_1, …`.
    pub values: Vec<Vec<f64>>,
    /// `π_1, π_2, …` (greedy w.r.t. `u_0, u_1, …`).
    pub policies: Vec<Vec<u32>>,
}

impl ModifiedPolicyIteration {
    /// Sets the tolerance.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }
    /// Sets an iteration limit (reported as [`Termination::MaxIterations`] when hit).
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = Some(n);
        self
    }

    /// Sets the partial-evaluation sweeps per iteration (`m ≥ 1`).
    pub fn with_sweeps(mut self, sweeps: usize) -> Self {
        self.sweeps = sweeps;
        self
    }
    /// Sets the stopping rule.
    pub fn with_stopping(mut self, rule: StoppingRule) -> Self {
        self.stopping = rule;
        self
    }
    /// Sets the starting values (one per state).
    pub fn with_initial_values(mut self, values: Vec<f64>) -> Self {
        self.initial_values = Some(values);
        self
    }

    /// Checks the settings: a positive finite `tolerance`, `sweeps` and `max_iterations` at
    /// least 1, finite `initial_values`. The error names the field.
    pub fn check(&self) -> Result<()> {
        check_positive_finite("tolerance", self.tolerance)?;
        if self.sweeps == 0 {
            return Err(Error::setting("sweeps", "must be at least 1"));
        }
        check_limit("max_iterations", self.max_iterations)?;
        check_values_finite(self.initial_values.as_deref(), "initial values")
    }

    /// Checks the settings against the model: discount below 1, one starting value per state.
    fn check_model(&self, mdp: &Mdp) -> Result<()> {
        super::check_discounted_start(
            mdp,
            "modified policy iteration",
            self.initial_values.as_deref(),
        )
    }

    /// Runs modified policy iteration.
    pub fn solve(&self, mdp: &Mdp) -> Result<Solution> {
        Ok(self.run(mdp, &mut super::no_observer(), false)?.0)
    }

    /// Runs modified policy iteration, reporting each iteration to `observer` (no trace).
    pub fn solve_observed(&self, mdp: &Mdp, observer: Observer<'_>) -> Result<Solution> {
        Ok(self.run(mdp, observer, false)?.0)
    }

    /// Runs modified policy iteration, recording every iterate.
    pub fn solve_traced(&self, mdp: &Mdp, observer: Observer<'_>) -> Result<(Solution, MpiTrace)> {
        self.run(mdp, observer, true)
    }

    fn run(&self, mdp: &Mdp, observer: Observer<'_>, record: bool) -> Result<(Solution, MpiTrace)> {
        self.check()?;
        self.check_model(mdp)?;
        let n = mdp.n_states();
        let g = mdp.discount();
        let c = g / (1.0 - g);
        let rmin = mdp.rewards().iter().copied().fold(f64::INFINITY, f64::min);
        let mut u = self
            .initial_values
            .clone()
            .unwrap_or_else(|| vec![rmin / (1.0 - g); n]);
        let mut w = vec![0.0; n];
        let mut pol = vec![0u32; n];
        let mut trace = MpiTrace::default();
        let mut k = 0;
        let mut stop = StopControl::new(self.tolerance, self.max_iterations);
        let (termination, st) = loop {
            if record {
                trace.values.push(u.clone());
            }
            let st = sweep(mdp, &u, &mut w, &mut pol); // w = T u = T_π u
            k += 1;
            if record {
                trace.policies.push(pol.clone());
            }
            if !st.is_finite() {
                return Err(Error::NonFinite {
                    context: format!("modified policy iteration, iteration {k}"),
                });
            }
            let slack = rounding_slack(mdp, &u, &w) / (1.0 - g);
            let (statistic, kappa) = match self.stopping {
                StoppingRule::Span => (st.span(), 4.0),
                StoppingRule::SupNorm => (st.sup_norm(), 2.0),
            };
            let bound = slack
                + match self.stopping {
                    StoppingRule::Span => 0.5 * c * statistic,
                    StoppingRule::SupNorm => c * statistic,
                };
            std::mem::swap(&mut u, &mut w);
            let flow = observer(&Progress {
                iteration: k,
                residual: st.sup_norm(),
                bound,
            });
            // Each iteration is `sweeps` backups, each adding rounding error: the floor scales.
            let floor = kappa * self.sweeps as f64 * slack;
            if let Some(t) = stop.check_floor(k, bound, statistic, floor, flow) {
                break (t, st);
            }
            for _ in 1..self.sweeps {
                policy_sweep(mdp, &pol, &u, &mut w);
                std::mem::swap(&mut u, &mut w);
            }
        };
        // u = T u_{k-1} and w = u_{k-1} (the loop breaks right after the swap); the last
        // sweep's MacQueen bounds hold around u.
        let slack = rounding_slack(mdp, &w, &u) / (1.0 - g);
        let lower: Vec<f64> = u.iter().map(|x| x + c * st.min_delta - slack).collect();
        let upper: Vec<f64> = u.iter().map(|x| x + c * st.max_delta + slack).collect();
        if self.stopping == StoppingRule::Span {
            let shift = 0.5 * c * (st.max_delta + st.min_delta);
            for x in &mut u {
                *x += shift;
            }
        }
        let bounds = certify_with_prior(mdp, &u, Some((&lower, &upper)))?;
        Ok((
            Solution::from_certificate("mpi", u, k, termination, bounds),
            trace,
        ))
    }
}
