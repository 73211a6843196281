//! Solvers on a known [`Mdp`](crate::mdp::Mdp). Each returns its answer with the evidence:
//! iterations, residual, a proven bound on `‖values − V*‖∞`, MacQueen lower/upper bounds on
//! `V*`, and why it stopped.
//!
//! Every discounted solver finishes with [`certify`]: one Bellman sweep at the returned values
//! whose MacQueen bounds (docs/theory.md §1.4) prove the reported bound, independently of how the values
//! were found. A bound is never taken from the iteration history alone.

pub mod bellman;
pub mod certificate;
pub mod evaluate;
pub mod exact;
pub mod finite_horizon;
pub mod linear;
pub mod lp;
pub mod policy_iteration;
pub mod soft;
pub mod stopping;
pub mod value_iteration;

pub use certificate::{certify, certify_policy, Bounds, PolicyBounds};
pub use evaluate::{evaluate_policy, q_from_v, Evaluation, PolicyEvaluation};
pub use exact::{ExactCertificate, ExactError, ExactOutcome};
pub use finite_horizon::{
    evaluate_finite_horizon, evaluate_stationary_finite_horizon, BackwardInduction,
    FiniteHorizonEvaluation, FiniteHorizonSolution,
};
pub use linear::LinearSolver;
pub use lp::{LinearProgramming, LpBackend, LpOutcome};
pub use policy_iteration::{ModifiedPolicyIteration, PolicyIteration};
pub use soft::{SoftFiniteHorizon, SoftFiniteHorizonSolution, SoftSolution, SoftValueIteration};
pub use value_iteration::{StoppingRule, Sweep, ValueIteration};

use std::ops::ControlFlow;

/// Why an iterative solver stopped.
///
/// Written to files in kebab-case (`"converged"`, `"policy-stable"`, `"direct"`,
/// `"max-iterations"`, `"stalled"`, `"stopped"`); the snake_case spellings of older files
/// (`"policy_stable"`, `"max_iterations"`) are still read.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Termination {
    /// The requested tolerance is certified.
    Converged,
    /// Policy iteration found a policy no strict improvement can change.
    #[serde(alias = "policy_stable")]
    PolicyStable,
    /// A direct (non-iterative) method finished.
    Direct,
    /// The iteration limit was reached before the tolerance: the bound is still valid but
    /// larger than requested.
    #[serde(alias = "max_iterations")]
    MaxIterations,
    /// The bound stopped improving while the residual was already within what floating-point
    /// rounding alone can sustain (`proofs/value_iteration_error.md` §"Stalls"): the bound is
    /// valid but larger than requested, and more iterations cannot be proven to reduce it.
    Stalled,
    /// The observer asked to stop.
    Stopped,
}

/// What a solver reports to an observer after each iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Progress {
    /// Iterations done so far.
    pub iteration: usize,
    /// Current `‖T v − v‖∞` (or the method's own residual).
    pub residual: f64,
    /// Current proven bound on `‖v − V*‖∞` (may be infinite when unknown).
    pub bound: f64,
}

impl Termination {
    /// The kebab-case name written to files (`"max-iterations"`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Termination::Converged => "converged",
            Termination::PolicyStable => "policy-stable",
            Termination::Direct => "direct",
            Termination::MaxIterations => "max-iterations",
            Termination::Stalled => "stalled",
            Termination::Stopped => "stopped",
        }
    }
}

/// An observer of long loops: returning `ControlFlow::Break(())` stops the solver early; the
/// outcome then says [`Termination::Stopped`] and still carries a valid bound.
pub type Observer<'a> = &'a mut dyn FnMut(&Progress) -> ControlFlow<()>;

/// A planning answer with its evidence.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Solution {
    /// Short name of the method ("vi", "gs", "pi", "mpi", "lp", ...).
    pub method: &'static str,
    /// Value estimate per state.
    pub values: Vec<f64>,
    /// Greedy action per state w.r.t. `values` (ties → lowest index).
    pub policy: Vec<u32>,
    /// Iterations (sweeps, improvement steps, solver iterations: see the method).
    pub iterations: usize,
    /// Proven `‖values − V*‖∞ ≤ bound`.
    pub bound: f64,
    /// Proven `‖V* − V^policy‖∞ ≤ policy_loss_bound` for the returned greedy policy.
    pub policy_loss_bound: f64,
    /// Proven lower bound on `V*` per state.
    pub lower: Vec<f64>,
    /// Proven upper bound on `V*` per state.
    pub upper: Vec<f64>,
    /// `‖T values − values‖∞`.
    pub residual: f64,
    /// Why the solver stopped.
    pub termination: Termination,
}

impl Solution {
    /// The greedy policy as the crate's [`Policy`](crate::Policy) (the field `policy` holds its
    /// action per state).
    pub fn to_policy(&self) -> crate::Policy {
        crate::Policy::Deterministic(self.policy.clone())
    }

    /// A solution of values found elsewhere (a soft or finite-horizon solve, a file), with a
    /// proven `bound` on their error: `lower`/`upper` are `values ∓ bound`; `iterations` 0,
    /// `policy_loss_bound` and `residual` infinite (unknown) until the caller sets them.
    pub fn from_values(
        method: &'static str,
        values: Vec<f64>,
        policy: Vec<u32>,
        bound: f64,
        termination: Termination,
    ) -> Solution {
        Solution {
            method,
            lower: values.iter().map(|v| v - bound).collect(),
            upper: values.iter().map(|v| v + bound).collect(),
            values,
            policy,
            iterations: 0,
            bound,
            policy_loss_bound: f64::INFINITY,
            residual: f64::INFINITY,
            termination,
        }
    }

    pub(crate) fn from_certificate(
        method: &'static str,
        values: Vec<f64>,
        iterations: usize,
        termination: Termination,
        bounds: Bounds,
    ) -> Solution {
        Solution {
            method,
            values,
            policy: bounds.policy,
            iterations,
            bound: bounds.bound,
            policy_loss_bound: bounds.policy_loss_bound,
            lower: bounds.lower,
            upper: bounds.upper,
            residual: bounds.residual,
            termination,
        }
    }
}

pub(crate) fn no_observer() -> impl FnMut(&Progress) -> ControlFlow<()> {
    |_| ControlFlow::Continue(())
}

/// A tolerance: a positive finite number (the error names the field).
pub(crate) use crate::error::check_positive_finite as check_tolerance;

/// The model checks of a discounted iterative planner: discount below 1 and, when given, one
/// starting value per state (setting `initial_values`).
pub(crate) fn check_discounted_start(
    mdp: &crate::Mdp,
    method: &'static str,
    initial_values: Option<&[f64]>,
) -> crate::Result<()> {
    require_discounted(mdp, method)?;
    crate::error::check_values_length("initial_values", initial_values, mdp.n_states())
}

pub(crate) fn require_discounted(mdp: &crate::Mdp, method: &'static str) -> crate::Result<()> {
    if mdp.discount() >= 1.0 {
        return Err(crate::Error::Unsupported(format!(
            "{method} needs a discount below 1; this model has discount {} with horizon {:?} (use finite-horizon backward induction)",
            mdp.discount(),
            mdp.horizon()
        )));
    }
    Ok(())
}

pub use crate::budget::check_budget;

/// `a × b × c` bytes, saturating (for budget estimates).
pub(crate) fn bytes3(a: usize, b: usize, c: usize) -> u64 {
    (a as u64).saturating_mul(b as u64).saturating_mul(c as u64)
}
