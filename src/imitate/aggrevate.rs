//! AggreVaTe, aggregate values to imitate (Ross & Bagnell 2014, arXiv:1406.5979; docs/theory.md §2.6;
//! `proofs/aggrevate.md`).
//!
//! **Rule.** For `i = 1..N`: roll in `π_i = β_i π* + (1 − β_i) π̂_i` up to a uniformly drawn step
//! `t`, take an exploration action `a` at `s_t`, then let the expert act until `T`; the observed
//! cost estimates `Q^E_t(s_t, a)`. The round's loss is the cost-sensitive
//! `ℓ_i(π) = E_{t∼U, s∼d^t_{π_i}} E_{a∼π}[Q^E_t(s, a)] = Σ_{o,a} c_i(o,a) π(a|o)`, fed to an online
//! learner (Follow-the-Leader = aggregation, or any [`PolicyLearner`]). Exact:
//! `c_i(o,a) = (1/T) Σ_t Σ_{s: o(s)=o} d^t_{π_i}(s) Q^E_t(s,a)` with `Q^E` by backward DP.
//! Sampled: `m` episodes per round, each at a uniform step `t`; [`Exploration::AllActions`] rolls
//! out every action once (`c += Q̂(a)/m`), [`Exploration::Uniform`] one uniformly drawn action,
//! importance-weighted (`c += K·Q̂(a)/m`, unbiased for the same loss).
//!
//! **Bound** (exact form (D), `β_i ≡ 0`): by the performance difference lemma,
//! `(1/N) Σ_i J(π̂_i) − J(π*) = T·ε_regret + T·min_π (1/N) Σ_i E_{t,s∼d^t_{π̂_i}}[Q^E_t(s,π) − V^E_t(s)]
//! ≤ T(ε_regret + ε_class)`, where `ε_class = min_π (1/N) Σ_i E[Q^E_t(s,π) − min_a Q^E_t(s,a)]`;
//! an identity when `V^E = min_a Q^E` on the visited states (IL5). With `β_i > 0` add
//! `(2T A_max/N) Σ_i min(1, Tβ_i)`, `A_max = max |A^E|`. The middle term can be negative when the
//! expert is suboptimal: AggreVaTe can beat the expert.
//!
//! The bound is on the uniform per-episode mixture's cost `(1/N) Σ_i J(π̂_i)`
//! ([`AggrevateOutcome::mixture_cost`]), hence on the best iterate; the returned policy
//! ([`AggrevateOutcome::output`]) is chosen on validation and, with sampled validation, may cost
//! more. Every term is computed from the **exact** losses `ℓ_i` of the played iterates (forward
//! DP on the known model), also in the sampled variant, where the learner is fed the sampled
//! losses `ℓ̂_i`: the identity above holds for any sequence `π̂_i`, however it was chosen, so
//! the bound is then still a true statement. (Mixing the two — the sampled `min_π Σ ℓ̂_i` with
//! the exact `Σ min_q_i` — is no bound at all: with one episode per round it gave
//! `bound = −651` against `J = 714` on the navigation maze.) The learner's regret on what it
//! saw is [`AggrevateOutcome::online_regret`].
//!
//! **Returns** every iterate, the best on validation, the uniform per-episode mixture and
//! `π̂_{N+1}` (trained on every round; [`AggrevateOutcome::output`] picks among all `N + 1`).
//!
//! **Cost.** Per round: one streamed forward pass (two when `β_i > 0`, which also give `J(π̂_i)`),
//! O(T·(nnz + S·A)), plus `Q^E` once (O(T·rows) memory). Sampled: O(m·A·T) draws per round.
//!
//! ```
//! use apprentice::envs::imitation::aliased_cliff_edge;
//! use apprentice::imitate::{Aggrevate, DeterministicExpert, DataAggregation, ImitationProblem};
//! let il5 = aliased_cliff_edge(20, 0.05, 0.1)?;
//! let problem = ImitationProblem::new(&il5.family.mdp, None)?
//!     .with_observation_map(il5.family.observation.clone())?;
//! let out = Aggrevate::default().run(
//!     &problem,
//!     &DeterministicExpert(il5.family.expert.clone()),
//!     &mut DataAggregation::default(),
//! )?;
//! assert!((out.iterates[out.best].cost - 1.9).abs() < 1e-9);  // J = T(1 − p)c_A
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::Rng;

use crate::error::Result;

use super::aggregation::{LinearLoss, PolicyLearner};
use super::common::{roll_in, roll_out, Data};
use super::expert::{Expert, ExpertTable};
use super::interactive::{
    best_on_validation, interactive_outcome, interactive_settings, mean, output, play_rounds,
    uniform_mixture, BetaSchedule, FinalPolicy, Run, Settings,
};
use super::learner::ObservationPolicy;
use super::problem::ImitationProblem;

