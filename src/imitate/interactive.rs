//! The round loop shared by the interactive reductions (DAgger, AggreVaTe), with the types it
//! owns — the β schedule ([`BetaSchedule`]) and the final decision `π̂_{N+1}`
//! ([`FinalPolicy`]) — and the settings and outcome methods both reductions share: the round's
//! policies `π̂_i` and `π_i = β_i π* + (1 − β_i) π̂_i`, their distributions by one forward pass
//! each (one in all when `β_i = 0`), the learner's update, and the exact and validation costs of
//! `π̂_i`.
//!
//! **Stationary fast path.** `π̂_i` is stationary, and so is `π_i` when the expert is: every
//! pass then reuses one policy table for all `T` steps (no `T` copies), the policies are checked
//! once per round, and the per-step distributions are streamed through two buffers instead of
//! being stored. The arithmetic is that of the general evaluators
//! ([`crate::measure::occupancy::finite_horizon_occupancy`], [`ExpertTable::errors_on`],
//! [`ImitationProblem::cost`] on `T` repeated steps), in the same order, so the results are
//! bit-identical (`tests/theory_imitation.rs` compares them on random models).

use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::mdp::Policy;

use super::aggregation::{LinearLoss, PolicyLearner};
use super::common::{
    check_iterations, check_probability, forward_pass, mix_steps, sampled_cost, Data, Markov, Steps,
};
use super::expert::ExpertTable;
use super::learner::ObservationPolicy;
use super::problem::ImitationProblem;

/// The probability `β_i` that the expert acts in round `i` (1-based).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum BetaSchedule {
    /// `β_1 = 1`, then `β_i = 0` (the paper's usual choice).
    #[default]
    FirstOnly,
    /// `β_i = p^{i−1}` (docs/theory.md's `(1 − α)^{i−1}` with `p = 1 − α`), `p ∈ [0, 1]`.
    Exponential {
        /// The ratio `p ∈ [0, 1]`.
        p: f64,
    },
    /// `β_i = max(0, 1 − (i − 1)/k)`: from 1 down to 0 over `k ≥ 1` rounds.
    Linear {
        /// `k ≥ 1`, the rounds over which β decreases to 0.
        rounds: usize,
    },
    /// `β_i = β` for every round.
    Constant {
        /// `β ∈ [0, 1]`.
        beta: f64,
    },
    /// `β_i = values[i − 1]` (one per round, each in `[0, 1]`).
    Custom(Vec<f64>),
}

impl BetaSchedule {
    /// Checks the schedule for `n` rounds; errors name `beta`.
    pub fn check(&self, n: usize) -> Result<()> {
        match self {
            BetaSchedule::FirstOnly => Ok(()),
            BetaSchedule::Exponential { p } => check_probability("beta", *p),
            BetaSchedule::Linear { rounds } => {
                if *rounds == 0 {
                    Err(Error::setting(
                        "beta",
                        "a linear schedule needs at least 1 round",
                    ))
                } else {
                    Ok(())
                }
            }
            BetaSchedule::Constant { beta } => check_probability("beta", *beta),
            BetaSchedule::Custom(v) => {
                if v.len() < n {
                    return Err(Error::setting(
                        "beta",
                        format!("{} values for {n} rounds", v.len()),
                    ));
                }
                v.iter().try_for_each(|&b| check_probability("beta", b))
            }
        }
    }

    /// `β_i` for round `i ≥ 1`.
    pub fn beta(&self, i: usize) -> f64 {
        match self {
            BetaSchedule::FirstOnly => f64::from(i == 1),
            BetaSchedule::Exponential { p } => p.powi(i as i32 - 1),
            BetaSchedule::Linear { rounds } => (1.0 - (i as f64 - 1.0) / *rounds as f64).max(0.0),
            BetaSchedule::Constant { beta } => *beta,
            BetaSchedule::Custom(v) => v[i - 1],
        }
    }
}

