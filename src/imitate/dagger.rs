//! DAgger, dataset aggregation (Ross, Gordon & Bagnell 2011, arXiv:1011.0686; docs/theory.md §2.5;
//! `proofs/dagger.md`).
//!
//! **Rule.** `π̂_1` is the learner's initial policy. For `i = 1..N`: execute the per-step mixture
//! `π_i = β_i π* + (1 − β_i) π̂_i`; label the states it visits with the expert; feed the round's
//! loss `ℓ_i(π) = E_{s∼d_{π_i}}[e_π(s)]` (with `d = (1/T) Σ_t d^t`) to an online learner, whose
//! next decision is `π̂_{i+1}`. For the tabular class the loss is linear,
//! `ℓ_i(π) = Σ_{o,a} c_i(o,a) π(a|o)` with `c_i(o,a) = (1/T) Σ_t Σ_{s: o(s)=o} d^t_{π_i}(s)
//! (1 − E_t(a|s))` (exact: forward DP; sampled: `m` trajectories of `π_i`, one expert label per
//! visited state, each weighted `1/(mT)`). Aggregation (training on `D ← D ∪ D_i`) is
//! Follow-the-Leader ([`DataAggregation`](super::DataAggregation)); any [`PolicyLearner`] can
//! be plugged in. β schedules: [`BetaSchedule`].
//!
//! **Label budget** ([`Dagger::label_budget`], sampled data only): `B` expert queries in all,
//! round `i` getting `b_i = ⌊B/N⌋` (plus one for the first `B mod N` rounds). In each round
//! episodes of `π_i` are drawn until exactly `b_i` queries, one per visited state; an episode
//! ends at a terminal state (every action costs 0 and stays, e.g. the navigation goal), at a
//! provable cycle (stationary `π_i`, a repeated state reached by deterministic steps only: the
//! rest of the episode repeats states already labelled in it, and a deterministic expert would
//! give the same labels again) or at `T`; the round's last episode is truncated to fit. Each
//! label is weighted `1/(m_i T)` with `m_i` the round's episodes, and the `episodes` of
//! [`Data::Sampled`] is not used. Behaviour cloning has the same accounting
//! ([`crate::imitate::BehaviourCloning::with_label_budget`]), so equal `B` means equal expert
//! queries. With [`Dagger::label_cost`] = [`LabelCost::PerDistinctState`] the expert's answers
//! are memoised for the whole run (all rounds): a query at a state labelled in any earlier
//! episode or round is answered free (and its pair kept in the data), so `b_i` counts the new
//! states labelled in round `i`; a round ends early when `π_i` can reach no unlabelled state (its
//! unspent share is not carried over). Needs a deterministic stationary expert.
//!
//! **Bound** (Theorem 4.1, infinite samples; `ℓ_max = 1` for the 0-1 loss): with
//! `ε_N = min_π (1/N) Σ_i ℓ_i(π)`, `γ_N = (1/N)[Σ_i ℓ_i(π̂_i) − min_π Σ_i ℓ_i(π)]` and
//! `n_β = max{n ≤ N : β_n > 1/T}`,
//! `min_i E_{d_{π̂_i}}[e_{π̂_i}] ≤ (1/N) Σ_i E_{d_{π̂_i}}[e_{π̂_i}] ≤ ε_N + γ_N +
//! (2ℓ_max/N)[n_β + T Σ_{i>n_β} β_i]`, the middle term being also the loss of the uniform
//! per-episode mixture; through Lemma 4.1 `‖d_{π_i} − d_{π̂_i}‖₁ ≤ 2(1 − (1−β_i)^{T−1})`. With the
//! forward-training theorem (Theorem 3.2): `J(π̂) ≤ J(π*) + uT·[that right-hand side]` for the
//! best iterate and for the uniform mixture. The outcome carries every term.
//!
//! **Returns** every iterate, the best on validation (exact `J`, or `validation_episodes`
//! sampled episodes per iterate in the sampled variant), the uniform per-episode mixture
//! (one iterate drawn per episode: its `J` is the mean of the iterates') and `π̂_{N+1}`
//! ([`FinalPolicy`], trained on all `N` rounds); [`DaggerOutcome::output`] is the best on
//! validation among `π̂_1..π̂_{N+1}`. Without `π̂_{N+1}` the last round's labels would train no
//! returned policy (with few rounds, a large share of the labels: `docs/navigation.md`).
//!
//! **Cost.** Per iteration: one streamed forward pass (two when `β_i > 0`) that also gives the
//! loss, the own-distribution errors and `J(π̂_i)`, O(T·(nnz + S·A)) time and O(S + S·A) memory
//! when the expert is stationary (one policy table for all steps; see the `interactive` module
//! of `src/imitate`); sampled: O(m·T) draws more. Setup: one backward DP for `J(π*)` and `u`.
//!
//! ```
//! use apprentice::envs::imitation::oscillator;
//! use apprentice::imitate::{Dagger, DeterministicExpert, DataAggregation, ImitationProblem};
//! let il4 = oscillator(20)?;
//! let problem = ImitationProblem::new(&il4.family.mdp, None)?
//!     .with_observation_map(il4.family.observation.clone())?;
//! let out = Dagger::default().with_max_iterations(40).run(
//!     &problem,
//!     &DeterministicExpert(il4.family.expert.clone()),
//!     &mut DataAggregation::default(),
//! )?;
//! // FTL oscillates between q = 1 and q = 0: its average regret does not vanish.
//! assert!(out.regret > 0.4);
//! assert!(out.mean_own_loss <= out.epsilon_n + out.regret + out.mixing_term + 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::Rng;