/// The exploration action of the sampled variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Exploration {
    /// Roll out every action once at the drawn state.
    #[default]
    AllActions,
    /// One uniformly drawn action, importance-weighted by the number of actions.
    Uniform,
}

/// Settings of AggreVaTe: `Aggrevate::default()` and the `with_*` setters; [`Aggrevate::run`]
/// checks them ([`Aggrevate::check`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Aggrevate {
    /// Rounds `N ≥ 1` (all played: no early stop).
    pub max_iterations: usize,
    /// The β schedule.
    pub beta: BetaSchedule,
    /// Exact or sampled data.
    pub data: Data,
    /// Exploration in the sampled variant.
    pub exploration: Exploration,
    /// Episodes per iterate for validation in the sampled variant (`≥ 1`).
    pub validation_episodes: usize,
}

impl Default for Aggrevate {
    /// `N = 10`, `β ≡ 0` (the exact identity's setting), exact data.
    fn default() -> Self {
        Aggrevate {
            max_iterations: 10,
            beta: BetaSchedule::Constant { beta: 0.0 },
            data: Data::Exact,
            exploration: Exploration::AllActions,
            validation_episodes: 100,
        }
    }
}

/// One AggreVaTe round.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AggrevateIterate {
    /// `π̂_i`.
    pub policy: ObservationPolicy,
    /// `β_i`.
    pub beta: f64,
    /// `J(π̂_i)` (exact).
    pub cost: f64,
    /// The validation estimate of `J(π̂_i)` (equal to `cost` for exact data).
    pub validation_cost: f64,
    /// The round's loss `c_i` as fed to the learner.
    pub loss: LinearLoss,
    /// `ℓ_i(π̂_i)`.
    pub online_loss: f64,
    /// `(1/T) Σ_t E_{d^t_{π_i}}[min_a Q^E_t(s, a)]` (exact).
    pub min_q: f64,
    /// `(1/T) Σ_t E_{d^t_{π_i}}[V^E_t(s)]` (exact).
    pub expert_value: f64,
    /// `‖d_{π_i} − d_{π̂_i}‖₁` (exact).
    pub shift: f64,
}

/// What AggreVaTe returns, with the terms of its bound.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct AggrevateOutcome {
    /// Every iterate.
    pub iterates: Vec<AggrevateIterate>,
    /// Index of the best iterate on validation.
    pub best: usize,
    /// `π̂_{N+1}`, trained on every round's data.
    pub last: FinalPolicy,
    /// `(1/N) Σ_i J(π̂_i)`, the uniform per-episode mixture.
    pub mixture_cost: f64,
    /// `J(π*)`.
    pub expert_cost: f64,
    /// `ε_regret = (1/N)[Σ_i ℓ_i(π̂_i) − min_π Σ_i ℓ_i(π)]` on the exact losses (module docs).
    pub epsilon_regret: f64,
    /// The same regret on the losses fed to the learner (sampled `ℓ̂_i` in the sampled variant;
    /// equal to `epsilon_regret` for exact data).
    pub online_regret: f64,
    /// `ε_class = (1/N)[min_π Σ_i ℓ_i(π) − Σ_i min_q_i]`.
    pub epsilon_class: f64,
    /// `(1/N)[min_π Σ_i ℓ_i(π) − Σ_i expert_value_i]`, the identity's middle term (≤ ε_class).
    pub class_gap: f64,
    /// `A_max = max_{t,s,a} |A^E_t(s,a)|`.
    pub advantage_max: f64,
    /// `(2T A_max/N) Σ_i min(1, Tβ_i)` (0 when `β ≡ 0`).
    pub mixing_term: f64,
    /// `J(π*) + T(ε_regret + ε_class) + mixing_term`, an upper bound on `mixture_cost`.
    pub bound: f64,
    /// The learner's name.
    pub learner: &'static str,
    /// Expert roll-outs performed (0 for exact data).
    pub rollouts: usize,
}

interactive_outcome!(AggrevateOutcome);
interactive_settings!(Aggrevate, AggrevateOutcome);

impl Aggrevate {
    /// Sets the exploration of the sampled variant ([`Exploration`]).
    pub fn with_exploration(mut self, exploration: Exploration) -> Self {
        self.exploration = exploration;
        self
    }

