//! Pieces shared by the algorithms: exact or sampled data, per-step expert mixtures, one-step
//! forward propagation, trajectory sampling and roll-outs.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};

use super::expert::ExpertTable;
use super::learner::ObservationPolicy;
use super::problem::ImitationProblem;
use super::sampling;

/// Where an algorithm's training data comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Data {
    /// Exact: state distributions and costs by dynamic programming on the known model.
    #[default]
    Exact,
    /// `episodes` seeded trajectories per iteration (ChaCha8, `seed`).
    Sampled {
        /// Trajectories per iteration (`≥ 1`).
        episodes: usize,
        /// Seed of the ChaCha8 generator.
        seed: u64,
    },
}

impl Data {
    /// Checks the setting (`episodes ≥ 1`).
    pub fn check(&self) -> Result<()> {
        if let Data::Sampled { episodes: 0, .. } = self {
            return Err(Error::setting("episodes", "must be at least 1"));
        }
        Ok(())
    }
    /// The random number generator of a sampled run (or seed 0 for exact runs, unused).
    pub(crate) fn rng(&self) -> ChaCha8Rng {
        match self {
            Data::Exact => ChaCha8Rng::seed_from_u64(0),
            Data::Sampled { seed, .. } => ChaCha8Rng::seed_from_u64(*seed),
        }
    }
}

pub use crate::budget::{check_budget, memory_budget, product as bytes_of};

/// How a label budget charges expert queries (BC's and DAgger's `label_budget`).
///
/// Either way every visited state is answered and every `(state, label)` pair is kept in the
/// data (so, given the same episodes, the learned policies are the same); only what counts
/// against the budget differs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LabelCost {
    /// Every query is charged, also at a state already labelled earlier in the run (default).
    #[default]
    PerVisit,
    /// Memoised queries: the expert's answers are cached for the whole run (every episode and
    /// round), and a cached answer costs nothing, so the budget counts the distinct states
    /// labelled. Valid only for a deterministic stationary expert, whose answer at a state is
    /// always the same label (a stochastic or step-dependent expert is an `Error::Setting`
    /// naming `label_cost`). Episodes are drawn until the budget is spent or no unlabelled state
    /// can be reached any more (then fewer labels than the budget are charged).
    PerDistinctState,
}

impl LabelCost {
    /// Checks that the expert allows this accounting (memoised queries need a deterministic
    /// stationary expert).
    pub(crate) fn check(&self, expert: &ExpertTable) -> Result<()> {
        if *self == LabelCost::PerDistinctState
            && !(expert.is_deterministic() && expert.is_stationary())
        {
            return Err(Error::setting(
                "label_cost",
                "memoised queries (PerDistinctState) need a deterministic stationary expert: \
                 a cached answer must be the answer a new query would give",
            ));
        }
        Ok(())
    }
}

/// The run-wide memo of [`LabelCost::PerDistinctState`]: which states are labelled, and how many
/// not yet labelled states the current stationary policy can still query.
#[derive(Debug, Clone)]
pub(crate) struct Memo {
    /// `labelled[s]`: the expert has answered at `s` earlier in the run.
    pub(crate) labelled: Vec<bool>,
    /// `reachable[s]`: an episode of the current policy queries `s` with positive probability.
    reachable: Vec<bool>,
    /// Not yet labelled states with `reachable[s]`.
    pub(crate) remaining: usize,
}

impl Memo {
    /// An empty memo for `n` states.
    pub(crate) fn new(n: usize) -> Memo {
        Memo {
            labelled: vec![false; n],
            reachable: vec![false; n],
            remaining: 0,
        }
    }