use crate::error::Result;

use super::aggregation::{LinearLoss, PolicyLearner};
use super::common::{
    check_label_budget, sample_episode, sample_trajectory, Data, LabelCost, Memo, Steps,
};
use super::expert::{Expert, ExpertTable};
use super::interactive::{
    interactive_outcome, interactive_settings, output, play_rounds, uniform_mixture, BetaSchedule,
    FinalPolicy, Run, Settings,
};
use super::learner::ObservationPolicy;
use super::problem::ImitationProblem;

/// `n_β = max{n ≤ N : β_n > 1/T}` (0 if none) and the mixing term
/// `(2ℓ_max/N)[n_β + T Σ_{i>n_β} β_i]` of Theorem 4.1, for a non-increasing schedule.
pub fn mixing_term(betas: &[f64], horizon: usize, loss_max: f64) -> (usize, f64) {
    let n = betas.len();
    let t = horizon as f64;
    let n_beta = betas
        .iter()
        .rposition(|&b| b > 1.0 / t)
        .map_or(0, |i| i + 1);
    let tail: f64 = betas[n_beta..].iter().sum();
    (
        n_beta,
        2.0 * loss_max / n as f64 * (n_beta as f64 + t * tail),
    )
}

/// Settings of DAgger: `Dagger::default()` and the `with_*` setters; [`Dagger::run`] checks
/// them ([`Dagger::check`]).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Dagger {
    /// Rounds `N ≥ 1` (all played: no early stop).
    pub max_iterations: usize,
    /// The β schedule.
    pub beta: BetaSchedule,
    /// Exact or sampled data.
    pub data: Data,
    /// Episodes per iterate for validation in the sampled variant (`≥ 1`).
    pub validation_episodes: usize,
    /// Expert queries in all, split evenly over the rounds (sampled data only, `≥ N`; module
    /// docs). `None` (default): `episodes` full-length episodes per round, `T` labels each.
    pub label_budget: Option<usize>,
    /// What the label budget charges (default: every query, [`LabelCost::PerVisit`]).
    pub label_cost: LabelCost,
}

impl Default for Dagger {
    /// `N = 10`, `β_1 = 1` then 0, exact data, 100 validation episodes, no label budget
    /// (per-visit accounting when one is set).
    fn default() -> Self {
        Dagger {
            max_iterations: 10,
            beta: BetaSchedule::FirstOnly,
            data: Data::Exact,
            validation_episodes: 100,
            label_budget: None,
            label_cost: LabelCost::PerVisit,
        }
    }
}

