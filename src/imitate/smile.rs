//! SMILe, stochastic mixing iterative learning (Ross & Bagnell 2010; docs/theory.md §2.3;
//! `proofs/smile_searn.md`).
//!
//! **Rule.** `π_0 = π*`. At iteration `n = 1..N`, `π̂_n` is the classifier fitted on the state
//! distribution `d_{π_{n−1}} = (1/T) Σ_t d^t_{π_{n−1}}` labelled by the expert (exact, or `m`
//! sampled trajectories of `π_{n−1}`), and `π_n = π_{n−1} + α(1−α)^{n−1}(π̂_n − π_0)`, a
//! **per-step** stochastic mixture. By induction (D),
//! `π_N = (1−α)^N π* + Σ_{j=1}^N α(1−α)^{j−1} π̂_j`, whose weights sum to 1. The output drops the
//! expert and renormalises: `π̃_N = (π_N − (1−α)^N π_0)/(1 − (1−α)^N)`, with weights
//! `α(1−α)^{j−1}/(1 − (1−α)^N)`; it is a stationary policy over observations.
//!
//! **Guarantee** (O): with `α = O(1/T²)` and `N = O(T² log T)`, near-linear regret in `T` and
//! `ε` for a class of problems; the constants are not reproduced, so only the weights (exact)
//! and the qualitative slope are tested.
//!
//! **Cost.** `N` × (one forward DP, one fit, one evaluation): O(N·T·(nnz + S·A)).
//!
//! ```
//! use apprentice::envs::imitation::uniform_cliff;
//! use apprentice::imitate::{DeterministicExpert, ImitationProblem, Smile};
//! let il2 = uniform_cliff(8, 0.01)?;
//! let problem = ImitationProblem::new(&il2.family.mdp, None)?;
//! let out = Smile::default().with_alpha(0.5).with_max_iterations(3)
//!     .run(&problem, &DeterministicExpert(il2.family.expert.clone()))?;
//! assert!((out.expert_weight - 0.125).abs() < 1e-15);          // (1 − α)^N
//! let w: Vec<f64> = out.weights.clone();
//! assert!((w[0] - 0.5).abs() < 1e-15 && (w[2] - 0.125).abs() < 1e-15); // α(1−α)^{j−1}
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::error::{Error, Result};
use crate::mdp::Policy;

use super::class_learner::PolicyClass;
use super::common::{
    check_iterations, mixed_and_costed, mixture_output, sample_trajectory, Data, MixingOutcome,
};
use super::expert::{Expert, ExpertTable};
use super::learner::{LabelledData, ObservationPolicy};
use super::problem::ImitationProblem;

/// Settings of SMILe: `Smile::default()` and the `with_*` setters; [`Smile::run`] checks them.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Smile {
    /// Mixing rate `α ∈ (0, 1]`.
    pub alpha: f64,
    /// Iterations `N ≥ 1` (all run: no early stop).
    pub max_iterations: usize,
    /// The classifier fitted at every iteration.
    pub classifier: PolicyClass,
    /// Exact or sampled data.
    pub data: Data,
}

impl Default for Smile {
    /// `α = 0.1`, `N = 10`, majority classifier, exact data.
    fn default() -> Self {
        Smile {
            alpha: 0.1,
            max_iterations: 10,
            classifier: PolicyClass::default(),
            data: Data::Exact,
        }
    }
}

impl Smile {
    /// Sets the mixing rate `α ∈ (0, 1]`.
    pub fn with_alpha(mut self, alpha: f64) -> Self {
        self.alpha = alpha;
        self
    }
    /// Sets the number of iterations `N ≥ 1`.
    pub fn with_max_iterations(mut self, iterations: usize) -> Self {
        self.max_iterations = iterations;
        self
    }
    /// Sets the classifier fitted at every iteration.
    pub fn with_classifier(mut self, classifier: impl Into<PolicyClass>) -> Self {
        self.classifier = classifier.into();
        self
    }
    /// Sets exact or sampled data ([`Data`]).
    pub fn with_data(mut self, data: Data) -> Self {
        self.data = data;
        self
    }