    /// Sets the reachable set to the states an episode of the stationary `policy` queries with
    /// positive probability: breadth-first search from the support of `ρ` along positive-
    /// probability actions and successors, not through terminal states, to depth `until − 1`.
    /// (A shortest path repeats no state, so no cycle stop cuts it: every state found is queried
    /// with positive probability, and no other state is ever queried.)
    pub(crate) fn reach(&mut self, mdp: &Mdp, policy: &Policy, terminal: &[bool], until: usize) {
        self.reachable.fill(false);
        let mut frontier: Vec<usize> = (0..mdp.n_states())
            .filter(|&s| mdp.initial()[s] > 0.0 && !terminal[s])
            .collect();
        for &s in &frontier {
            self.reachable[s] = true;
        }
        let mut depth = 1;
        while !frontier.is_empty() && depth < until {
            let mut next = Vec::new();
            for &s in &frontier {
                policy.for_each_action(mdp, s, |row, p| {
                    if p > 0.0 {
                        let (ns, ps) = mdp.successors(row);
                        for (&j, &q) in ns.iter().zip(ps) {
                            let j = j as usize;
                            if q > 0.0 && !terminal[j] && !self.reachable[j] {
                                self.reachable[j] = true;
                                next.push(j);
                            }
                        }
                    }
                });
            }
            frontier = next;
            depth += 1;
        }
        self.remaining = (0..mdp.n_states())
            .filter(|&s| self.reachable[s] && !self.labelled[s])
            .count();
    }

    /// Records an answer at `s`; returns whether it is charged (first answer at `s`).
    fn record(&mut self, s: usize) -> bool {
        if self.labelled[s] {
            return false;
        }
        self.labelled[s] = true;
        if self.reachable[s] {
            self.remaining -= 1;
        }
        true
    }
}

/// Checks a probability-valued setting.
pub(crate) fn check_probability(name: &'static str, x: f64) -> Result<()> {
    if !(x.is_finite() && (0.0..=1.0).contains(&x)) {
        return Err(Error::setting(name, format!("must be in [0, 1], got {x}")));
    }
    Ok(())
}

/// Checks an iteration count (`≥ 1`).
pub(crate) fn check_iterations(n: usize) -> Result<()> {
    if n == 0 {
        return Err(Error::setting("iterations", "must be at least 1"));
    }
    Ok(())
}

/// Refuses `iterations` rounds whose stored iterates (a policy, a loss and bookkeeping per
/// round: about `8·(3·rows + observations) + 256` bytes each, rows and observations of the
/// learner class) exceed the memory budget ([`check_budget`]), before the first round.
pub(crate) fn check_rounds_memory(problem: &ImitationProblem, iterations: usize) -> Result<()> {
    let map = problem.observations();
    check_budget(
        &format!(
            "--max-iterations {iterations} imitation rounds on {} observation-action rows (rounds·(8·(3·rows + observations) + 256) bytes of stored iterates)",
            map.n_rows()
        ),
        bytes_of(&[iterations, 8 * (3 * map.n_rows() + map.n_observations()) + 256]),
    )
}

/// The per-step policies of a Markov policy: `at(t)` is the policy of step `t` (0-based). A
/// stationary [`Policy`] is its own step at every `t`, so the stationary fast paths need no `T`
/// copies of it.
pub(crate) trait Steps {
    /// The policy of step `t`.
    fn at(&self, t: usize) -> &Policy;
}

impl Steps for Policy {
    #[inline]
    fn at(&self, _t: usize) -> &Policy {
        self
    }
}

impl Steps for NonStationaryPolicy {
    #[inline]
    fn at(&self, t: usize) -> &Policy {
        &self.steps[t]
    }
}

impl Steps for ExpertTable {
    #[inline]
    fn at(&self, t: usize) -> &Policy {
        self.step(t)
    }
}

/// A Markov policy that is stationary whenever it can be (one table for every step), else one
/// table per step.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Markov {
    /// The same policy at every step.
    Stationary(Policy),
    /// One policy per step.
    PerStep(NonStationaryPolicy),
}

impl Steps for Markov {
    #[inline]
    fn at(&self, t: usize) -> &Policy {
        match self {
            Markov::Stationary(p) => p,
            Markov::PerStep(p) => &p.steps[t],
        }
    }
}

impl Markov {
    /// The policy as `T` explicit steps (a copy per step when stationary).
    pub(crate) fn into_non_stationary(self, horizon: usize) -> NonStationaryPolicy {
        match self {
            Markov::Stationary(p) => NonStationaryPolicy::repeat(p, horizon),
            Markov::PerStep(p) => p,
        }
    }
}

