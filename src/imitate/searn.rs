//! SEARN, search-based structured prediction (Daumé, Langford & Marcu 2009; docs/theory.md §2.4;
//! `proofs/smile_searn.md`).
//!
//! **Rule.** `h_0 = π*` (the reference policy). At iteration `n = 1..N`, cost-sensitive examples
//! are built on the roll-in distribution of the current policy `h_{n−1}`: at step `t` in state
//! `s`, action `a` costs `c_t(s,a) = Q^{h_{n−1}}_t(s,a) − min_{a'} Q^{h_{n−1}}_t(s,a')`, the
//! cost-to-go of taking `a` and then rolling out `h_{n−1}`. Exact: `d^t_{h_{n−1}}` and
//! `Q^{h_{n−1}}_t` by DP; sampled: `m` trajectories, each at a uniformly drawn step `t`, with one
//! roll-out per action. The new classifier `h'_n` minimises the aggregated cost per observation
//! (`argmin_a Σ_{t,s: o(s)=o} d^t(s) c_t(s,a)/T`, ties → lowest action), and
//! `h_n = βh'_n + (1−β)h_{n−1}`, a **per-step** stochastic mixture. By induction (D),
//! `h_N = (1−β)^N π* + Σ_{j=1}^N β(1−β)^{N−j} h'_j` (the newest classifier weighs most, unlike
//! SMILe). The output drops the reference policy and renormalises (weights
//! `β(1−β)^{N−j}/(1 − (1−β)^N)`).
//!
//! **Guarantee** (O): the paper reports, with `β = 1/T³` and `2T³ ln T` iterations,
//! `L(h_last) ≤ L(π_ref) + 2Tℓ_avg ln T + (1 + ln T)c_max/T`; only the mechanics (weights) and
//! qualitative behaviour are tested.
//!
//! **Cost.** Exact: `N` × O(T·(nnz + S·A)). Sampled: O(N·m·A·T) draws.
//!
//! ```
//! use apprentice::envs::imitation::recovery_chain;
//! use apprentice::imitate::{DeterministicExpert, ImitationProblem, Searn};
//! let il3 = recovery_chain(6, 0.1)?;
//! let problem = ImitationProblem::new(&il3.family.mdp, None)?;
//! let out = Searn::default().with_beta(0.5).with_max_iterations(2)
//!     .run(&problem, &DeterministicExpert(il3.family.expert.clone()))?;
//! assert_eq!(out.weights, vec![0.25, 0.5]);      // β(1−β)^{N−j}
//! assert_eq!(out.expert_weight, 0.25);           // (1−β)^N
//! assert!(out.cost.abs() < 1e-12);               // the expert is cost-optimal here
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::error::{Error, Result};
use crate::mdp::Policy;

use super::aggregation::LinearLoss;
use super::common::{
    check_iterations, check_probability, mixed_and_costed, mixture_output, roll_in, roll_out, Data,
    MixingOutcome,
};
use super::expert::{Expert, ExpertTable};
use super::learner::{ObservationPolicy, Unlabelled};
use super::problem::ImitationProblem;
use rand::Rng;

/// Settings of SEARN: `Searn::default()` and the `with_*` setters; [`Searn::run`] checks them.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Searn {
    /// Mixing rate `β ∈ (0, 1]`.
    pub beta: f64,
    /// Iterations `N ≥ 1` (all run: no early stop).
    pub max_iterations: usize,
    /// The classifier's answer where it has no data.
    pub unlabelled: Unlabelled,
    /// Exact or sampled data.
    pub data: Data,
}

impl Default for Searn {
    /// `β = 0.1`, `N = 10`, uniform where unvisited, exact data.
    fn default() -> Self {
        Searn {
            beta: 0.1,
            max_iterations: 10,
            unlabelled: Unlabelled::Uniform,
            data: Data::Exact,
        }
    }
}

impl Searn {
    /// Sets the mixing rate `β ∈ (0, 1]`.
    pub fn with_beta(mut self, beta: f64) -> Self {
        self.beta = beta;
        self
    }
    /// Sets the number of iterations `N ≥ 1`.
    pub fn with_max_iterations(mut self, iterations: usize) -> Self {
        self.max_iterations = iterations;
        self
    }
    /// Sets the classifier's answer where it has no data ([`Unlabelled`]).
    pub fn with_unlabelled(mut self, unlabelled: Unlabelled) -> Self {
        self.unlabelled = unlabelled;
        self
    }
    /// Sets exact or sampled data ([`Data`]).
    pub fn with_data(mut self, data: Data) -> Self {
        self.data = data;
        self
    }

    /// Checks the settings (`beta` in (0, 1], `max_iterations`, `episodes`); the `unlabelled`
    /// action is checked against the problem's observation map by [`run`](Self::run).
    pub fn check(&self) -> Result<()> {
        check_probability("beta", self.beta)?;
        if self.beta == 0.0 {
            return Err(Error::setting(
                "beta",
                "must be positive (β = 0 never mixes)",
            ));
        }
        check_iterations(self.max_iterations)?;
        self.data.check()
    }

