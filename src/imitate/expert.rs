//! Experts: anything that answers `(t, state) → action distribution`, so a policy, a planner or
//! a person can be plugged in, and its validated tabulation [`ExpertTable`] with the expert's
//! cost-to-go `Q^E_t`, `V^E_t` and the constant `u` of docs/theory.md §2.2.

use crate::error::{Error, Result};
use crate::mdp::policy::POLICY_SUM_TOLERANCE;
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};
use crate::measure::occupancy::FiniteHorizonOccupancy;

use super::problem::ImitationProblem;

/// An expert: at step `t` (0-based, `t < T`) in state `s` it writes its action distribution
/// `E_t(·|s)` into `out` (length `A(s)`, pre-filled with NaN, so an entry it does not write is
/// caught). The theorems of docs/theory.md §2 assume a deterministic expert (a one-hot distribution);
/// a stochastic one is accepted and the 0-1 loss becomes `1 − Σ_a E_t(a|s) π(a|s)`.
///
/// Any closure `Fn(usize, usize, &mut [f64])` is an expert:
/// ```
/// use apprentice::imitate::Expert;
/// let always_first = |_t: usize, _s: usize, out: &mut [f64]| {
///     out.fill(0.0);
///     out[0] = 1.0;
/// };
/// let mut d = [f64::NAN; 3];
/// always_first.distribution(0, 7, &mut d);
/// assert_eq!(d, [1.0, 0.0, 0.0]);
/// ```
pub trait Expert {
    /// Writes `E_t(·|s)` into `out`.
    fn distribution(&self, t: usize, state: usize, out: &mut [f64]);
    /// Whether the answer does not depend on `t` (lets algorithms tabulate it once).
    fn is_stationary(&self) -> bool {
        false
    }
}

impl<F: Fn(usize, usize, &mut [f64])> Expert for F {
    fn distribution(&self, t: usize, state: usize, out: &mut [f64]) {
        self(t, state, out)
    }
}

/// A deterministic stationary expert: one action per state (e.g. a BFS expert).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DeterministicExpert(pub Vec<u32>);

impl Expert for DeterministicExpert {
    fn distribution(&self, _t: usize, state: usize, out: &mut [f64]) {
        out.fill(0.0);
        if let Some(x) = self.0.get(state).and_then(|&a| out.get_mut(a as usize)) {
            *x = 1.0;
        }
    }
    fn is_stationary(&self) -> bool {
        true
    }
}

/// A stationary [`Policy`] as an expert.
#[derive(Debug, Clone, Copy)]
pub struct PolicyExpert<'a> {
    mdp: &'a Mdp,
    policy: &'a Policy,
}

/// The stationary policy `policy` of `mdp` as an expert; the policy is checked against `mdp`
/// (`PolicyError` for the wrong number of states or an action out of range). Tabulated on a
/// problem with another model, a state or action count that does not match leaves the
/// distribution unwritten, which [`ExpertTable::new`] reports as a malformed expert.
pub fn policy_expert<'a>(mdp: &'a Mdp, policy: &'a Policy) -> Result<PolicyExpert<'a>> {
    policy.check(mdp)?;
    Ok(PolicyExpert { mdp, policy })
}

impl Expert for PolicyExpert<'_> {
    fn distribution(&self, _t: usize, state: usize, out: &mut [f64]) {
        if state >= self.mdp.n_states() || out.len() != self.mdp.n_actions(state) {
            return;
        }
        for (a, o) in out.iter_mut().enumerate() {
            *o = self.policy.prob(self.mdp, state, a);
        }
    }
    fn is_stationary(&self) -> bool {
        true
    }
}

/// A [`NonStationaryPolicy`] (e.g. backward induction's optimal policy) as an expert.
#[derive(Debug, Clone, Copy)]
pub struct NonStationaryExpert<'a> {
    mdp: &'a Mdp,
    policy: &'a NonStationaryPolicy,
}

