//! Finite-horizon planning: backward induction and exact evaluation of (non-)stationary
//! policies by dynamic programming.
//!
//! Steps are 0-based: a policy acts at steps `t = 0..T`, and the return is
//! `J(π) = E[Σ_{t=0}^{T−1} γ^t r(s_t, a_t)]` with `s_0 ∼ ρ` (docs/theory.md §0 writes steps `1..T`; the
//! objects are the same). The discount `γ` of the model is used and may be 1.
//!
//! **Backward induction** (Bellman 1957; Puterman 1994 §4.5, `proofs/finite_horizon.md`):
//! `V_T = 0`, `Q_t(s,a) = r(s,a) + γ Σ_{s'} P(s'|s,a) V_{t+1}(s')`, `V_t(s) = max_a Q_t(s,a)`,
//! `π_t(s)` = the lowest maximising action. `π = (π_0, …, π_{T−1})` is optimal among all
//! history-dependent policies, and `V_0(s)` is the optimal `T`-step value from `s`.
//!
//! **Evaluation**: the same recursion with the policy's expectation in place of the max:
//! `V^π_t(s) = Σ_a π_t(a|s) Q^π_t(s,a)`, and `J(π) = ρᵀ V^π_0`.
//!
//! Both are exact up to floating-point rounding; the reported `bound` is a proven allowance for
//! that rounding (`Σ_t γ^t · slack_t`, with the per-backup slack of
//! [`rounding_slack`]). Cost: O(T · nnz) time, O(T · S)
//! memory for the values (plus O(T · rows) if Q-values are stored). That memory is estimated
//! before anything is allocated and a request above the memory budget
//! ([`check_budget`](super::check_budget): `APPRENTICE_MEMORY_BUDGET`, default 4 GiB) is refused
//! with one line naming the horizon, the estimate and the budget.
//!
//! ```
//! use apprentice::mdp::{Mdp, Rewards};
//! use apprentice::plan::finite_horizon::BackwardInduction;
//! // State 0: action 0 stays (reward 0), action 1 moves to state 1; state 1 pays 1 per step.
//! let mdp = Mdp::builder(2, 2)
//!     .transition(0, 0, 0, 1.0).transition(0, 1, 1, 1.0)
//!     .transition(1, 0, 1, 1.0).transition(1, 1, 1, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0, 1.0]))
//!     .horizon(Some(3))
//!     .initial(vec![1.0, 0.0])
//!     .build()?;
//! let sol = BackwardInduction::default().solve(&mdp)?;
//! // Move at step 0, then collect 1 at steps 1 and 2: J = 2 (γ = 1).
//! assert_eq!(sol.actions[0][0], 1);
//! assert!((sol.objective - 2.0).abs() < 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::bellman::best_backup;
use super::certificate::rounding_slack;
use crate::error::{Error, Result};
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};
use crate::numeric::dot;

/// The horizon to use: `requested` if given (it must be at least 1), else the model's.
pub fn resolve_horizon(mdp: &Mdp, requested: Option<usize>) -> Result<usize> {
    match requested.or(mdp.horizon()) {
        Some(0) => Err(Error::setting("horizon", "must be at least 1")),
        Some(t) => Ok(t),
        None => Err(Error::Unsupported(
            "finite-horizon methods need a horizon: the model has none and none was requested"
                .into(),
        )),
    }
}

/// Settings of backward induction: `BackwardInduction::default().with_horizon(10)...`,
/// checked by [`BackwardInduction::check`] at the start of [`BackwardInduction::solve`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct BackwardInduction {
    /// Horizon `T`; `None` uses the model's horizon (an error if it has none).
    pub horizon: Option<usize>,
    /// Keep `Q_t` for every step (memory O(T · rows)).
    pub store_q_values: bool,
}

/// The optimal non-stationary policy of a finite-horizon model with its values.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct FiniteHorizonSolution {
    /// The horizon `T`.
    pub horizon: usize,
    /// `V_t` for `t = 0..=T` (`values[T]` is 0).
    pub values: Vec<Vec<f64>>,
    /// Optimal action `π_t(s)` for `t = 0..T` (ties → lowest action).
    pub actions: Vec<Vec<u32>>,
    /// `Q_t` for `t = 0..T`, when requested.
    pub q_values: Option<Vec<Vec<f64>>>,
    /// `J* = ρᵀ V_0`.
    pub objective: f64,
    /// Proven rounding allowance: `‖values[t] − V*_t‖∞ ≤ bound` for every `t`.
    pub bound: f64,
    /// Backward steps done (the horizon).
    pub iterations: usize,
    /// Always [`Termination::Direct`](super::Termination::Direct): backward induction is a
    /// direct method.
    pub termination: super::Termination,
}

impl FiniteHorizonSolution {
    /// The optimal policy as a [`NonStationaryPolicy`] of deterministic steps.
    pub fn policy(&self) -> NonStationaryPolicy {
        NonStationaryPolicy {
            steps: self
                .actions
                .iter()
                .map(|a| Policy::Deterministic(a.clone()))
                .collect(),
        }
    }
}