/// The per-step mixture `β E_t + (1 − β) π` (docs/theory.md §0: the expert acts with probability β at
/// every step, independently): a Markov policy, stationary when the expert is (or β = 0).
pub(crate) fn mix_steps(
    problem: &ImitationProblem,
    expert: &ExpertTable,
    beta: f64,
    learner: &Policy,
) -> Markov {
    let mdp = problem.mdp();
    let horizon = problem.horizon();
    if beta == 0.0 {
        return Markov::Stationary(learner.clone());
    }
    if beta == 1.0 {
        return if expert.is_stationary() {
            Markov::Stationary(expert.step(0).clone())
        } else {
            Markov::PerStep(expert.policy())
        };
    }
    let lp = learner.row_probs(mdp);
    let mix = |t: usize| {
        let ep = expert.step(t).row_probs(mdp);
        Policy::Stochastic(
            ep.iter()
                .zip(&lp)
                .map(|(e, l)| beta * e + (1.0 - beta) * l)
                .collect(),
        )
    };
    if expert.is_stationary() {
        Markov::Stationary(mix(0))
    } else {
        Markov::PerStep(NonStationaryPolicy {
            steps: (0..horizon).map(mix).collect(),
        })
    }
}

/// [`mix_steps`] as `T` explicit steps (for the general evaluators of [`ImitationProblem`]).
pub(crate) fn mix_with_expert(
    problem: &ImitationProblem,
    expert: &ExpertTable,
    beta: f64,
    learner: &Policy,
) -> NonStationaryPolicy {
    mix_steps(problem, expert, beta, learner).into_non_stationary(problem.horizon())
}

/// `next(s') = Σ_{s,a} d(s) π(a|s) P(s'|s,a)` into `next` (overwritten), in the summation order
/// of [`crate::measure::occupancy::finite_horizon_occupancy`] (so results agree to the bit).
fn propagate_into(mdp: &Mdp, d: &[f64], policy: &Policy, next: &mut [f64]) {
    next.fill(0.0);
    for (s, &ds) in d.iter().enumerate() {
        if ds == 0.0 {
            continue;
        }
        policy.for_each_action(mdp, s, |row, p| {
            let w = ds * p;
            let (ns, ps) = mdp.successors(row);
            for (&j, &q) in ns.iter().zip(ps) {
                next[j as usize] += w * q;
            }
        });
    }
}

/// One step of the forward recursion `d^{t+1}(s') = Σ_{s,a} d^t(s) π(a|s) P(s'|s,a)` (the
/// recursion of [`crate::measure::occupancy::finite_horizon_occupancy`], one step at a time for
/// algorithms that choose `π_t` after seeing `d^t`).
pub(crate) fn propagate(mdp: &Mdp, d: &[f64], policy: &Policy) -> Result<Vec<f64>> {
    let mut next = vec![0.0; mdp.n_states()];
    propagate_into(mdp, d, policy, &mut next);
    crate::error::ensure_finite(&next, "forward propagation")?;
    Ok(next)
}

/// The forward DP `d^0 = ρ`, `d^{t+1} = d^t P_{π_t}` for `t = 0..T`, calling `visit(t, d^t)` at
/// every step and storing nothing: two buffers of `S` numbers, allocated once. Same arithmetic
/// as [`crate::measure::occupancy::finite_horizon_occupancy`] (bit-identical `d^t`); the
/// policies are not checked here (callers check once). Errors: a non-finite distribution
/// (`Error::NonFinite`, naming the step).
pub(crate) fn forward_pass(
    mdp: &Mdp,
    horizon: usize,
    policy: &(impl Steps + ?Sized),
    mut visit: impl FnMut(usize, &[f64]),
) -> Result<()> {
    let mut d = mdp.initial().to_vec();
    let mut next = vec![0.0; mdp.n_states()];
    for t in 0..horizon {
        visit(t, &d);
        propagate_into(mdp, &d, policy.at(t), &mut next);
        if let Some(i) = next.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                context: format!(
                    "finite-horizon occupancy, step {t} (index {i}: {})",
                    next[i]
                ),
            });
        }
        std::mem::swap(&mut d, &mut next);
    }
    Ok(())
}