/// The non-stationary policy `policy` of `mdp` as an expert; every step is checked against
/// `mdp` (the number of steps against the problem's horizon when tabulated: a missing step
/// leaves the distribution unwritten, a malformed expert).
pub fn non_stationary_expert<'a>(
    mdp: &'a Mdp,
    policy: &'a NonStationaryPolicy,
) -> Result<NonStationaryExpert<'a>> {
    policy.check(mdp, policy.steps.len())?;
    Ok(NonStationaryExpert { mdp, policy })
}

impl Expert for NonStationaryExpert<'_> {
    fn distribution(&self, t: usize, state: usize, out: &mut [f64]) {
        if t >= self.policy.steps.len()
            || state >= self.mdp.n_states()
            || out.len() != self.mdp.n_actions(state)
        {
            return;
        }
        for (a, o) in out.iter_mut().enumerate() {
            *o = self.policy.steps[t].prob(self.mdp, state, a);
        }
    }
}

/// A validated tabulation of an expert on an [`ImitationProblem`]: one [`Policy`] per step (a
/// single one when the expert is stationary), deterministic policies when every distribution is
/// one-hot.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertTable {
    steps: Vec<Policy>,
    horizon: usize,
    deterministic: bool,
}

impl ExpertTable {
    /// Asks the expert for `E_t(·|s)` at every step (once if it says it is stationary) and state,
    /// and validates every answer. Errors name `expert` with the step and state: an entry not
    /// written, not finite or negative, or a sum off 1 by more than
    /// [`POLICY_SUM_TOLERANCE`]. Policy adapters are checked against the model first
    /// (`PolicyError` for a policy with the wrong number of states or steps).
    pub fn new(problem: &ImitationProblem, expert: &dyn Expert) -> Result<ExpertTable> {
        let mdp = problem.mdp();
        let horizon = problem.horizon();
        let n_tables = if expert.is_stationary() { 1 } else { horizon };
        let mut steps = Vec::with_capacity(n_tables);
        let mut deterministic = true;
        let mut buf = vec![0.0; mdp.max_actions()];
        for t in 0..n_tables {
            let mut rows = Vec::with_capacity(mdp.n_rows());
            let mut actions = Vec::with_capacity(mdp.n_states());
            for s in 0..mdp.n_states() {
                let k = mdp.n_actions(s);
                let out = &mut buf[..k];
                out.fill(f64::NAN);
                expert.distribution(t, s, out);
                check_distribution(out, t, s)?;
                let one_hot = out.iter().filter(|&&x| x != 0.0).count() == 1 && out.contains(&1.0);
                if one_hot {
                    actions.push(out.iter().position(|&x| x == 1.0).unwrap() as u32);
                } else {
                    deterministic = false;
                }
                rows.extend_from_slice(out);
            }
            steps.push((rows, actions));
        }
        let deterministic_all = deterministic;
        let steps = steps
            .into_iter()
            .map(|(rows, actions)| {
                if deterministic_all {
                    Policy::Deterministic(actions)
                } else {
                    Policy::Stochastic(rows)
                }
            })
            .collect();
        Ok(ExpertTable {
            steps,
            horizon,
            deterministic: deterministic_all,
        })
    }

    /// Validates a policy against the model first (so a policy with the wrong number of states
    /// is a `PolicyError`), then tabulates it.
    pub fn from_policy(problem: &ImitationProblem, policy: &Policy) -> Result<ExpertTable> {
        ExpertTable::new(problem, &policy_expert(problem.mdp(), policy)?)
    }

    /// Validates a non-stationary policy (steps = `T`, each fits the model), then tabulates it.
    pub fn from_non_stationary(
        problem: &ImitationProblem,
        policy: &NonStationaryPolicy,
    ) -> Result<ExpertTable> {
        policy.check(problem.mdp(), problem.horizon())?;
        ExpertTable::new(problem, &non_stationary_expert(problem.mdp(), policy)?)
    }