/// `π̂_{N+1}`: the learner's decision after the last round, trained on the data of all `N`
/// rounds. It is never executed, so it is not among Theorem 4.1's `π̂_1..π̂_N`, but it is the
/// only candidate that has seen the last round's labels (Ross et al.'s Algorithm 3.1 trains it
/// and returns the best `π̂_i` on validation).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct FinalPolicy {
    /// `π̂_{N+1}`.
    pub policy: ObservationPolicy,
    /// `J(π̂_{N+1})` (exact).
    pub cost: f64,
    /// The validation estimate of `J(π̂_{N+1})` (equal to `cost` for exact data).
    pub validation_cost: f64,
}

/// The settings check shared by the interactive reductions (DAgger, AggreVaTe): at least one
/// round, a β schedule valid for that many, valid data, and at least one validation episode
/// when the data are sampled. Errors name `max_iterations`, `beta`, `episodes` or
/// `validation_episodes`.
fn check_interactive(settings: &Settings<'_>) -> Result<()> {
    check_iterations(settings.iterations)?;
    settings.beta.check(settings.iterations)?;
    settings.data.check()?;
    if matches!(settings.data, Data::Sampled { .. }) && settings.validation_episodes == 0 {
        return Err(Error::setting("validation_episodes", "must be at least 1"));
    }
    Ok(())
}

/// The arguments of a run of DAgger or AggreVaTe, for their own `play`.
pub(crate) struct Run<'a> {
    pub(crate) problem: &'a ImitationProblem,
    pub(crate) expert: &'a dyn super::expert::Expert,
    pub(crate) learner: &'a mut dyn PolicyLearner,
    pub(crate) progress: &'a mut dyn FnMut(usize, usize),
}

/// The settings shared by DAgger and AggreVaTe: fields `max_iterations`, `beta`, `data` and
/// `validation_episodes`, their `with_*` setters, the one `check()`, and `run` /
/// `run_observed` (which check, then call the reduction's own `play`).
macro_rules! interactive_settings {
    ($t:ty, $out:ty) => {
        impl $t {
            /// Runs the reduction with an online learner (reset at the start).
            pub fn run(
                &self,
                problem: &ImitationProblem,
                expert: &dyn Expert,
                learner: &mut dyn PolicyLearner,
            ) -> Result<$out> {
                self.run_observed(problem, expert, learner, &mut |_, _| {})
            }
            /// [`run`](Self::run), calling `progress(i, N)` after round `i`.
            pub fn run_observed(
                &self,
                problem: &ImitationProblem,
                expert: &dyn Expert,
                learner: &mut dyn PolicyLearner,
                progress: &mut dyn FnMut(usize, usize),
            ) -> Result<$out> {
                self.check()?;
                self.play(Run {
                    problem,
                    expert,
                    learner,
                    progress,
                })
            }
            /// Sets the number of rounds `N ≥ 1` (every round is played: there is no early
            /// stop, so this is also the limit).
            pub fn with_max_iterations(mut self, rounds: usize) -> Self {
                self.max_iterations = rounds;
                self
            }
            /// Sets the β schedule ([`BetaSchedule`]).
            pub fn with_beta(mut self, beta: BetaSchedule) -> Self {
                self.beta = beta;
                self
            }
            /// Sets exact or sampled data ([`Data`]).
            pub fn with_data(mut self, data: Data) -> Self {
                self.data = data;
                self
            }
            /// Sets the episodes per candidate of the sampled validation (`≥ 1`).
            pub fn with_validation_episodes(mut self, episodes: usize) -> Self {
                self.validation_episodes = episodes;
                self
            }
            /// Checks the settings (`max_iterations ≥ 1`, `beta` valid for that many rounds,
            /// `episodes`, `validation_episodes ≥ 1` for sampled data); called by `run`.
            pub fn check(&self) -> Result<()> {
                self.settings().check()
            }
            fn settings(&self) -> Settings<'_> {
                Settings {
                    iterations: self.max_iterations,
                    beta: &self.beta,
                    data: &self.data,
                    validation_episodes: self.validation_episodes,
                }
            }
        }
    };
}
pub(crate) use interactive_settings;