/// Samples one trajectory of `policy` for steps `0..until`, calling `visit(t, s_t)` before the
/// action at each step.
pub(crate) fn sample_trajectory(
    mdp: &Mdp,
    policy: &(impl Steps + ?Sized),
    until: usize,
    rng: &mut ChaCha8Rng,
    mut visit: impl FnMut(usize, usize, &mut ChaCha8Rng),
) -> usize {
    let mut s = sampling::initial_state(mdp, rng);
    for t in 0..until {
        visit(t, s, rng);
        let a = sampling::action(mdp, policy.at(t), s, rng);
        s = sampling::next_state(mdp, s, a, rng);
    }
    s
}

/// The per-step mixture `π_n = w π* + (1 − w) π̃` of an iteration of the mixing reductions
/// (SMILe, SEARN), with its exact `J` appended to `mixture_costs`.
pub(crate) fn mixed_and_costed(
    problem: &ImitationProblem,
    expert: &ExpertTable,
    expert_weight: f64,
    learner: &Policy,
    mixture_costs: &mut Vec<f64>,
) -> Result<NonStationaryPolicy> {
    let current = mix_with_expert(problem, expert, expert_weight, learner);
    mixture_costs.push(problem.cost(&current)?);
    Ok(current)
}

/// What the mixing reductions return (SMILe and SEARN): the learners, their weights in the
/// final per-step mixture `π_N = expert_weight·π* + Σ_j weights[j]·π̂_j`, the output with the
/// expert removed, and the costs.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MixingOutcome {
    /// The learned policies `π̂_1, …, π̂_N` (SMILe's classifiers, SEARN's cost-sensitive
    /// classifiers `h'_j`).
    pub learners: Vec<ObservationPolicy>,
    /// Their weights in `π_N`: SMILe `α(1−α)^{j−1}`, SEARN `β(1−β)^{N−j}`.
    pub weights: Vec<f64>,
    /// The expert's (reference policy's) weight in `π_N`: `(1−α)^N`, `(1−β)^N`.
    pub expert_weight: f64,
    /// The renormalised weights of the output: `weights[j] / (1 − expert_weight)`.
    pub normalised_weights: Vec<f64>,
    /// The output `π̃_N = Σ_j normalised_weights[j]·π̂_j` (the expert removed): a stationary
    /// policy over observations.
    pub policy: ObservationPolicy,
    /// `J(π̃_N)` (exact).
    pub cost: f64,
    /// `J(π_n)` for `n = 0..=N` (`π_0 = π*`; the expert still acts with probability
    /// `expert_weight` after `N` iterations).
    pub mixture_costs: Vec<f64>,
    /// `J(π*)`.
    pub expert_cost: f64,
    /// Expert labels drawn (SMILe's sampled variant; 0 for exact data and for SEARN, which
    /// reads the expert only through roll-outs of the current mixture).
    pub labels: usize,
    /// Expert answers SMILe's fits used: `labels` for sampled data; for exact data one per
    /// (iteration, step, state) with positive probability under the iteration's policy (0 for
    /// SEARN).
    pub expert_queries: usize,
    /// Roll-outs performed (SEARN's sampled variant; 0 otherwise).
    pub rollouts: usize,
    /// Iterations run (`max_iterations`: there is no early stop).
    pub iterations: usize,
}

/// The counters of a mixing run: `(labels, expert_queries, rollouts)`.
pub(crate) type Counters = (usize, usize, usize);

