//! Behaviour cloning (Ross & Bagnell 2010, Thm 2.1; docs/theory.md §2.1; `proofs/behaviour_cloning.md`).
//!
//! **Rule.** Fit the classifier once, on the expert's own state distribution
//! `d_{π*} = (1/T) Σ_t d^t_{π*}` labelled by the expert: exactly (the distributions by forward
//! DP, every state weighted by its probability) or from `m` sampled expert trajectories
//! (`T·m` labels, each weighted `1/(mT)`, the label drawn from `E_t(·|s_t)`).
//!
//! **Label budget** ([`BehaviourCloning::with_label_budget`], sampled data only): instead of
//! `m` full-length episodes, expert episodes are drawn until exactly `B` expert queries have
//! been made, one per visited state, an episode ending at a terminal state (every action costs
//! 0 and stays, e.g. the navigation goal), at a provable cycle, or at `T`; the last episode is
//! truncated to fit (the accounting of DAgger's label budget, [`crate::imitate::dagger`]). An
//! expert trajectory of length `L` thus costs `L` labels; each label is weighted `1/(mT)` with `m` the
//! number of episodes drawn, and the `episodes` of [`Data::Sampled`] is not used.
//! With [`LabelCost::PerDistinctState`] ([`BehaviourCloning::with_label_cost`]) the expert's
//! answers are memoised for the run: only the first query at a state is charged, episodes are
//! drawn until `B` distinct states are labelled or none is left to reach, and the data keep
//! every answered `(state, label)` pair as before.
//!
//! **Bound** (refined form, (D)): with `ε_t := E_{s∼d^t_{π*}}[e_π̂(s)]` (steps `t = 1..T`) and
//! `ε = (1/T) Σ_t ε_t`, for any cost `C ∈ [0, 1]` and a deterministic expert,
//! `J(π̂) ≤ J(π*) + Σ_{t=1}^T (T − t + 1) ε_t ≤ J(π*) + T²ε`.
//! The outcome reports both right-hand sides with the exact `ε_t`. Attained exactly on IL1
//! ([`crate::envs::imitation::start_cliff`]); quadratic in `T` on IL2 while `Tε ≪ 1`.
//!
//! **Cost.** Exact: O(T·nnz) for the expert's distributions plus O(T·S·A) for the labels and
//! the evaluation. Sampled: O(m·T) draws.
//!
//! ```
//! use apprentice::envs::imitation::start_cliff;
//! use apprentice::imitate::{BehaviourCloning, DeterministicExpert, ImitationProblem};
//! let il1 = start_cliff(10, 0.01)?;
//! let problem = ImitationProblem::new(&il1.family.mdp, None)?;
//! let out = BehaviourCloning::default()
//!     .fit(&problem, &DeterministicExpert(il1.family.expert.clone()))?;
//! // The tabular class is realisable here: BC copies the expert on its distribution.
//! assert_eq!(out.epsilon, 0.0);
//! assert!(out.cost <= out.refined_bound + 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::demos::Demonstrations;
use crate::error::Result;
use crate::mdp::NonStationaryPolicy;
use crate::measure::occupancy::FiniteHorizonOccupancy;

use super::class_learner::PolicyClass;
use super::common::{
    check_budget_setting, check_label_budget, sample_episode, sample_trajectory, Data, LabelCost,
    Memo,
};
use super::expert::{Expert, ExpertTable};
use super::learner::{LabelledData, ObservationPolicy};
use super::problem::ImitationProblem;

/// Settings of behaviour cloning: `BehaviourCloning::default()` and the `with_*` setters;
/// [`BehaviourCloning::fit`] checks them.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct BehaviourCloning {
    /// The classifier (default: 0-1 majority, uniform where unvisited).
    pub classifier: PolicyClass,
    /// Exact distributions or sampled expert trajectories.
    pub data: Data,
    /// Expert queries in all (sampled data only; `None`: `episodes` full-length episodes).
    pub label_budget: Option<usize>,
    /// What the label budget charges (default: every query, [`LabelCost::PerVisit`]).
    pub label_cost: LabelCost,
}