impl BackwardInduction {
    /// Sets the horizon explicitly.
    pub fn with_horizon(mut self, horizon: usize) -> Self {
        self.horizon = Some(horizon);
        self
    }
    /// Keeps (or not) `Q_t` for every step.
    pub fn with_store_q_values(mut self, store: bool) -> Self {
        self.store_q_values = store;
        self
    }

    /// Checks the settings: a `horizon` (when given) of at least 1. The error names the field.
    pub fn check(&self) -> Result<()> {
        crate::error::check_limit("horizon", self.horizon)
    }

    /// Runs backward induction (for the model's own horizon unless one is set).
    pub fn solve(&self, mdp: &Mdp) -> Result<FiniteHorizonSolution> {
        self.check()?;
        let horizon = resolve_horizon(mdp, self.horizon)?;
        let n = mdp.n_states();
        // Values (T+1)·S·8 bytes, actions T·S·4, stored Q-values T·rows·8.
        let q = if self.store_q_values {
            super::bytes3(horizon, mdp.n_rows(), 8)
        } else {
            0
        };
        super::check_budget(
            &format!("backward induction over horizon {horizon} × {n} states"),
            super::bytes3(horizon.saturating_add(1), n, 8)
                .saturating_add(super::bytes3(horizon, n, 4))
                .saturating_add(q),
        )?;
        let g = mdp.discount();
        let mut values = vec![vec![0.0; n]; horizon + 1];
        let mut actions = vec![vec![0u32; n]; horizon];
        let mut q_store = self.store_q_values.then(|| vec![Vec::new(); horizon]);
        let mut err = 0.0f64; // rounding allowance at step t+1
        for t in (0..horizon).rev() {
            let (head, tail) = values.split_at_mut(t + 1);
            let next = &tail[0];
            let cur = &mut head[t];
            for s in 0..n {
                let (q, a) = best_backup(mdp, s, next);
                cur[s] = q;
                actions[t][s] = a;
            }
            if let Some(s) = cur.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    context: format!("backward induction, step {t}, state {s}"),
                });
            }
            err = rounding_slack(mdp, next, cur) + g * err;
            if let Some(qs) = q_store.as_mut() {
                qs[t] = super::bellman::q_values(mdp, next);
            }
        }
        let objective = dot(mdp.initial(), &values[0]);
        Ok(FiniteHorizonSolution {
            horizon,
            values,
            actions,
            q_values: q_store,
            objective,
            bound: err,
            iterations: horizon,
            termination: super::Termination::Direct,
        })
    }
}

/// Values of a policy over a finite horizon.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct FiniteHorizonEvaluation {
    /// The horizon `T`.
    pub horizon: usize,
    /// `V^π_t` for `t = 0..=T` (`values[T]` is 0).
    pub values: Vec<Vec<f64>>,
    /// `J(π) = ρᵀ V^π_0`.
    pub objective: f64,
    /// Proven rounding allowance on every `values[t]` (sup-norm).
    pub bound: f64,
}

impl FiniteHorizonEvaluation {
    /// `Q^π_t(s,a) = r(s,a) + γ P(·|s,a)·V^π_{t+1}` for every row, `t < T`.
    pub fn q_values(&self, mdp: &Mdp, t: usize) -> Vec<f64> {
        super::bellman::q_values(mdp, &self.values[t + 1])
    }
}

/// Exact finite-horizon evaluation of a non-stationary policy; the horizon is the number of
/// steps of the policy, which must equal the model's horizon when the model has one.
pub fn evaluate_finite_horizon(
    mdp: &Mdp,
    policy: &NonStationaryPolicy,
) -> Result<FiniteHorizonEvaluation> {
    let horizon = policy.check_own_horizon(mdp)?;
    evaluate_steps(mdp, horizon, |t| &policy.steps[t])
}

/// Exact `T`-step evaluation of a stationary policy (`horizon` defaults to the model's).
pub fn evaluate_stationary_finite_horizon(
    mdp: &Mdp,
    policy: &Policy,
    horizon: Option<usize>,
) -> Result<FiniteHorizonEvaluation> {
    let horizon = resolve_horizon(mdp, horizon)?;
    policy.check(mdp)?;
    evaluate_steps(mdp, horizon, |_| policy)
}