/// The output of the mixing reductions (SMILe, SEARN): the learners' mixture
/// `π̃ = Σ_j w_j π̂_j` (expert removed, `normalised_weights` summing to 1; `exact_weights` are
/// the same renormalised by their computed sum), with `J` of the final mixture
/// `expert_weight·π* + (1 − expert_weight) π̃` appended to `mixture_costs`, `J(π̃)` and `J(π*)`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn mixture_output(
    problem: &ImitationProblem,
    expert: &ExpertTable,
    learners: Vec<ObservationPolicy>,
    weights: Vec<f64>,
    normalised_weights: Vec<f64>,
    exact_weights: &[f64],
    expert_weight: f64,
    mut mixture_costs: Vec<f64>,
    (labels, expert_queries, rollouts): Counters,
) -> Result<MixingOutcome> {
    let policy = ObservationPolicy::mixture(&learners, exact_weights)?;
    let lifted = policy.lift();
    mixed_and_costed(problem, expert, expert_weight, &lifted, &mut mixture_costs)?;
    let cost = problem.cost(&problem.repeat(&lifted)?)?;
    let expert_cost = problem.cost(&expert.policy())?;
    Ok(MixingOutcome {
        iterations: learners.len(),
        learners,
        weights,
        expert_weight,
        normalised_weights,
        policy,
        cost,
        mixture_costs,
        expert_cost,
        labels,
        expert_queries,
        rollouts,
    })
}

/// Samples the state at step `t` (0-based) of a roll-in with `policy`.
pub(crate) fn roll_in(
    mdp: &Mdp,
    policy: &(impl Steps + ?Sized),
    t: usize,
    rng: &mut ChaCha8Rng,
) -> usize {
    sample_trajectory(mdp, policy, t, rng, |_, _, _| {})
}

/// The sampled cost of taking `a` in `s` at step `t`, then following `policy` until `T`.
pub(crate) fn roll_out(
    problem: &ImitationProblem,
    policy: &(impl Steps + ?Sized),
    t: usize,
    s: usize,
    a: usize,
    rng: &mut ChaCha8Rng,
) -> f64 {
    let mdp = problem.mdp();
    let costs = problem.costs();
    let mut total = costs[mdp.row(s, a)];
    let mut state = sampling::next_state(mdp, s, a, rng);
    for k in t + 1..problem.horizon() {
        let b = sampling::action(mdp, policy.at(k), state, rng);
        total += costs[mdp.row(state, b)];
        state = sampling::next_state(mdp, state, b, rng);
    }
    total
}

/// Monte Carlo estimate of `J(π)` from `episodes` trajectories.
pub(crate) fn sampled_cost(
    problem: &ImitationProblem,
    policy: &(impl Steps + ?Sized),
    episodes: usize,
    rng: &mut ChaCha8Rng,
) -> f64 {
    let mdp = problem.mdp();
    let costs = problem.costs();
    let mut total = 0.0;
    for _ in 0..episodes {
        let mut s = sampling::initial_state(mdp, rng);
        for t in 0..problem.horizon() {
            let a = sampling::action(mdp, policy.at(t), s, rng);
            total += costs[mdp.row(s, a)];
            s = sampling::next_state(mdp, s, a, rng);
        }
    }
    total / episodes as f64
}