/// What behaviour cloning returns, with the terms of its bound.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BcOutcome {
    /// The learned policy `π̂(a|o)`.
    pub policy: ObservationPolicy,
    /// `J(π̂)` (exact).
    pub cost: f64,
    /// `J(π*)` (exact).
    pub expert_cost: f64,
    /// `ε_t = E_{d^t_{π*}}[e_π̂]`, steps `t = 1..T` at indices `0..T` (exact).
    pub epsilon_t: Vec<f64>,
    /// `ε = (1/T) Σ_t ε_t`.
    pub epsilon: f64,
    /// `J(π*) + Σ_t (T − t + 1) ε_t`.
    pub refined_bound: f64,
    /// `J(π*) + T²ε`.
    pub bound: f64,
    /// Expert labels used (0 for exact data): the charged queries under a label budget.
    pub labels: usize,
    /// Expert answers the fit used: `labels` for sampled data; for exact data one per
    /// (step, state) with positive probability under the expert, where the exact data set
    /// reads the expert's action distribution.
    pub expert_queries: usize,
    /// Expert answers in the data (`(state, label)` pairs): `labels` unless queries are
    /// memoised ([`LabelCost::PerDistinctState`]), when revisits are answered free.
    pub visits: usize,
    /// Whether the expert is deterministic (the bound assumes it).
    pub expert_deterministic: bool,
}

impl BehaviourCloning {
    /// Sets the classifier (default: 0-1 majority, uniform where unlabelled).
    pub fn with_classifier(mut self, classifier: impl Into<PolicyClass>) -> Self {
        self.classifier = classifier.into();
        self
    }
    /// Sets what the label budget charges ([`LabelCost`]); memoised queries need a
    /// deterministic stationary expert (checked by [`BehaviourCloning::fit`]).
    pub fn with_label_cost(mut self, cost: LabelCost) -> Self {
        self.label_cost = cost;
        self
    }
    /// Spends exactly `labels` expert queries on sampled expert episodes that end at a
    /// terminal state, a provable cycle or `T` (module docs); needs sampled data.
    pub fn with_label_budget(mut self, labels: usize) -> Self {
        self.label_budget = Some(labels);
        self
    }
    /// Uses `data`.
    pub fn with_data(mut self, data: Data) -> Self {
        self.data = data;
        self
    }

    /// Checks the settings (`episodes`; a `label_budget` needs sampled data and at least one
    /// label). What depends on the problem (the classifier against its observation map, a start
    /// distribution not entirely on terminal states) is checked by [`fit`](Self::fit).
    pub fn check(&self) -> Result<()> {
        self.data.check()?;
        if let Some(b) = self.label_budget {
            check_budget_setting(&self.data, b, 1)?;
        }
        Ok(())
    }

    /// Runs behaviour cloning: fits the classifier once on the expert's state distribution.
    pub fn fit(&self, problem: &ImitationProblem, expert: &dyn Expert) -> Result<BcOutcome> {
        self.check()?;
        if let Some(b) = self.label_budget {
            check_label_budget(problem, &self.data, b, 1)?;
        }
        self.classifier.check(problem.observations())?;
        let expert = ExpertTable::new(problem, expert)?;
        self.label_cost.check(&expert)?;
        let horizon = problem.horizon();
        let mdp = problem.mdp();
        let map = problem.observations();
        let expert_policy = expert.policy();
        let expert_d = problem.distributions(&expert_policy)?;
        let mut data = LabelledData::empty(map);
        let mut labels = 0;
        let mut queries = 0;
        let mut visits = 0;
        match self.data {
            Data::Exact => {
                for t in 0..horizon {
                    queries += expert_d.states[t].iter().filter(|&&x| x != 0.0).count();
                    data.add_distribution(
                        problem,
                        &expert,
                        t,
                        &expert_d.states[t],
                        1.0 / horizon as f64,
                    );
                }
            }
            Data::Sampled { .. } if self.label_budget.is_some() => {
                let budget = self.label_budget.unwrap_or(0);
                let terminal = check_label_budget(problem, &self.data, budget, 1)?;
                let mut rng = self.data.rng();
                let mut seen = vec![(0u64, 0usize); mdp.n_states()];
                let mut examples = Vec::with_capacity(budget);
                let mut memo = (self.label_cost == LabelCost::PerDistinctState).then(|| {
                    let mut memo = Memo::new(mdp.n_states());
                    memo.reach(mdp, expert.step(0), &terminal, horizon);
                    memo
                });
                let mut m = 0u64;
                while labels < budget && memo.as_ref().is_none_or(|m| m.remaining > 0) {
                    m += 1;
                    labels += sample_episode(
                        mdp,
                        &expert_policy,
                        expert.is_stationary(),
                        &terminal,
                        budget - labels,
                        horizon,
                        &mut seen,
                        m,
                        memo.as_mut(),
                        &mut rng,
                        |t, s, rng| {
                            let a = expert.sample(mdp, t, s, rand::Rng::random::<f64>(rng));
                            examples.push((s, a));
                        },
                    );
                }
                let w = 1.0 / (m as f64 * horizon as f64);
                visits = examples.len();
                for (s, a) in examples {
                    data.add_example(map, s, a, w);
                }
            }
            Data::Sampled { episodes, .. } => {
                let mut rng = self.data.rng();
                let w = 1.0 / (episodes * horizon) as f64;
                for _ in 0..episodes {
                    sample_trajectory(mdp, &expert_policy, horizon, &mut rng, |t, s, rng| {
                        let a = expert.sample(mdp, t, s, rand::Rng::random::<f64>(rng));
                        data.add_example(map, s, a, w);
                        labels += 1;
                        visits += 1;
                    });
                }
            }
        }
        let queries = if self.data == Data::Exact {
            queries
        } else {
            labels
        };
        self.finish(
            problem,
            &expert,
            &expert_policy,
            &expert_d,
            &data,
            (labels, queries, visits),
        )
    }