/// What the outcomes of DAgger and AggreVaTe share: fields `iterates` (each with `policy`,
/// `validation_cost`, `cost`), `best` and `last`, and the methods `best_policy`, `output` and
/// `mixture`.
macro_rules! interactive_outcome {
    ($t:ty) => {
        impl $t {
            /// The best iterate on validation (among `π̂_1..π̂_N`, the theorem's candidates).
            pub fn best_policy(&self) -> &ObservationPolicy {
                &self.iterates[self.best].policy
            }
            /// The returned policy and its exact `J`: the best on validation among
            /// `π̂_1..π̂_{N+1}` (the best iterate unless `last` is strictly better on
            /// validation).
            pub fn output(&self) -> (&ObservationPolicy, f64) {
                let b = &self.iterates[self.best];
                output((&b.policy, b.validation_cost, b.cost), &self.last)
            }
            /// The uniform per-episode mixture: each iterate with weight `1/N` (draw one per
            /// episode and keep it; not a Markov policy — its `J` is `mixture_cost`).
            pub fn mixture(&self) -> Vec<(&ObservationPolicy, f64)> {
                uniform_mixture(self.iterates.iter().map(|it| &it.policy))
            }
        }
    };
}
pub(crate) use interactive_outcome;

/// The policies of round `i`.
#[derive(Debug)]
pub(crate) struct Round {
    /// `π̂_i`, the learner's decision.
    pub(crate) policy: ObservationPolicy,
    /// `π̂_i` on states (checked against the model).
    pub(crate) lifted: Policy,
    /// `β_i`.
    pub(crate) beta: f64,
    /// `π_i` when `β_i > 0` (with `β_i = 0` it is `π̂_i` itself).
    mixed: Option<Markov>,
}

impl Round {
    /// Asks the learner for `π̂_i` and builds `π_i`.
    pub(crate) fn start(
        problem: &ImitationProblem,
        expert: &ExpertTable,
        learner: &dyn PolicyLearner,
        schedule: &BetaSchedule,
        i: usize,
    ) -> Result<Round> {
        let policy = learner.current()?;
        let beta = schedule.beta(i);
        let lifted = policy.lift();
        lifted.check(problem.mdp())?;
        let mixed = (beta > 0.0).then(|| mix_steps(problem, expert, beta, &lifted));
        Ok(Round {
            policy,
            lifted,
            beta,
            mixed,
        })
    }

    /// Whether `π_i` is the same policy at every step (always when `β_i = 0` or the expert is
    /// stationary).
    pub(crate) fn is_stationary(&self) -> bool {
        matches!(self.mixed, None | Some(Markov::Stationary(_)))
    }

    /// The executed policy `π_i`.
    pub(crate) fn mixture(&self) -> &dyn Steps {
        match &self.mixed {
            Some(m) => m,
            None => &self.lifted,
        }
    }

    /// Streams the round's distributions: `on_mixture(t, d^t_{π_i})` for every step, then
    /// `on_own(t, d^t_{π̂_i})` (in the same pass when `β_i = 0`). Returns the shift
    /// `‖d_{π_i} − d_{π̂_i}‖₁` of the step-averaged distributions (0 when `β_i = 0`) and
    /// `J(π̂_i) = Σ_t Σ_s d^t_{π̂_i}(s) Σ_a π̂_i(a|s) C(s, a)`, accumulated on the own pass (the
    /// forward form of the cost: equal to the backward DP's [`ImitationProblem::cost`] up to
    /// rounding, checked in `tests/theory_imitation.rs`).
    pub(crate) fn distributions(
        &self,
        problem: &ImitationProblem,
        mut on_mixture: impl FnMut(usize, &[f64]),
        mut on_own: impl FnMut(usize, &[f64]),
    ) -> Result<(f64, f64)> {
        let (mdp, horizon) = (problem.mdp(), problem.horizon());
        let step_cost = step_costs(problem, &self.lifted);
        let mut cost = 0.0;
        let mut own = |t: usize, d: &[f64]| {
            on_own(t, d);
            cost += d.iter().zip(&step_cost).map(|(x, c)| x * c).sum::<f64>();
        };
        let Some(mixed) = &self.mixed else {
            forward_pass(mdp, horizon, &self.lifted, |t, d| {
                on_mixture(t, d);
                own(t, d);
            })?;
            return Ok((0.0, cost));
        };
        let c = 1.0 / horizon as f64;
        let accumulate = |avg: &mut [f64], d: &[f64]| {
            for (o, x) in avg.iter_mut().zip(d) {
                *o += c * x;
            }
        };
        let mut mixture_avg = vec![0.0; mdp.n_states()];
        forward_pass(mdp, horizon, mixed, |t, d| {
            on_mixture(t, d);
            accumulate(&mut mixture_avg, d);
        })?;
        let mut own_avg = vec![0.0; mdp.n_states()];
        forward_pass(mdp, horizon, &self.lifted, |t, d| {
            own(t, d);
            accumulate(&mut own_avg, d);
        })?;
        let shift = mixture_avg
            .iter()
            .zip(&own_avg)
            .map(|(p, q)| (p - q).abs())
            .sum();
        Ok((shift, cost))
    }