/// Label-budget episodes (the `label_budget` variants of behaviour cloning and DAgger): one
/// expert query per visited state, episodes ending as soon as further queries provably carry no
/// information.
///
/// **Accounting.** An episode starts at `s_0 ∼ ρ` and, at each step `t < T`, queries the expert
/// at `s_t` (one label) and then acts. It ends, before querying, at the first of:
/// - a *terminal* state: every action costs 0 and returns to the state with probability 1 (the
///   navigation goal). Every policy has cost-to-go 0 there, so its label cannot change any `J`;
/// - a *provable cycle*: the executed policy is stationary and `s_t` was already visited in
///   this episode at some `t' < t` with every step `t'..t` deterministic (a probability-1 action
///   and a probability-1 successor). Then `s_t, s_{t+1}, …` repeats `s_{t'}..s_{t−1}` forever:
///   every further query would be at a state already queried in this episode, and a
///   deterministic expert would return the same label (a stochastic one a fresh draw, so the
///   check is only an economy of queries, exact for a deterministic expert);
/// - the step cut `T`, or the caller's remaining budget `max_labels` (the last episode of a
///   budget is truncated to fit it).
///
/// With a memo ([`LabelCost::PerDistinctState`]) a query at a state already labelled in the run
/// is answered (`visit` is called) but not charged: `max_labels` bounds the charged queries and
/// the episode continues, free queries included, while some remain.
///
/// Returns the number of charged queries (`visit` calls without a memo). `seen` (length `S`,
/// reused across episodes) holds `(episode stamp, last visit step)` per state.
#[allow(clippy::too_many_arguments)]
pub(crate) fn sample_episode(
    mdp: &Mdp,
    policy: &(impl Steps + ?Sized),
    stationary: bool,
    terminal: &[bool],
    max_labels: usize,
    until: usize,
    seen: &mut [(u64, usize)],
    stamp: u64,
    mut memo: Option<&mut Memo>,
    rng: &mut ChaCha8Rng,
    mut visit: impl FnMut(usize, usize, &mut ChaCha8Rng),
) -> usize {
    let mut s = sampling::initial_state(mdp, rng);
    // The last step whose action or successor was random (`None`: none so far).
    let mut last_random: Option<usize> = None;
    let mut labels = 0;
    for t in 0..until {
        if labels == max_labels || terminal[s] {
            break;
        }
        let (seen_stamp, seen_at) = seen[s];
        if stationary && seen_stamp == stamp && last_random.is_none_or(|r| r < seen_at) {
            break;
        }
        seen[s] = (stamp, t);
        visit(t, s, rng);
        if memo.as_deref_mut().is_none_or(|m| m.record(s)) {
            labels += 1;
        }
        let step = policy.at(t);
        let a = sampling::action(mdp, step, s, rng);
        let sure_action = match step {
            Policy::Deterministic(_) => true,
            Policy::Stochastic(p) => p[mdp.row(s, a)] == 1.0,
        };
        let (_, ps) = mdp.successors(mdp.row(s, a));
        let sure_next = ps.iter().filter(|&&p| p > 0.0).count() == 1;
        if !(sure_action && sure_next) {
            last_random = Some(t);
        }
        s = sampling::next_state(mdp, s, a, rng);
    }
    labels
}

/// The terminal states of [`sample_episode`]: every action costs 0 and stays with probability 1.
pub(crate) fn terminal_states(problem: &ImitationProblem) -> Vec<bool> {
    let (mdp, costs) = (problem.mdp(), problem.costs());
    (0..mdp.n_states())
        .map(|s| {
            mdp.rows_of(s).all(|row| {
                let (ns, ps) = mdp.successors(row);
                costs[row] == 0.0
                    && ns
                        .iter()
                        .zip(ps)
                        .all(|(&j, &p)| p == 0.0 || (j as usize == s && p == 1.0))
            })
        })
        .collect()
}

/// Checks a label budget: sampled data, at least `min` labels, and a start distribution that
/// is not entirely on terminal states (else no query is possible). Errors name `label_budget`.
pub(crate) fn check_label_budget(
    problem: &ImitationProblem,
    data: &Data,
    budget: usize,
    min: usize,
) -> Result<Vec<bool>> {
    check_budget_setting(data, budget, min)?;
    let terminal = terminal_states(problem);
    let rho = problem.mdp().initial();
    if !rho.iter().zip(&terminal).any(|(&p, &t)| p > 0.0 && !t) {
        return Err(Error::setting(
            "label_budget",
            "every start state is terminal: no expert query is possible",
        ));
    }
    Ok(terminal)
}

/// The part of [`check_label_budget`] that needs no problem: sampled data and at least `min`
/// labels.
pub(crate) fn check_budget_setting(data: &Data, budget: usize, min: usize) -> Result<()> {
    if !matches!(data, Data::Sampled { .. }) {
        return Err(Error::setting(
            "label_budget",
            "needs sampled data (Data::Sampled)",
        ));
    }
    if budget < min.max(1) {
        return Err(Error::setting(
            "label_budget",
            format!("must be at least {}, got {budget}", min.max(1)),
        ));
    }
    Ok(())
}