    /// Behaviour cloning from a user's demonstrations: the classifier is fitted on every acted
    /// pair `(s_t, a_t)` with `t < T` (each weighted `1/(mT)` for `m` trajectories, the
    /// weighting of sampled expert labels), and the result is evaluated against `reference`, a
    /// deterministic expert for the bound (e.g. the model's optimal policy): `J(π*)`, `ε_t` and
    /// both bounds are the reference's, for which Theorem 2.1 holds whatever data `π̂` was fitted
    /// on. `labels` and `visits` count the demonstrated pairs used; `expert_queries` is 0 (the
    /// reference is evaluated, never asked for training labels). The `data` and label-budget
    /// settings are not used. Errors: demonstrations that do not fit the model
    /// ([`Demonstrations::validate`]), a classifier that does not fit the observation map.
    ///
    /// ```
    /// use apprentice::demos::Demonstrations;
    /// use apprentice::envs::imitation::start_cliff;
    /// use apprentice::imitate::{BehaviourCloning, DeterministicExpert, ImitationProblem};
    /// let il1 = start_cliff(3, 0.1)?;
    /// let problem = ImitationProblem::new(&il1.family.mdp, None)?;
    /// let expert = DeterministicExpert(il1.family.expert.clone());
    /// // One demonstration that acts as the expert at every step.
    /// let demos = apprentice::demos::Sampling::new(1, 3).with_seed(0)
    ///     .sample(problem.mdp(), &apprentice::Policy::Deterministic(expert.0.clone()))?;
    /// let out = BehaviourCloning::default().fit_demonstrations(&problem, &demos, &expert)?;
    /// assert_eq!(out.labels, 3);
    /// assert!(out.cost <= out.refined_bound + 1e-12);
    /// # Ok::<(), apprentice::Error>(())
    /// ```
    pub fn fit_demonstrations(
        &self,
        problem: &ImitationProblem,
        demos: &Demonstrations,
        reference: &dyn Expert,
    ) -> Result<BcOutcome> {
        self.classifier.check(problem.observations())?;
        demos.validate(problem.mdp())?;
        let expert = ExpertTable::new(problem, reference)?;
        let map = problem.observations();
        let horizon = problem.horizon();
        let w = 1.0 / (demos.n_trajectories() * horizon) as f64;
        let mut data = LabelledData::empty(map);
        let mut pairs = 0;
        for traj in demos.trajectories() {
            for (s, a) in traj.pairs().take(horizon) {
                data.add_example(map, s as usize, a as usize, w);
                pairs += 1;
            }
        }
        let expert_policy = expert.policy();
        let expert_d = problem.distributions(&expert_policy)?;
        self.finish(
            problem,
            &expert,
            &expert_policy,
            &expert_d,
            &data,
            (pairs, 0, pairs),
        )
    }

    /// Fits the classifier on `data` and evaluates it against the expert: `(labels,
    /// expert_queries, visits)` are reported as given.
    fn finish(
        &self,
        problem: &ImitationProblem,
        expert: &ExpertTable,
        expert_policy: &NonStationaryPolicy,
        expert_d: &FiniteHorizonOccupancy,
        data: &LabelledData,
        (labels, expert_queries, visits): (usize, usize, usize),
    ) -> Result<BcOutcome> {
        let horizon = problem.horizon();
        let policy = self.classifier.fit(problem.observations(), data)?;
        let lifted = problem.repeat(&policy.lift())?;
        let cost = problem.cost(&lifted)?;
        let expert_cost = problem.cost(expert_policy)?;
        let epsilon_t = expert.errors_on(problem, &lifted, expert_d)?;
        let epsilon = epsilon_t.iter().sum::<f64>() / horizon as f64;
        let refined: f64 = epsilon_t
            .iter()
            .enumerate()
            .map(|(k, e)| (horizon - k) as f64 * e)
            .sum();
        let t = horizon as f64;
        Ok(BcOutcome {
            policy,
            cost,
            expert_cost,
            epsilon_t,
            epsilon,
            refined_bound: expert_cost + refined,
            bound: expert_cost + t * t * epsilon,
            labels,
            expert_queries,
            visits,
            expert_deterministic: expert.is_deterministic(),
        })
    }
}