/// One DAgger round.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DaggerIterate {
    /// `π̂_i`.
    pub policy: ObservationPolicy,
    /// `β_i`.
    pub beta: f64,
    /// `J(π̂_i)` (exact).
    pub cost: f64,
    /// The validation estimate of `J(π̂_i)` (equal to `cost` for exact data).
    pub validation_cost: f64,
    /// The round's loss `c_i` as fed to the learner (sampled in the sampled variant).
    pub loss: LinearLoss,
    /// `ℓ_i(π̂_i)`, the learner's online loss.
    pub online_loss: f64,
    /// `E_{d_{π̂_i}}[e_{π̂_i}]`, the own-distribution loss (exact).
    pub own_loss: f64,
    /// `‖d_{π_i} − d_{π̂_i}‖₁` (exact, averaged-over-steps distributions).
    pub shift: f64,
}

/// What DAgger returns, with every term of Theorem 4.1.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DaggerOutcome {
    /// Every iterate.
    pub iterates: Vec<DaggerIterate>,
    /// Index of the best iterate on validation (among `π̂_1..π̂_N`, the theorem's candidates).
    pub best: usize,
    /// `π̂_{N+1}`, trained on every round's data.
    pub last: FinalPolicy,
    /// `J` of the uniform per-episode mixture of the iterates: `(1/N) Σ_i J(π̂_i)`.
    pub mixture_cost: f64,
    /// `J(π*)`.
    pub expert_cost: f64,
    /// `ε_N = (1/N) Σ_o min_a Σ_i c_i(o,a)`, on the exact losses `ℓ_i` of the played rounds
    /// (also in the sampled variant, where the learner was fed sampled losses: the theorem holds
    /// for any sequence `π̂_i`, so the bound stays a true statement).
    pub epsilon_n: f64,
    /// `γ_N = (1/N) Σ_i ℓ_i(π̂_i) − ε_N` on the exact losses.
    pub regret: f64,
    /// The regret on the losses fed to the learner (sampled in the sampled variant; equal to
    /// `regret` for exact data).
    pub online_regret: f64,
    /// `(1/N) Σ_i E_{d_{π̂_i}}[e_{π̂_i}]` (also the uniform mixture's own-distribution loss).
    pub mean_own_loss: f64,
    /// `n_β`.
    pub n_beta: usize,
    /// `(2ℓ_max/N)[n_β + T Σ_{i>n_β} β_i]` with `ℓ_max = 1`.
    pub mixing_term: f64,
    /// `u = max_{t,s,a} A^E_t(s, a)` over all states.
    pub u: f64,
    /// `J(π*) + uT(ε_N + γ_N + mixing_term)`: Theorem 3.2 for the best iterate and the mixture.
    pub bound: f64,
    /// The learner's name.
    pub learner: &'static str,
    /// Expert labels used (0 for exact data): the charged queries under a label budget.
    pub labels: usize,
    /// Expert answers the run used: `labels` for sampled data; for exact data one per
    /// (round, step, state) with positive probability under `π_i` (the exact loss reads the
    /// expert's action distribution there).
    pub expert_queries: usize,
    /// Expert answers in the data (`(state, label)` pairs): `labels` unless queries are
    /// memoised ([`LabelCost::PerDistinctState`]), when revisits are answered free.
    pub visits: usize,
    /// Whether the expert is deterministic (the bound assumes it).
    pub expert_deterministic: bool,
}

interactive_outcome!(DaggerOutcome);
interactive_settings!(Dagger, DaggerOutcome);

impl Dagger {
    /// Spends exactly `labels` expert queries, split evenly over the rounds (sampled data only,
    /// `labels ≥ N`; module docs).
    pub fn with_label_budget(mut self, labels: usize) -> Self {
        self.label_budget = Some(labels);
        self
    }
    /// Sets what the label budget charges ([`LabelCost`]).
    pub fn with_label_cost(mut self, cost: LabelCost) -> Self {
        self.label_cost = cost;
        self
    }