    /// Checks the settings (`alpha`, `max_iterations`, `episodes`); the classifier is checked
    /// against the problem's observation map by [`run`](Self::run).
    pub fn check(&self) -> Result<()> {
        if !(self.alpha.is_finite() && self.alpha > 0.0 && self.alpha <= 1.0) {
            return Err(Error::setting(
                "alpha",
                format!("must be in (0, 1], got {}", self.alpha),
            ));
        }
        check_iterations(self.max_iterations)?;
        self.data.check()
    }

    /// Runs SMILe (it queries the expert on the distribution of every mixture it builds).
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
        self.classifier.check(problem.observations())?;
        super::common::check_rounds_memory(problem, self.max_iterations)?;
        let expert = ExpertTable::new(problem, expert)?;
        let (mdp, map, horizon) = (problem.mdp(), problem.observations(), problem.horizon());
        let alpha = self.alpha;
        let mut rng = self.data.rng();
        let mut learners: Vec<ObservationPolicy> = Vec::new();
        let mut weights: Vec<f64> = Vec::new();
        let mut mixture_costs = Vec::with_capacity(self.max_iterations + 1);
        let mut labels = 0;
        let mut queries = 0;
        let mut pi_tilde: Option<Policy> = None;
        for n in 1..=self.max_iterations {
            // π_{n−1} = (1−α)^{n−1} π* + (1 − (1−α)^{n−1}) π̃_{n−1}.
            let expert_w = (1.0 - alpha).powi(n as i32 - 1);
            let learner = pi_tilde.clone().unwrap_or_else(|| Policy::uniform(mdp));
            let current =
                mixed_and_costed(problem, &expert, expert_w, &learner, &mut mixture_costs)?;
            let mut data = LabelledData::empty(map);
            match self.data {
                Data::Exact => {
                    let d = problem.distributions(&current)?;
                    for t in 0..horizon {
                        queries += d.states[t].iter().filter(|&&x| x != 0.0).count();
                        data.add_distribution(
                            problem,
                            &expert,
                            t,
                            &d.states[t],
                            1.0 / horizon as f64,
                        );
                    }
                }
                Data::Sampled { episodes, .. } => {
                    let w = 1.0 / (episodes * horizon) as f64;
                    for _ in 0..episodes {
                        sample_trajectory(mdp, &current, horizon, &mut rng, |t, s, rng| {
                            let a = expert.sample(mdp, t, s, rand::Rng::random::<f64>(rng));
                            data.add_example(map, s, a, w);
                            labels += 1;
                        });
                    }
                }
            }
            learners.push(self.classifier.fit(map, &data)?);
            weights.push(alpha * (1.0 - alpha).powi(n as i32 - 1));
            let total: f64 = weights.iter().sum();
            let normalised: Vec<f64> = weights.iter().map(|w| w / total).collect();
            pi_tilde = Some(ObservationPolicy::mixture(&learners, &normalised)?.lift());
            progress(n, self.max_iterations);
        }
        let expert_weight = (1.0 - alpha).powi(self.max_iterations as i32);
        let total = 1.0 - expert_weight;
        let normalised_weights: Vec<f64> = weights.iter().map(|w| w / total).collect();
        // The weights sum to 1 − (1−α)^N up to rounding; renormalise by their computed sum.
        let sum: f64 = normalised_weights.iter().sum();
        let exact_weights: Vec<f64> = normalised_weights.iter().map(|w| w / sum).collect();
        let queries = if self.data == Data::Exact {
            queries
        } else {
            labels
        };
        mixture_output(
            problem,
            &expert,
            learners,
            weights,
            normalised_weights,
            &exact_weights,
            expert_weight,
            mixture_costs,
            (labels, queries, 0),
        )
    }
}
