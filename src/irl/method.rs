//! The shape every IRL method shares: `fit(mdp, expert)` returning a [`LearnedReward`], a
//! policy and a [`Termination`], callable through one trait object.
//!
//! Each method keeps its own settings type and its own outcome (with the diagnostics only it
//! has); [`IrlMethod`] is the common view, so that a study can loop over methods.

use crate::error::Result;
use crate::mdp::{Mdp, Policy};

use super::{ExpertData, LearnedReward};

/// Why an IRL method stopped. Written to files in kebab-case (`"converged"`, `"solved"`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Termination {
    /// The method's own convergence test passed (margin ≤ ε, gradient norm ≤ tolerance,
    /// relative change ≤ tolerance).
    Converged,
    /// A direct method (a linear or conic program) returned an optimal solution.
    Solved,
    /// A fixed budget was spent as asked (MWAL's `T` rounds, an MCMC run's samples): the
    /// method's guarantee is stated for that budget.
    Completed,
    /// The iteration limit was reached before the convergence test passed.
    MaxIterations,
    /// The evaluation limit of the inner optimiser was reached first.
    MaxEvaluations,
    /// No step improved the objective (the optimiser cannot make progress in f64).
    NoProgress,
    /// The observer asked to stop.
    Stopped,
    /// An iterative method's step found no policy it had not already found, so the next step
    /// would repeat the last (Ng–Russell's trajectory variant).
    NoNewPolicy,
}

impl Termination {
    /// The kebab-case name written to files.
    pub fn as_str(self) -> &'static str {
        match self {
            Termination::Converged => "converged",
            Termination::Solved => "solved",
            Termination::Completed => "completed",
            Termination::MaxIterations => "max-iterations",
            Termination::MaxEvaluations => "max-evaluations",
            Termination::NoProgress => "no-progress",
            Termination::Stopped => "stopped",
            Termination::NoNewPolicy => "no-new-policy",
        }
    }
}

impl From<crate::optim::OptimTermination> for Termination {
    fn from(t: crate::optim::OptimTermination) -> Self {
        use crate::optim::OptimTermination as O;
        match t {
            O::GradientTolerance => Termination::Converged,
            O::MaxIterations => Termination::MaxIterations,
            O::MaxEvaluations => Termination::MaxEvaluations,
            O::NoProgress => Termination::NoProgress,
        }
    }
}

/// What every IRL method returns, whatever its own diagnostics.
#[derive(Debug, Clone)]
pub struct IrlFit {
    /// The method's name as written to files (`"ng-russell"`, `"mce"`, ...).
    pub method: &'static str,
    /// The learned reward.
    pub reward: LearnedReward,
    /// The policy the method returns with it (optimal, soft-optimal or the posterior's, as the
    /// method defines; for the apprenticeship methods that return a mixture, its stationarised
    /// Markov policy — the same occupancy on a discounted model — whose full mixture is in
    /// their own outcome).
    pub policy: Policy,
    /// Why it stopped.
    pub termination: Termination,
    /// Iterations (rounds, optimiser steps or MCMC steps, as the method counts them).
    pub iterations: usize,
}

/// The common view of an IRL method's settings: fit a reward to an expert.
pub trait IrlMethod {
    /// The method's name as written to files.
    fn name(&self) -> &'static str;
    /// Fits the method on `mdp` to `expert` and returns the common part of its outcome.
    fn fit_expert(&self, mdp: &Mdp, expert: ExpertData<'_>) -> Result<IrlFit>;
}
