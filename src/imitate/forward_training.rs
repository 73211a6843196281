//! Forward training (Ross & Bagnell 2010, Thm 3.1; general form Ross, Gordon & Bagnell 2011,
//! Thm 2.2; docs/theory.md §2.2; `proofs/forward_training.md`).
//!
//! **Rule.** A non-stationary policy `π = (π_1, …, π_T)` trained one step at a time: `π_t` is
//! the classifier fitted on the distribution `d^t` of the roll-in `π_{1:t−1}` (exact: `d^t` by
//! forward DP, then `d^{t+1}` from `d^t` under the new `π_t`; sampled: `m` fresh roll-ins of
//! `t − 1` steps, one label each).
//!
//! **Bound.** With `ε := (1/T) Σ_t E_{s∼d^t_π}[e_{π_t}(s)]` on the learner's **own**
//! distribution and `u := max_{t,s,a} [Q^E_t(s,a) − V^E_t(s)]` over the states `π` reaches,
//! `J(π) ≤ J(π*) + uTε` (proof: the finite-horizon performance difference lemma with
//! `E_{a∼π_t}[A^E_t(s,a)] ≤ u·e_{π_t}(s)`). `u = 1` on IL3 (attained exactly), `u = T − 1` on
//! IL3′ (slope 2 in `T`).
//!
//! **Cost.** Exact: O(T·(nnz + S·A)) plus one evaluation. Sampled: O(m·T²) draws.
//!
//! ```
//! use apprentice::envs::imitation::recovery_chain;
//! use apprentice::imitate::{DeterministicExpert, ForwardTraining, ImitationProblem, TabularClassifier};
//! let il3 = recovery_chain(20, 0.01)?;
//! let problem = ImitationProblem::new(&il3.family.mdp, None)?;
//! // A classifier that errs with probability ε wherever it has data.
//! let out = ForwardTraining::default().with_classifier(TabularClassifier::controlled_error(vec![0.01, 0.01]))
//!     .run(&problem, &DeterministicExpert(il3.family.expert.clone()))?;
//! assert!((out.cost - 20.0 * 0.01).abs() < 1e-12);      // J − J* = Tε
//! assert!((out.bound - out.cost).abs() < 1e-12);         // = uTε with u = 1: attained
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::Rng;

use crate::error::Result;
use crate::mdp::NonStationaryPolicy;

use super::class_learner::PolicyClass;
use super::common::{propagate, roll_in, Data};
use super::expert::{Expert, ExpertTable};
use super::learner::{LabelledData, ObservationPolicy};
use super::problem::ImitationProblem;

/// Settings of forward training: `ForwardTraining::default()` and the `with_*` setters;
/// [`ForwardTraining::run`] checks them.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct ForwardTraining {
    /// The classifier fitted at every step.
    pub classifier: PolicyClass,
    /// Exact distributions or `m` sampled roll-ins per step.
    pub data: Data,
}

/// What forward training returns, with the terms of its bound.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ForwardOutcome {
    /// `π_t(a|o)` for steps `t = 1..T` (indices `0..T`).
    pub steps: Vec<ObservationPolicy>,
    /// The same as a non-stationary policy on states.
    pub policy: NonStationaryPolicy,
    /// `J(π)` (exact).
    pub cost: f64,
    /// `J(π*)` (exact).
    pub expert_cost: f64,
    /// Own-distribution errors `ε_t = E_{d^t_π}[e_{π_t}]`.
    pub epsilon_t: Vec<f64>,
    /// `ε = (1/T) Σ_t ε_t`.
    pub epsilon: f64,
    /// `u` over the states the learner reaches.
    pub u: f64,
    /// `J(π*) + uTε`.
    pub bound: f64,
    /// Expert labels used (0 for exact data).
    pub labels: usize,
    /// Expert answers the fit used: `labels` for sampled data; for exact data one per
    /// (step, state) with positive probability under the roll-in.
    pub expert_queries: usize,
    /// Whether the expert is deterministic (the bound assumes it).
    pub expert_deterministic: bool,
}

impl ForwardTraining {
    /// Sets the classifier fitted at every step.
    pub fn with_classifier(mut self, classifier: impl Into<PolicyClass>) -> Self {
        self.classifier = classifier.into();
        self
    }
    /// Uses `data`.
    pub fn with_data(mut self, data: Data) -> Self {
        self.data = data;
        self
    }
    /// Checks the settings (`episodes`); the classifier is checked against the problem's
    /// observation map by [`run`](Self::run).
    pub fn check(&self) -> Result<()> {
        self.data.check()
    }

    /// Runs forward training (it queries the expert on each step's roll-in distribution).
    pub fn run(&self, problem: &ImitationProblem, expert: &dyn Expert) -> Result<ForwardOutcome> {
        self.check()?;
        self.classifier.check(problem.observations())?;
        let expert = ExpertTable::new(problem, expert)?;
        let (mdp, map, horizon) = (problem.mdp(), problem.observations(), problem.horizon());
        let mut steps = Vec::with_capacity(horizon);
        let mut lifted = Vec::with_capacity(horizon);
        let mut labels = 0;
        let mut queries = 0;
        let mut rng = self.data.rng();
        let mut d = mdp.initial().to_vec();
        for t in 0..horizon {
            let mut data = LabelledData::empty(map);
            match self.data {
                Data::Exact => {
                    queries += d.iter().filter(|&&x| x != 0.0).count();
                    data.add_distribution(problem, &expert, t, &d, 1.0)
                }
                Data::Sampled { episodes, .. } => {
                    // Roll in with the steps trained so far (any policy for the steps after t:
                    // they are never used).
                    let partial = NonStationaryPolicy {
                        steps: lifted.clone(),
                    };
                    for _ in 0..episodes {
                        let s = roll_in(mdp, &partial, t, &mut rng);
                        let a = expert.sample(mdp, t, s, rng.random::<f64>());
                        data.add_example(map, s, a, 1.0 / episodes as f64);
                        labels += 1;
                    }
                }
            }
            let pi_t = self.classifier.fit(map, &data)?;
            let p = pi_t.lift();
            if matches!(self.data, Data::Exact) && t + 1 < horizon {
                d = propagate(mdp, &d, &p)?;
            }
            steps.push(pi_t);
            lifted.push(p);
        }
        let policy = NonStationaryPolicy { steps: lifted };
        let own = problem.distributions(&policy)?;
        let epsilon_t = expert.errors_on(problem, &policy, &own)?;
        let epsilon = epsilon_t.iter().sum::<f64>() / horizon as f64;
        let values = expert.values(problem)?;
        let u = values.max_advantage(mdp, Some(&own));
        let cost = problem.cost(&policy)?;
        Ok(ForwardOutcome {
            steps,
            cost,
            expert_cost: values.cost,
            epsilon_t,
            epsilon,
            u,
            bound: values.cost + u * horizon as f64 * epsilon,
            labels,
            expert_queries: if self.data == Data::Exact {
                queries
            } else {
                labels
            },
            expert_deterministic: expert.is_deterministic(),
            policy,
        })
    }
}