    /// The expert's policy at step `t`.
    #[inline]
    pub fn step(&self, t: usize) -> &Policy {
        &self.steps[if self.steps.len() == 1 { 0 } else { t }]
    }
    /// Whether one table serves every step.
    pub fn is_stationary(&self) -> bool {
        self.steps.len() == 1
    }
    /// Whether every distribution is one-hot (docs/theory.md's deterministic expert `π*`).
    pub fn is_deterministic(&self) -> bool {
        self.deterministic
    }
    /// The horizon `T`.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// The expert as a non-stationary policy of `T` steps.
    pub fn policy(&self) -> NonStationaryPolicy {
        NonStationaryPolicy {
            steps: (0..self.horizon).map(|t| self.step(t).clone()).collect(),
        }
    }
    /// `E_t(a|s)`.
    #[inline]
    pub fn prob(&self, mdp: &Mdp, t: usize, s: usize, a: usize) -> f64 {
        self.step(t).prob(mdp, s, a)
    }
    /// The expert's action `π*_t(s)` when it is deterministic.
    pub fn action(&self, t: usize, s: usize) -> Option<u32> {
        match self.step(t) {
            Policy::Deterministic(a) => Some(a[s]),
            Policy::Stochastic(_) => None,
        }
    }
    /// Draws an action from `E_t(·|s)` with a uniform number `u ∈ [0, 1)`.
    pub fn sample(&self, mdp: &Mdp, t: usize, s: usize, u: f64) -> usize {
        match self.step(t) {
            Policy::Deterministic(a) => a[s] as usize,
            Policy::Stochastic(p) => super::sampling::sample_index(&p[mdp.rows_of(s)], u),
        }
    }

    /// The 0-1 disagreement of a policy step `π_t` at `s`: `e(s) = 1 − Σ_a E_t(a|s) π_t(a|s)`
    /// (`1 − π_t(π*(s)|s)` for a deterministic expert).
    pub fn disagreement(&self, mdp: &Mdp, t: usize, s: usize, policy: &Policy) -> f64 {
        let mut agree = 0.0;
        self.step(t).for_each_action(mdp, s, |row, e| {
            agree += e * policy.prob(mdp, s, row - mdp.offsets()[s])
        });
        (1.0 - agree).max(0.0)
    }

    /// `ε_t = E_{s∼d^t}[e_{π_t}(s)]` for every step, on the given per-step distributions (the
    /// expert's for behaviour cloning, the learner's own for forward training and DAgger).
    pub fn errors_on(
        &self,
        problem: &ImitationProblem,
        policy: &NonStationaryPolicy,
        distributions: &FiniteHorizonOccupancy,
    ) -> Result<Vec<f64>> {
        let mdp = problem.mdp();
        policy.check(mdp, problem.horizon())?;
        Ok((0..problem.horizon())
            .map(|t| self.error_at(mdp, t, &distributions.states[t], &policy.steps[t]))
            .collect())
    }

    /// `ε_t = Σ_{s: d(s) > 0} d(s) e_{π_t}(s)` at one step (the summand of
    /// [`ExpertTable::errors_on`]; the policy is not checked).
    pub(crate) fn error_at(&self, mdp: &Mdp, t: usize, d: &[f64], policy: &Policy) -> f64 {
        d.iter()
            .enumerate()
            .filter(|(_, &d)| d > 0.0)
            .map(|(s, &d)| d * self.disagreement(mdp, t, s, policy))
            .sum()
    }

    /// The expert's cost-to-go `V^E_t` for `t = 0..=T` (exact backward DP; no per-step copies
    /// of a stationary expert).
    fn cost_to_go(&self, problem: &ImitationProblem) -> Result<Vec<Vec<f64>>> {
        if self.is_stationary() {
            problem.stationary_cost_to_go(self.step(0))
        } else {
            problem.cost_to_go(&self.policy())
        }
    }