    /// The rounds of a checked run.
    fn play(&self, run: Run<'_>) -> Result<AggrevateOutcome> {
        let Run {
            problem,
            expert,
            learner,
            progress,
        } = run;
        let expert = ExpertTable::new(problem, expert)?;
        let (mdp, map, horizon) = (problem.mdp(), problem.observations(), problem.horizon());
        let values = expert.values(problem)?;
        let mut rollouts = 0;
        let scale = 1.0 / horizon as f64;
        let exact = self.data == Data::Exact;
        let settings = self.settings();
        let rounds = play_rounds(
            problem,
            &expert,
            learner,
            settings,
            |round, loss, rng| {
                let (mut min_q, mut expert_value) = (0.0, 0.0);
                // The exact loss of the round, kept beside the sampled one (module docs).
                let mut exact_loss = (!exact).then(|| LinearLoss::zero(map));
                let (shift, cost) = round.distributions(
                    problem,
                    |t, d| {
                        for (s, &ds) in d.iter().enumerate() {
                            if ds == 0.0 {
                                continue;
                            }
                            let w = scale * ds;
                            let qs = &values.q[t][mdp.rows_of(s)];
                            min_q += w * qs.iter().copied().fold(f64::INFINITY, f64::min);
                            expert_value += w * values.v[t][s];
                            let target = match exact_loss.as_mut() {
                                Some(e) => e,
                                None => &mut *loss,
                            };
                            let o = map.observation(s);
                            target.weights[o] += w;
                            for (a, &q) in qs.iter().enumerate() {
                                target.costs[map.row(s, a)] += w * q;
                            }
                        }
                    },
                    |_, _| {},
                )?;
                if let Data::Sampled { episodes, .. } = self.data {
                    let m = episodes as f64;
                    let mixture = round.mixture();
                    for _ in 0..episodes {
                        let t = rng.random_range(0..horizon);
                        let s = roll_in(mdp, mixture, t, rng);
                        let k = mdp.n_actions(s);
                        let o = map.observation(s);
                        loss.weights[o] += 1.0 / m;
                        match self.exploration {
                            Exploration::AllActions => {
                                for a in 0..k {
                                    let q = roll_out(problem, &expert, t, s, a, rng);
                                    loss.costs[map.row(s, a)] += q / m;
                                    rollouts += 1;
                                }
                            }
                            Exploration::Uniform => {
                                let a = rng.random_range(0..k);
                                let q = roll_out(problem, &expert, t, s, a, rng);
                                loss.costs[map.row(s, a)] += k as f64 * q / m;
                                rollouts += 1;
                            }
                        }
                    }
                }
                Ok((shift, cost, (min_q, expert_value, exact_loss)))
            },
            progress,
        )?;
        let mut exact_losses = Vec::with_capacity(rounds.played.len());
        let iterates: Vec<AggrevateIterate> = rounds
            .played
            .into_iter()
            .map(|mut p| {
                exact_losses.push(p.extra.2.take());
                p
            })
            .map(|p| AggrevateIterate {
                policy: p.policy,
                beta: p.beta,
                cost: p.cost,
                validation_cost: p.validation_cost,
                loss: p.loss,
                online_loss: p.online_loss,
                min_q: p.extra.0,
                expert_value: p.extra.1,
                shift: p.shift,
            })
            .collect();
        let (total, last) = (rounds.total, rounds.last);
        let n = self.max_iterations as f64;
        let t = horizon as f64;
        let online_best = total.minimum(map);
        let online_regret =
            (iterates.iter().map(|it| it.online_loss).sum::<f64>() - online_best) / n;
        // Exact losses: the fed ones for exact data, the kept ones otherwise.
        let (best_fixed, epsilon_regret) = if exact {
            (online_best, online_regret)
        } else {
            let mut exact_total = LinearLoss::zero(map);
            let mut played = 0.0;
            for (it, e) in iterates.iter().zip(&exact_losses) {
                let e = e.as_ref().expect("kept for sampled data");
                exact_total.add(e);
                played += e.value(&it.policy);
            }
            let best = exact_total.minimum(map);
            (best, (played - best) / n)
        };
        let epsilon_class = (best_fixed - iterates.iter().map(|it| it.min_q).sum::<f64>()) / n;
        let class_gap = (best_fixed - iterates.iter().map(|it| it.expert_value).sum::<f64>()) / n;
        let mut advantage_max = 0.0f64;
        for k in 0..horizon {
            for s in 0..mdp.n_states() {
                for row in mdp.rows_of(s) {
                    advantage_max = advantage_max.max((values.q[k][row] - values.v[k][s]).abs());
                }
            }
        }
        let mixing_term = 2.0 * t * advantage_max / n
            * iterates
                .iter()
                .map(|it| (t * it.beta).min(1.0))
                .sum::<f64>();
        let validation: Vec<f64> = iterates.iter().map(|it| it.validation_cost).collect();
        let best = best_on_validation(&validation);
        let mixture_cost = mean(iterates.iter().map(|it| it.cost), self.max_iterations);
        Ok(AggrevateOutcome {
            best,
            last,
            mixture_cost,
            expert_cost: values.cost,
            epsilon_regret,
            online_regret,
            epsilon_class,
            class_gap,
            advantage_max,
            mixing_term,
            bound: values.cost + t * (epsilon_regret + epsilon_class) + mixing_term,
            learner: learner.name(),
            rollouts,
            iterates,
        })
    }
}