fn evaluate_steps<'a>(
    mdp: &Mdp,
    horizon: usize,
    step: impl Fn(usize) -> &'a Policy,
) -> Result<FiniteHorizonEvaluation> {
    let n = mdp.n_states();
    let g = mdp.discount();
    super::check_budget(
        &format!("finite-horizon evaluation over horizon {horizon} × {n} states"),
        super::bytes3(horizon.saturating_add(1), n, 8),
    )?;
    let mut values = vec![vec![0.0; n]; horizon + 1];
    let mut err = 0.0f64;
    for t in (0..horizon).rev() {
        let (head, tail) = values.split_at_mut(t + 1);
        let next = &tail[0];
        step(t).apply_bellman(mdp, next, &mut head[t]);
        if let Some(s) = head[t].iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                context: format!("finite-horizon evaluation, step {t}, state {s}"),
            });
        }
        err = rounding_slack(mdp, next, &head[t]) + g * err;
    }
    let objective = dot(mdp.initial(), &values[0]);
    Ok(FiniteHorizonEvaluation {
        horizon,
        values,
        objective,
        bound: err,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::PolicyError;
    use crate::mdp::Rewards;

    fn chain(horizon: Option<usize>, discount: f64) -> Mdp {
        Mdp::builder(2, 2)
            .transition(0, 0, 0, 1.0)
            .transition(0, 1, 1, 1.0)
            .transition(1, 0, 1, 1.0)
            .transition(1, 1, 0, 1.0)
            .rewards(Rewards::PerState(vec![0.0, 1.0]))
            .discount(discount)
            .horizon(horizon)
            .build()
            .unwrap()
    }

    #[test]
    fn needs_a_horizon() {
        let m = chain(None, 0.9);
        assert!(matches!(
            BackwardInduction::default().solve(&m),
            Err(Error::Unsupported(_))
        ));
        assert!(matches!(
            BackwardInduction::default().with_horizon(0).solve(&m),
            Err(Error::Setting {
                name: "horizon",
                ..
            })
        ));
        // An explicit horizon works on a discounted model.
        let s = BackwardInduction::default()
            .with_horizon(2)
            .solve(&m)
            .unwrap();
        assert_eq!(s.values.len(), 3);
    }

    #[test]
    fn closed_form_two_state() {
        // From state 0 the best is to move at once, then stay: J = Σ_{t=1}^{T−1} γ^t.
        let g = 0.5;
        let m = chain(Some(4), g).with_initial(vec![1.0, 0.0]).unwrap();
        let s = BackwardInduction {
            store_q_values: true,
            ..Default::default()
        }
        .solve(&m)
        .unwrap();
        let expected: f64 = (1..4).map(|t| g.powi(t)).sum();
        assert!((s.objective - expected).abs() < 1e-15);
        assert_eq!(s.actions[0], vec![1, 0]);
        // At the last step nothing matters for state 0 (both actions give 0): tie → action 0.
        assert_eq!(s.actions[3], vec![0, 0]);
        assert_eq!(s.q_values.as_ref().unwrap().len(), 4);
        assert!(s.bound > 0.0 && s.bound < 1e-13);
    }

    /// A horizon of 10⁹ on a 2-state model needs ≈ 24 GB for the values and actions (by hand:
    /// (10⁹+1)·2·8 + 10⁹·2·4 bytes), above the default 4 GiB budget: refused before allocating,
    /// with the horizon and the budget named; the evaluation likewise (16 GB of values).
    #[test]
    fn huge_horizons_are_refused_before_allocating() {
        if std::env::var_os("APPRENTICE_MEMORY_BUDGET").is_some() {
            return; // the test is about the default budget
        }
        let m = chain(Some(1_000_000_000), 1.0);
        let e = BackwardInduction::default()
            .solve(&m)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("horizon 1000000000") && e.contains("memory budget of 4.0 GiB"),
            "{e}"
        );
        assert!(e.contains("22.4 GiB"), "{e}");
        let e = evaluate_stationary_finite_horizon(&m, &Policy::Deterministic(vec![0, 0]), None)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("horizon 1000000000") && e.contains("APPRENTICE_MEMORY_BUDGET"),
            "{e}"
        );
    }

    #[test]
    fn overflow_is_an_error() {
        let m = Mdp::builder(1, 1)
            .transition(0, 0, 0, 1.0)
            .rewards(Rewards::PerRow(vec![1e308]))
            .horizon(Some(3))
            .build()
            .unwrap();
        assert!(matches!(
            BackwardInduction::default().solve(&m),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            evaluate_stationary_finite_horizon(&m, &Policy::Deterministic(vec![0]), None),
            Err(Error::NonFinite { .. })
        ));
    }

    #[test]
    fn evaluation_step_count_is_checked() {
        let m = chain(Some(3), 1.0);
        let p = NonStationaryPolicy::repeat(Policy::Deterministic(vec![0, 0]), 2);
        assert!(matches!(
            evaluate_finite_horizon(&m, &p),
            Err(Error::Policy(PolicyError::Steps {
                expected: 3,
                found: 2
            }))
        ));
        let empty = NonStationaryPolicy { steps: vec![] };
        assert!(evaluate_finite_horizon(&m, &empty).is_err());
        let bad = NonStationaryPolicy::repeat(Policy::Deterministic(vec![0, 5]), 3);
        assert!(matches!(
            evaluate_finite_horizon(&m, &bad),
            Err(Error::Policy(PolicyError::ActionOutOfRange { .. }))
        ));
        let ev = evaluate_stationary_finite_horizon(&m, &Policy::Deterministic(vec![1, 0]), None)
            .unwrap();
        // Uniform start: from 0 move then stay (0 + 1 + 1), from 1 stay (1 + 1 + 1).
        assert!((ev.objective - 2.5).abs() < 1e-15);
    }
}