    /// The rounds of a checked run.
    fn play(&self, run: Run<'_>) -> Result<DaggerOutcome> {
        let Run {
            problem,
            expert,
            learner,
            progress,
        } = run;
        let terminal = match self.label_budget {
            Some(b) => Some(check_label_budget(
                problem,
                &self.data,
                b,
                self.max_iterations,
            )?),
            None => None,
        };
        let expert = ExpertTable::new(problem, expert)?;
        self.label_cost.check(&expert)?;
        let (mdp, map, horizon) = (problem.mdp(), problem.observations(), problem.horizon());
        let mut labels = 0;
        let mut exact_queries = 0;
        let mut visits = 0;
        let mut memo = (self.label_cost == LabelCost::PerDistinctState && terminal.is_some())
            .then(|| Memo::new(mdp.n_states()));
        let mut round_index = 0;
        let mut seen = vec![
            (0u64, 0usize);
            if terminal.is_some() {
                mdp.n_states()
            } else {
                0
            }
        ];
        let mut stamp = 0u64;
        let scale = 1.0 / horizon as f64;
        let exact = self.data == Data::Exact;
        let rounds = play_rounds(
            problem,
            &expert,
            learner,
            self.settings(),
            |round, loss, rng| {
                let mut errors = vec![0.0; horizon];
                let mut exact_loss = (!exact).then(|| LinearLoss::zero(map));
                let (shift, cost) = round.distributions(
                    problem,
                    |t, d| match exact_loss.as_mut() {
                        None => {
                            exact_queries += d.iter().filter(|&&x| x != 0.0).count();
                            add_disagreement(problem, &expert, t, d, scale, loss);
                        }
                        Some(e) => add_disagreement(problem, &expert, t, d, scale, e),
                    },
                    |t, d| errors[t] = expert.error_at(mdp, t, d, &round.lifted),
                )?;
                round_index += 1;
                if let (Some(budget), Some(terminal)) = (self.label_budget, &terminal) {
                    let n = self.max_iterations;
                    let b = budget / n + usize::from(round_index <= budget % n);
                    let mut examples = Vec::with_capacity(b);
                    let mut used = 0;
                    let mut m = 0usize;
                    if let Some(memo) = memo.as_mut() {
                        memo.reach(mdp, round.mixture().at(0), terminal, horizon);
                    }
                    while used < b && memo.as_ref().is_none_or(|m| m.remaining > 0) {
                        m += 1;
                        stamp += 1;
                        used += sample_episode(
                            mdp,
                            round.mixture(),
                            round.is_stationary(),
                            terminal,
                            b - used,
                            horizon,
                            &mut seen,
                            stamp,
                            memo.as_mut(),
                            rng,
                            |t, s, rng| examples.push((s, expert.sample(mdp, t, s, rng.random()))),
                        );
                    }
                    let w = 1.0 / (m.max(1) * horizon) as f64;
                    visits += examples.len();
                    for (s, label) in examples {
                        loss.add_label(problem.observations(), s, label, w);
                    }
                    labels += used;
                } else if let Data::Sampled { episodes, .. } = self.data {
                    let w = 1.0 / (episodes * horizon) as f64;
                    sample_labels(problem, &expert, round.mixture(), episodes, w, rng, loss);
                    labels += episodes * horizon;
                    visits += episodes * horizon;
                }
                Ok((
                    shift,
                    cost,
                    (errors.iter().sum::<f64>() / horizon as f64, exact_loss),
                ))
            },
            progress,
        )?;
        let n = self.max_iterations as f64;
        let online_epsilon = rounds.total.minimum(map) / n;
        let online_regret = rounds.mean(|p| p.online_loss) - online_epsilon;
        let (epsilon_n, regret) = if exact {
            (online_epsilon, online_regret)
        } else {
            let mut total = LinearLoss::zero(map);
            let mut played = 0.0;
            for p in &rounds.played {
                let e = p.extra.1.as_ref().expect("kept for sampled data");
                total.add(e);
                played += e.value(&p.policy);
            }
            let eps = total.minimum(map) / n;
            (eps, played / n - eps)
        };
        if !exact {
            exact_queries = labels;
        }
        let mean_own_loss = rounds.mean(|p| p.extra.0);
        let betas: Vec<f64> = rounds.played.iter().map(|p| p.beta).collect();
        let (n_beta, mixing) = mixing_term(&betas, horizon, 1.0);
        let (expert_cost, u) = expert.cost_and_max_advantage(problem)?;
        Ok(DaggerOutcome {
            best: rounds.best(),
            mixture_cost: rounds.mean(|p| p.cost),
            expert_cost,
            epsilon_n,
            regret,
            online_regret,
            mean_own_loss,
            n_beta,
            mixing_term: mixing,
            u,
            bound: expert_cost + u * horizon as f64 * (epsilon_n + regret + mixing),
            learner: learner.name(),
            labels,
            expert_queries: exact_queries,
            visits,
            expert_deterministic: expert.is_deterministic(),
            last: rounds.last,
            iterates: rounds
                .played
                .into_iter()
                .map(|p| DaggerIterate {
                    policy: p.policy,
                    beta: p.beta,
                    cost: p.cost,
                    validation_cost: p.validation_cost,
                    loss: p.loss,
                    online_loss: p.online_loss,
                    own_loss: p.extra.0,
                    shift: p.shift,
                })
                .collect(),
        })
    }
}