    /// The expert's cost-to-go on the problem (exact backward DP).
    pub fn values(&self, problem: &ImitationProblem) -> Result<ExpertValues> {
        let v = self.cost_to_go(problem)?;
        let q = problem.q_costs_from(&v);
        let cost = initial_value(problem, &v[0]);
        Ok(ExpertValues { q, v, cost })
    }

    /// `(J(E), u)` with `u = max_{t,s,a} A^E_t(s, a)` over all states: the numbers of
    /// [`ExpertValues::cost`] and [`ExpertValues::max_advantage`]`(mdp, None)`, with the same
    /// arithmetic, without storing the `T` tables of `Q^E` (one value table per step instead).
    pub fn cost_and_max_advantage(&self, problem: &ImitationProblem) -> Result<(f64, f64)> {
        let mdp = problem.mdp();
        let costs = problem.costs();
        let v = self.cost_to_go(problem)?;
        let mut u = 0.0f64;
        for t in 0..problem.horizon() {
            for s in 0..mdp.n_states() {
                for row in mdp.rows_of(s) {
                    u = u.max(costs[row] + mdp.expect(row, &v[t + 1]) - v[t][s]);
                }
            }
        }
        Ok((initial_value(problem, &v[0]), u))
    }
}

/// `ρᵀ v`.
fn initial_value(problem: &ImitationProblem, v: &[f64]) -> f64 {
    problem
        .mdp()
        .initial()
        .iter()
        .zip(v)
        .map(|(r, x)| r * x)
        .sum()
}

fn check_distribution(out: &[f64], t: usize, s: usize) -> Result<()> {
    if let Some(a) = out.iter().position(|x| !x.is_finite() || *x < 0.0) {
        return Err(Error::setting(
            "expert",
            format!(
                "step {t}, state {s}: action {a} has probability {} (not written, not finite or negative)",
                out[a]
            ),
        ));
    }
    let sum: f64 = out.iter().sum();
    if (sum - 1.0).abs() > POLICY_SUM_TOLERANCE {
        return Err(Error::setting(
            "expert",
            format!("step {t}, state {s}: probabilities sum to {sum}, not 1"),
        ));
    }
    Ok(())
}

/// The expert's cost-to-go: `Q^E_t(s,a) = C(s,a) + E[V^E_{t+1}(s')]`, `V^E_t(s) = Σ_a E_t(a|s)
/// Q^E_t(s,a)`, `V^E_{T} ≡ 0` (0-based steps), and `J(E) = ρᵀV^E_0`.
#[derive(Debug, Clone, PartialEq)]
pub struct ExpertValues {
    /// `Q^E_t` per row, `t = 0..T`.
    pub q: Vec<Vec<f64>>,
    /// `V^E_t` per state, `t = 0..=T`.
    pub v: Vec<Vec<f64>>,
    /// `J(E)`.
    pub cost: f64,
}

impl ExpertValues {
    /// `A^E_t(s, a) = Q^E_t(s, a) − V^E_t(s)`.
    pub fn advantage(&self, mdp: &Mdp, t: usize, s: usize, a: usize) -> f64 {
        self.q[t][mdp.row(s, a)] - self.v[t][s]
    }

