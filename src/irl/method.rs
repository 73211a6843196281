//! The shape every IRL method shares: `fit(mdp, expert)` returning a [`LearnedReward`], a
//! policy and a [`Termination`], callable through one trait object.
//!
//! Each method keeps its own settings type and its own outcome (with the diagnostics only it
//! has); [`IrlMethod`] is the common view, so that a study can loop over methods. Every method
//! of the crate, called the same way (Ng & Russell's LP is given the expert's policy, which it
//! needs; the others the same demonstrations):
//!
//! ```
//! use apprentice::demos::Sampling;
//! use apprentice::envs::SlipperyGridworld;
//! use apprentice::irl::abbeel_ng::AbbeelNg;
//! use apprentice::irl::birl::PolicyWalk;
//! use apprentice::irl::maxent::MaxEnt;
//! use apprentice::irl::mce::MaxCausalEntropy;
//! use apprentice::irl::mlirl::{Horizon, Mlirl};
//! use apprentice::irl::mlirl_em::MlirlEm;
//! use apprentice::irl::mwal::Mwal;
//! use apprentice::irl::mwal_lp::Lpal;
//! use apprentice::irl::ng_russell::NgRussell;
//! use apprentice::irl::ng_russell_trajectories::NgRussellTrajectories;
//! use apprentice::irl::{ExpertData, IrlMethod};
//! use apprentice::plan::PolicyIteration;
//! use apprentice::Policy;
//!
//! let mdp = SlipperyGridworld::new(3).build()?;
//! let expert = Policy::Deterministic(PolicyIteration::default().solve(&mdp)?.policy);
//! let demos = Sampling::new(20, 6).with_seed(1).sample(&mdp, &expert)?;
//! let mlirl = Mlirl::default().with_horizon(Horizon::Finite(6)).with_restarts(1).with_l2(0.1);
//! let methods: Vec<(Box<dyn IrlMethod>, ExpertData)> = vec![
//!     (Box::new(NgRussell::default()), ExpertData::from(&expert)),
//!     (Box::new(NgRussellTrajectories::default()), ExpertData::from(&demos)),
//!     (Box::new(AbbeelNg::projection()), ExpertData::from(&demos)),
//!     (Box::new(AbbeelNg::max_margin()), ExpertData::from(&demos)),
//!     (Box::new(Mwal::default().with_max_iterations(20)), ExpertData::from(&demos)),
//!     (Box::new(Lpal::default()), ExpertData::from(&demos)),
//!     (Box::new(MaxEnt::default().with_horizon(6).with_l2(0.1)), ExpertData::from(&demos)),
//!     (Box::new(MaxCausalEntropy::default().with_l2(0.1)), ExpertData::from(&demos)),
//!     (Box::new(mlirl.clone()), ExpertData::from(&demos)),
//!     (Box::new(MlirlEm::new(2).with_mlirl(mlirl).with_max_iterations(3)), ExpertData::from(&demos)),
//!     (Box::new(PolicyWalk::default().with_samples(200).with_burn_in(0)), ExpertData::from(&demos)),
//! ];
//! for (method, data) in methods {
//!     let fit = method.fit_expert(&mdp, data)?;
//!     assert_eq!(fit.method, method.name());
//!     assert_eq!(fit.reward.row_rewards().len(), mdp.n_rows());
//!     fit.policy.check(&mdp)?;
//! }
//! # Ok::<(), apprentice::Error>(())
//! ```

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
