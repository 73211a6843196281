//! Policies: deterministic, stochastic and non-stationary, and the objects they induce
//! (`P_π`, `r_π`, `T_π`).

use faer::sparse::{SparseRowMat, SymbolicSparseRowMat};

use super::Mdp;
use crate::error::PolicyError;

/// Tolerance on a stochastic policy's per-state sums.
pub const POLICY_SUM_TOLERANCE: f64 = 1e-9;

/// A stationary Markov policy.
#[derive(Debug, Clone, PartialEq)]
pub enum Policy {
    /// One action index per state.
    Deterministic(Vec<u32>),
    /// One probability per state-action row (state-major, like the transition rows); the
    /// probabilities of each state's rows sum to 1.
    Stochastic(Vec<f64>),
}

/// A Markov policy that may change with the time step: `steps[t]` acts at step `t` (0-based).
#[derive(Debug, Clone, PartialEq)]
pub struct NonStationaryPolicy {
    /// The policy of each step, `steps[t]` for `t = 0..T`.
    pub steps: Vec<Policy>,
}

impl Policy {
    /// A validated deterministic policy.
    pub fn deterministic(mdp: &Mdp, actions: Vec<u32>) -> Result<Policy, PolicyError> {
        let p = Policy::Deterministic(actions);
        p.check(mdp)?;
        Ok(p)
    }

    /// A validated stochastic policy from per-row probabilities.
    pub fn stochastic(mdp: &Mdp, row_probs: Vec<f64>) -> Result<Policy, PolicyError> {
        let p = Policy::Stochastic(row_probs);
        p.check(mdp)?;
        Ok(p)
    }

    /// A validated stochastic policy from one probability vector per state.
    pub fn from_state_distributions(mdp: &Mdp, probs: &[Vec<f64>]) -> Result<Policy, PolicyError> {
        if probs.len() != mdp.n_states() {
            return Err(PolicyError::Length {
                what: "states",
                expected: mdp.n_states(),
                found: probs.len(),
            });
        }
        let mut rows = Vec::with_capacity(mdp.n_rows());
        for (s, p) in probs.iter().enumerate() {
            if p.len() != mdp.n_actions(s) {
                return Err(PolicyError::BadDistribution {
                    state: s,
                    reason: format!("has {} entries for {} actions", p.len(), mdp.n_actions(s)),
                });
            }
            rows.extend_from_slice(p);
        }
        Policy::stochastic(mdp, rows)
    }

    /// The uniformly random policy.
    pub fn uniform(mdp: &Mdp) -> Policy {
        let mut rows = Vec::with_capacity(mdp.n_rows());
        for s in 0..mdp.n_states() {
            let a = mdp.n_actions(s);
            rows.extend(std::iter::repeat_n(1.0 / a as f64, a));
        }
        Policy::Stochastic(rows)
    }