    /// Ends the round: feeds `loss` to the learner (and adds it to `total`), then gives the
    /// validation estimate of `J(π̂_i)` (`validation_episodes` sampled episodes for sampled data,
    /// the exact `cost` otherwise). Returns `(ℓ_i(π̂_i), validation estimate)`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn finish(
        &self,
        problem: &ImitationProblem,
        loss: &LinearLoss,
        cost: f64,
        learner: &mut dyn PolicyLearner,
        total: &mut LinearLoss,
        settings: (&Data, usize),
        rng: &mut ChaCha8Rng,
    ) -> Result<(f64, f64)> {
        let online_loss = loss.value(&self.policy);
        learner.update(loss)?;
        total.add(loss);
        let (data, validation_episodes) = settings;
        let validation_cost = match data {
            Data::Exact => cost,
            Data::Sampled { .. } => sampled_cost(problem, &self.lifted, validation_episodes, rng),
        };
        Ok((online_loss, validation_cost))
    }
}

/// The settings every interactive reduction shares (a view of DAgger's or AggreVaTe's).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings<'a> {
    /// Rounds `N`.
    pub(crate) iterations: usize,
    /// The β schedule.
    pub(crate) beta: &'a BetaSchedule,
    /// Exact or sampled data.
    pub(crate) data: &'a Data,
    /// Validation episodes per candidate (sampled data).
    pub(crate) validation_episodes: usize,
}

impl Settings<'_> {
    /// [`check_interactive`].
    pub(crate) fn check(&self) -> Result<()> {
        check_interactive(self)
    }
}

/// What every interactive reduction records of a round, plus the algorithm's own `extra`.
#[derive(Debug)]
pub(crate) struct Played<X> {
    pub(crate) policy: ObservationPolicy,
    pub(crate) beta: f64,
    pub(crate) cost: f64,
    pub(crate) validation_cost: f64,
    pub(crate) loss: LinearLoss,
    pub(crate) online_loss: f64,
    pub(crate) shift: f64,
    pub(crate) extra: X,
}

/// The rounds of a run: every round, the aggregated loss `Σ_i c_i` and `π̂_{N+1}`.
#[derive(Debug)]
pub(crate) struct Rounds<X> {
    pub(crate) played: Vec<Played<X>>,
    pub(crate) total: LinearLoss,
    pub(crate) last: FinalPolicy,
}

impl<X> Rounds<X> {
    /// The index of the best round on validation.
    pub(crate) fn best(&self) -> usize {
        let validation: Vec<f64> = self.played.iter().map(|p| p.validation_cost).collect();
        best_on_validation(&validation)
    }
    /// `(1/N) Σ_i f(round i)`.
    pub(crate) fn mean(&self, f: impl Fn(&Played<X>) -> f64) -> f64 {
        mean(self.played.iter().map(f), self.played.len())
    }
}