    /// Runs SEARN (it rolls out the current mixture of the reference policy and the learners).
    pub fn run(&self, problem: &ImitationProblem, expert: &dyn Expert) -> Result<MixingOutcome> {
        self.run_observed(problem, expert, &mut |_, _| {})
    }

    /// [`run`](Self::run), calling `progress(n, N)` after iteration `n`. Refuses a number of
    /// iterations whose stored learners exceed the memory budget.
    pub fn run_observed(
        &self,
        problem: &ImitationProblem,
        expert: &dyn Expert,
        progress: &mut dyn FnMut(usize, usize),
    ) -> Result<MixingOutcome> {
        self.check()?;
        super::learner::TabularClassifier::majority()
            .with_unlabelled(self.unlabelled)
            .check(problem.observations())?;
        super::common::check_rounds_memory(problem, self.max_iterations)?;
        let expert = ExpertTable::new(problem, expert)?;
        let (mdp, map, horizon) = (problem.mdp(), problem.observations(), problem.horizon());
        let beta = self.beta;
        let mut rng = self.data.rng();
        let mut learners: Vec<ObservationPolicy> = Vec::new();
        let mut weights: Vec<f64> = Vec::new();
        let mut expert_weight = 1.0;
        let mut mixture_costs = Vec::with_capacity(self.max_iterations + 1);
        let mut rollouts = 0;
        for round in 1..=self.max_iterations {
            let learner = if learners.is_empty() {
                Policy::uniform(mdp)
            } else {
                let total: f64 = weights.iter().sum();
                let w: Vec<f64> = weights.iter().map(|w| w / total).collect();
                ObservationPolicy::mixture(&learners, &w)?.lift()
            };
            let current = mixed_and_costed(
                problem,
                &expert,
                expert_weight,
                &learner,
                &mut mixture_costs,
            )?;
            let mut loss = LinearLoss::zero(map);
            match self.data {
                Data::Exact => {
                    let q = problem.q_costs(&current)?;
                    let d = problem.distributions(&current)?;
                    for (q_t, d_t) in q.iter().zip(&d.states) {
                        for (s, &ds) in d_t.iter().enumerate() {
                            if ds == 0.0 {
                                continue;
                            }
                            let w = ds / horizon as f64;
                            let qs = &q_t[mdp.rows_of(s)];
                            let best = qs.iter().copied().fold(f64::INFINITY, f64::min);
                            let o = map.observation(s);
                            loss.weights[o] += w;
                            for (a, &qa) in qs.iter().enumerate() {
                                loss.costs[map.row(s, a)] += w * (qa - best);
                            }
                        }
                    }
                }
                Data::Sampled { episodes, .. } => {
                    let mut q_hat = vec![0.0; mdp.max_actions()];
                    for _ in 0..episodes {
                        let t = rng.random_range(0..horizon);
                        let s = roll_in(mdp, &current, t, &mut rng);
                        let k = mdp.n_actions(s);
                        for (a, q) in q_hat[..k].iter_mut().enumerate() {
                            *q = roll_out(problem, &current, t, s, a, &mut rng);
                            rollouts += 1;
                        }
                        let best = q_hat[..k].iter().copied().fold(f64::INFINITY, f64::min);
                        let o = map.observation(s);
                        loss.weights[o] += 1.0 / episodes as f64;
                        for (a, &qa) in q_hat[..k].iter().enumerate() {
                            loss.costs[map.row(s, a)] += (qa - best) / episodes as f64;
                        }
                    }
                }
            }
            learners.push(cost_sensitive_fit(map, &loss, self.unlabelled)?);
            for w in weights.iter_mut() {
                *w *= 1.0 - beta;
            }
            weights.push(beta);
            expert_weight *= 1.0 - beta;
            progress(round, self.max_iterations);
        }
        let total: f64 = weights.iter().sum();
        let normalised_weights: Vec<f64> = weights.iter().map(|w| w / total).collect();
        mixture_output(
            problem,
            &expert,
            learners,
            weights,
            normalised_weights.clone(),
            &normalised_weights,
            expert_weight,
            mixture_costs,
            (0, 0, rollouts),
        )
    }
}

/// The cost-sensitive tabular classifier: per observation with data, the action of least
/// aggregated cost (ties → lowest); elsewhere the `unvisited` rule.
pub(crate) fn cost_sensitive_fit(
    map: &super::problem::ObservationMap,
    loss: &LinearLoss,
    unvisited: Unlabelled,
) -> Result<ObservationPolicy> {
    let best = loss.minimiser(map);
    let mut probs = vec![0.0; map.n_rows()];
    for o in 0..map.n_observations() {
        let rows = map.rows_of(o);
        let k = rows.len();
        let out = &mut probs[rows];
        if loss.weights[o] > 0.0 {
            out[best[o] as usize] = 1.0;
        } else {
            match unvisited {
                Unlabelled::Uniform => out.fill(1.0 / k as f64),
                Unlabelled::Action(a) => out[a as usize] = 1.0,
            }
        }
    }
    ObservationPolicy::new(map, probs)
}