    /// docs/theory.md §2.2's `u = max_{t,s,a} A^E_t(s, a)`, over the states with positive probability
    /// under `reachable` at each step when given (the theorem's "states reachable by π"), else
    /// over all states. Never below 0 (the expert's own action has advantage 0 when it is
    /// deterministic).
    pub fn max_advantage(&self, mdp: &Mdp, reachable: Option<&FiniteHorizonOccupancy>) -> f64 {
        let mut u = 0.0f64;
        for t in 0..self.q.len() {
            for s in 0..mdp.n_states() {
                if let Some(d) = reachable {
                    if d.states[t][s] <= 0.0 {
                        continue;
                    }
                }
                for row in mdp.rows_of(s) {
                    u = u.max(self.q[t][row] - self.v[t][s]);
                }
            }
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::imitation::{absorbing_cliff, recovery_chain};

    fn problem() -> ImitationProblem {
        let f = recovery_chain(4, 0.1).unwrap().family;
        ImitationProblem::new(&f.mdp, None).unwrap()
    }

    #[test]
    fn malformed_experts_are_typed_errors() {
        let p = problem();
        let unwritten = |_t: usize, _s: usize, out: &mut [f64]| out[0] = 1.0;
        let negative = |_t: usize, _s: usize, out: &mut [f64]| {
            out[0] = 1.5;
            out[1] = -0.5;
        };
        let short = |_t: usize, _s: usize, out: &mut [f64]| {
            out[0] = 0.5;
            out[1] = 0.2;
        };
        let late = |t: usize, _s: usize, out: &mut [f64]| {
            out[0] = if t == 3 { f64::INFINITY } else { 1.0 };
            out[1] = 0.0;
        };
        for e in [
            &unwritten as &dyn Expert,
            &negative as &dyn Expert,
            &short as &dyn Expert,
            &late as &dyn Expert,
        ] {
            assert!(matches!(
                ExpertTable::new(&p, e),
                Err(Error::Setting { name: "expert", .. })
            ));
        }
        assert!(matches!(
            ExpertTable::from_policy(&p, &Policy::Deterministic(vec![0, 0, 0])),
            Err(Error::Policy(_))
        ));
        // An adapter for a smaller model, tabulated on this one: unwritten → malformed.
        let small = crate::envs::imitation::start_cliff(4, 0.1)
            .unwrap()
            .family
            .mdp;
        let one = Mdp::builder(1, 2)
            .transition(0, 0, 0, 1.0)
            .transition(0, 1, 0, 1.0)
            .rewards(crate::mdp::Rewards::PerRow(vec![0.0, 0.0]))
            .horizon(Some(4))
            .build()
            .unwrap();
        let pol = Policy::Deterministic(vec![0]);
        let e = policy_expert(&one, &pol).unwrap();
        assert!(matches!(
            ExpertTable::new(&p, &e),
            Err(Error::Setting { name: "expert", .. })
        ));
        assert!(policy_expert(&small, &pol).is_err());
        let ns = NonStationaryPolicy::repeat(Policy::Deterministic(vec![0, 0]), 3);
        let ns_e = non_stationary_expert(p.mdp(), &ns).unwrap();
        assert!(matches!(
            ExpertTable::new(&p, &ns_e),
            Err(Error::Setting { name: "expert", .. })
        ));
        assert!(matches!(
            ExpertTable::from_non_stationary(&p, &ns),
            Err(Error::Policy(_))
        ));
    }

    #[test]
    fn tabulation_and_values() {
        let p = problem();
        let e = ExpertTable::new(&p, &DeterministicExpert(vec![0, 0])).unwrap();
        assert!(e.is_stationary() && e.is_deterministic());
        let v = e.values(&p).unwrap();
        assert_eq!(v.cost, 0.0);
        // IL3: u = 1 (a wrong action costs 1, then the expert recovers).
        assert_eq!(v.max_advantage(p.mdp(), None), 1.0);
        let closure = |_t: usize, s: usize, out: &mut [f64]| {
            out[0] = if s == 0 { 0.5 } else { 1.0 };
            out[1] = 1.0 - out[0];
        };
        let st = ExpertTable::new(&p, &closure).unwrap();
        assert!(!st.is_deterministic() && !st.is_stationary());
        assert_eq!(
            st.disagreement(p.mdp(), 0, 0, &Policy::Deterministic(vec![0, 0])),
            0.5
        );
        // IL3′: u = T − 1.
        let f = absorbing_cliff(6, 0.1).unwrap().family;
        let q = ImitationProblem::new(&f.mdp, None).unwrap();
        let e = ExpertTable::new(&q, &DeterministicExpert(f.expert)).unwrap();
        assert_eq!(e.values(&q).unwrap().max_advantage(q.mdp(), None), 5.0);
    }
}