/// The loop of the interactive reductions: resets the learner, then for `i = 1..N` starts the
/// round ([`Round::start`]), lets `round_data` fill the round's loss (and return the shift,
/// `J(π̂_i)` and its own numbers, usually from [`Round::distributions`]), and ends it
/// ([`Round::finish`]) and reports `progress(i, N)`; finally evaluates `π̂_{N+1}`. Refuses a
/// number of rounds whose iterates exceed the memory budget.
pub(crate) fn play_rounds<X>(
    problem: &ImitationProblem,
    expert: &ExpertTable,
    learner: &mut dyn PolicyLearner,
    settings: Settings<'_>,
    mut round_data: impl FnMut(&Round, &mut LinearLoss, &mut ChaCha8Rng) -> Result<(f64, f64, X)>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Rounds<X>> {
    super::common::check_rounds_memory(problem, settings.iterations)?;
    let map = problem.observations();
    learner.reset(map)?;
    let mut rng = settings.data.rng();
    let mut played = Vec::with_capacity(settings.iterations);
    let mut total = LinearLoss::zero(map);
    let validation = (settings.data, settings.validation_episodes);
    for i in 1..=settings.iterations {
        let round = Round::start(problem, expert, learner, settings.beta, i)?;
        let mut loss = LinearLoss::zero(map);
        let (shift, cost, extra) = round_data(&round, &mut loss, &mut rng)?;
        let (online_loss, validation_cost) = round.finish(
            problem, &loss, cost, learner, &mut total, validation, &mut rng,
        )?;
        played.push(Played {
            policy: round.policy,
            beta: round.beta,
            cost,
            validation_cost,
            loss,
            online_loss,
            shift,
            extra,
        });
        progress(i, settings.iterations);
    }
    let last = last_policy(problem, learner, validation, &mut rng)?;
    Ok(Rounds {
        played,
        total,
        last,
    })
}

/// The uniform per-episode mixture of the iterates' policies (weights `1/N`).
pub(crate) fn uniform_mixture<'a>(
    policies: impl ExactSizeIterator<Item = &'a ObservationPolicy>,
) -> Vec<(&'a ObservationPolicy, f64)> {
    let w = 1.0 / policies.len() as f64;
    policies.map(|p| (p, w)).collect()
}

/// `C_π(s) = Σ_a π(a|s) C(s, a)` for every state.
fn step_costs(problem: &ImitationProblem, policy: &Policy) -> Vec<f64> {
    let (mdp, costs) = (problem.mdp(), problem.costs());
    (0..mdp.n_states())
        .map(|s| {
            let mut c = 0.0;
            policy.for_each_action(mdp, s, |row, p| c += p * costs[row]);
            c
        })
        .collect()
}

/// `π̂_{N+1}`, the learner's decision after the last round, with its exact `J` (forward form,
/// as for the iterates) and its validation estimate.
pub(crate) fn last_policy(
    problem: &ImitationProblem,
    learner: &dyn PolicyLearner,
    settings: (&Data, usize),
    rng: &mut ChaCha8Rng,
) -> Result<FinalPolicy> {
    let policy = learner.current()?;
    let lifted = policy.lift();
    lifted.check(problem.mdp())?;
    let step_cost = step_costs(problem, &lifted);
    let mut cost = 0.0;
    forward_pass(problem.mdp(), problem.horizon(), &lifted, |_, d| {
        cost += d.iter().zip(&step_cost).map(|(x, c)| x * c).sum::<f64>();
    })?;
    let validation_cost = match settings.0 {
        Data::Exact => cost,
        Data::Sampled { .. } => sampled_cost(problem, &lifted, settings.1, rng),
    };
    Ok(FinalPolicy {
        policy,
        cost,
        validation_cost,
    })
}

/// The returned policy: the iterate `best` unless `π̂_{N+1}` is strictly better on validation.
pub(crate) fn output<'a>(
    best: (&'a ObservationPolicy, f64, f64),
    last: &'a FinalPolicy,
) -> (&'a ObservationPolicy, f64) {
    let (policy, validation, cost) = best;
    if last.validation_cost < validation {
        (&last.policy, last.cost)
    } else {
        (policy, cost)
    }
}

/// The index of the least validation cost (the first on ties; 0 when empty).
pub(crate) fn best_on_validation(validation: &[f64]) -> usize {
    (0..validation.len())
        .min_by(|&a, &b| validation[a].total_cmp(&validation[b]))
        .unwrap_or(0)
}

/// `(1/n) Σ x`.
pub(crate) fn mean(xs: impl Iterator<Item = f64>, n: usize) -> f64 {
    xs.sum::<f64>() / n as f64
}