/// Adds `scale · d(s) · (1 − E_t(a|s))` at `(o(s), a)` and `scale · d(s)` at `o(s)`.
pub(crate) fn add_disagreement(
    problem: &ImitationProblem,
    expert: &ExpertTable,
    t: usize,
    d: &[f64],
    scale: f64,
    loss: &mut LinearLoss,
) {
    let (mdp, map) = (problem.mdp(), problem.observations());
    for (s, &ds) in d.iter().enumerate() {
        if ds == 0.0 {
            continue;
        }
        let w = scale * ds;
        let o = map.observation(s);
        loss.weights[o] += w;
        for a in 0..mdp.n_actions(s) {
            let e = expert.prob(mdp, t, s, a);
            loss.costs[map.row(s, a)] += w * (1.0 - e);
        }
    }
}

fn sample_labels(
    problem: &ImitationProblem,
    expert: &ExpertTable,
    policy: &(impl Steps + ?Sized),
    episodes: usize,
    w: f64,
    rng: &mut rand_chacha::ChaCha8Rng,
    loss: &mut LinearLoss,
) {
    let (mdp, horizon) = (problem.mdp(), problem.horizon());
    for _ in 0..episodes {
        sample_trajectory(mdp, policy, horizon, rng, |t, s, rng| {
            let label = expert.sample(mdp, t, s, rng.random::<f64>());
            loss.add_label(problem.observations(), s, label, w);
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules() {
        assert_eq!(BetaSchedule::FirstOnly.beta(1), 1.0);
        assert_eq!(BetaSchedule::FirstOnly.beta(2), 0.0);
        assert_eq!(BetaSchedule::Exponential { p: 0.5 }.beta(3), 0.25);
        let lin = BetaSchedule::Linear { rounds: 4 };
        assert_eq!(
            (1..=6).map(|i| lin.beta(i)).collect::<Vec<_>>(),
            vec![1.0, 0.75, 0.5, 0.25, 0.0, 0.0]
        );
        assert!(BetaSchedule::Custom(vec![0.5; 2]).check(3).is_err());
        // n_β = max{n : β_n > 1/T}; with T = 4: β = (1, 0.5, 0.25, 0.125) → n_β = 2.
        let (n_beta, m) = mixing_term(&[1.0, 0.5, 0.25, 0.125], 4, 1.0);
        assert_eq!(n_beta, 2);
        assert!((m - 2.0 / 4.0 * (2.0 + 4.0 * 0.375)).abs() < 1e-15);
        assert_eq!(mixing_term(&[0.0; 3], 5, 1.0), (0, 0.0));
    }
}