    /// Checks that the policy fits the model.
    pub fn check(&self, mdp: &Mdp) -> Result<(), PolicyError> {
        match self {
            Policy::Deterministic(acts) => {
                if acts.len() != mdp.n_states() {
                    return Err(PolicyError::Length {
                        what: "states",
                        expected: mdp.n_states(),
                        found: acts.len(),
                    });
                }
                for (s, &a) in acts.iter().enumerate() {
                    if a as usize >= mdp.n_actions(s) {
                        return Err(PolicyError::ActionOutOfRange {
                            state: s,
                            action: a as usize,
                            n_actions: mdp.n_actions(s),
                        });
                    }
                }
            }
            Policy::Stochastic(p) => {
                if p.len() != mdp.n_rows() {
                    return Err(PolicyError::Length {
                        what: "state-action probabilities",
                        expected: mdp.n_rows(),
                        found: p.len(),
                    });
                }
                for s in 0..mdp.n_states() {
                    let ps = &p[mdp.rows_of(s)];
                    if let Some(a) = ps.iter().position(|x| !x.is_finite() || *x < 0.0) {
                        return Err(PolicyError::BadDistribution {
                            state: s,
                            reason: format!(
                                "give action {a} probability {}",
                                crate::error::Num(ps[a])
                            ),
                        });
                    }
                    let sum: f64 = ps.iter().sum();
                    if (sum - 1.0).abs() > POLICY_SUM_TOLERANCE {
                        return Err(PolicyError::BadDistribution {
                            state: s,
                            reason: format!("sum to {}, not 1", crate::error::Num(sum)),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// Whether the policy is deterministic.
    pub fn is_deterministic(&self) -> bool {
        matches!(self, Policy::Deterministic(_))
    }

    /// `π(a|s)`.
    pub fn prob(&self, mdp: &Mdp, s: usize, a: usize) -> f64 {
        match self {
            Policy::Deterministic(acts) => f64::from(acts[s] as usize == a),
            Policy::Stochastic(p) => p[mdp.row(s, a)],
        }
    }

    /// Calls `f(row, π(a|s))` for each action of `s` with positive probability.
    #[inline]
    pub fn for_each_action(&self, mdp: &Mdp, s: usize, mut f: impl FnMut(usize, f64)) {
        match self {
            Policy::Deterministic(acts) => f(mdp.row(s, acts[s] as usize), 1.0),
            Policy::Stochastic(p) => {
                for row in mdp.rows_of(s) {
                    if p[row] > 0.0 {
                        f(row, p[row]);
                    }
                }
            }
        }
    }

    /// Per-row probabilities `π(a|s)` (state-major).
    pub fn row_probs(&self, mdp: &Mdp) -> Vec<f64> {
        match self {
            Policy::Stochastic(p) => p.clone(),
            Policy::Deterministic(acts) => {
                let mut out = vec![0.0; mdp.n_rows()];
                for (s, &a) in acts.iter().enumerate() {
                    out[mdp.row(s, a as usize)] = 1.0;
                }
                out
            }
        }
    }

    /// Action distribution at state `s`.
    pub fn action_probs(&self, mdp: &Mdp, s: usize) -> Vec<f64> {
        (0..mdp.n_actions(s))
            .map(|a| self.prob(mdp, s, a))
            .collect()
    }

    /// The most probable action per state (ties → lowest index).
    pub fn greedy_actions(&self, mdp: &Mdp) -> Vec<u32> {
        match self {
            Policy::Deterministic(a) => a.clone(),
            Policy::Stochastic(p) => (0..mdp.n_states())
                .map(|s| argmax(&p[mdp.rows_of(s)]) as u32)
                .collect(),
        }
    }

    /// `r_π(s) = Σ_a π(a|s) r(s,a)`.
    pub fn reward_vector(&self, mdp: &Mdp) -> Vec<f64> {
        let r = mdp.rewards();
        (0..mdp.n_states())
            .map(|s| {
                let mut acc = 0.0;
                self.for_each_action(mdp, s, |row, p| acc += p * r[row]);
                acc
            })
            .collect()
    }

    /// `(T_π v)(s) = Σ_a π(a|s)[r(s,a) + γ P(·|s,a)·v]`, written into `out`.
    pub fn apply_bellman(&self, mdp: &Mdp, v: &[f64], out: &mut [f64]) {
        for (s, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            self.for_each_action(mdp, s, |row, p| acc += p * mdp.backup(row, v));
            *o = acc;
        }
    }

    /// The state-to-state matrix `P_π(s, s') = Σ_a π(a|s) P(s'|s,a)` (S × S, row-major).
    pub fn transition_matrix(&self, mdp: &Mdp) -> SparseRowMat<u32, f64> {
        let n = mdp.n_states();
        let mut row_ptr = Vec::with_capacity(n + 1);
        row_ptr.push(0u32);
        let mut cols: Vec<u32> = Vec::new();
        let mut vals: Vec<f64> = Vec::new();
        let mut pairs: Vec<(u32, f64)> = Vec::new();
        for s in 0..n {
            pairs.clear();
            let mut n_rows = 0;
            self.for_each_action(mdp, s, |row, p| {
                n_rows += 1;
                let (ns, ps) = mdp.successors(row);
                pairs.extend(ns.iter().zip(ps).map(|(&c, &q)| (c, p * q)));
            });
            if n_rows > 1 {
                pairs.sort_by_key(|x| x.0);
            }
            let start = cols.len();
            for &(c, q) in &pairs {
                if cols.len() > start && *cols.last().unwrap() == c {
                    *vals.last_mut().unwrap() += q;
                } else {
                    cols.push(c);
                    vals.push(q);
                }
            }
            row_ptr.push(cols.len() as u32);
        }
        // Columns are strictly increasing per row and < n, so this cannot panic.
        let sym = SymbolicSparseRowMat::new_checked(n, n, row_ptr, None, cols);
        SparseRowMat::new(sym, vals)
    }
}

impl NonStationaryPolicy {
    /// Checks the policy on its own horizon (its number of steps, at least 1, which must be
    /// the model's horizon when the model has one) and returns that horizon.
    pub(crate) fn check_own_horizon(&self, mdp: &Mdp) -> Result<usize, PolicyError> {
        let horizon = self.steps.len();
        if horizon == 0 {
            return Err(PolicyError::Steps {
                expected: mdp.horizon().unwrap_or(1),
                found: 0,
            });
        }
        self.check(mdp, mdp.horizon().unwrap_or(horizon))?;
        Ok(horizon)
    }

    /// Checks every step against the model and the number of steps against `horizon`.
    pub fn check(&self, mdp: &Mdp, horizon: usize) -> Result<(), PolicyError> {
        if self.steps.len() != horizon {
            return Err(PolicyError::Steps {
                expected: horizon,
                found: self.steps.len(),
            });
        }
        // A step equal to the previous (checked) one needs no second check: `repeat` and the
        // stationary learners of `imitate` give T equal steps, and comparing is cheaper than
        // checking (a NaN never compares equal, so it is still caught).
        let mut previous: Option<&Policy> = None;
        for p in &self.steps {
            if previous != Some(p) {
                p.check(mdp)?;
            }
            previous = Some(p);
        }
        Ok(())
    }

    /// A stationary policy repeated for `horizon` steps.
    pub fn repeat(policy: Policy, horizon: usize) -> Self {
        NonStationaryPolicy {
            steps: vec![policy; horizon],
        }
    }
}

/// Index of the largest entry; ties break to the lowest index. NaN entries are never chosen
/// over a number.
pub fn argmax(x: &[f64]) -> usize {
    let mut best = 0;
    for (i, &v) in x.iter().enumerate().skip(1) {
        if v > x[best] || x[best].is_nan() {
            best = i;
        }
    }
    best
}
