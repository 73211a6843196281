//! The finite-horizon imitation problem: the model with its horizon, the costs `C = −r ∈ [0, 1]`,
//! the observation map of the learner class, and exact evaluation (`J(π)`, `d^t_π`, `Q^E_t`)
//! by backward and forward dynamic programming.

use std::ops::Range;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};
use crate::measure::occupancy::{finite_horizon_occupancy, FiniteHorizonOccupancy};
use crate::plan::finite_horizon::{
    evaluate_finite_horizon, evaluate_stationary_finite_horizon, resolve_horizon,
};

#[derive(Debug)]
struct ObservationInner {
    of_state: Vec<u32>,
    /// `offsets[o]` = first row of observation `o` in an observation-major table.
    offsets: Vec<usize>,
}

/// The observation map `o(s)` of the per-observation tabular learner class `π(a|o)`. States
/// that share an observation must have the same number of actions; every observation in
/// `0..n_observations` must be used by some state. Cheap to clone (shared).
#[derive(Debug, Clone)]
pub struct ObservationMap {
    inner: Arc<ObservationInner>,
}

impl PartialEq for ObservationMap {
    fn eq(&self, other: &Self) -> bool {
        self.inner.of_state == other.inner.of_state && self.inner.offsets == other.inner.offsets
    }
}

impl ObservationMap {
    /// Every state is its own observation (the fully observed tabular class).
    pub fn identity(mdp: &Mdp) -> ObservationMap {
        let of_state = (0..mdp.n_states() as u32).collect();
        ObservationMap {
            inner: Arc::new(ObservationInner {
                of_state,
                offsets: mdp.offsets().to_vec(),
            }),
        }
    }

    /// A validated observation map: `of_state[s] = o(s)`. Errors (naming `observations`): the
    /// length is not the number of states, an observation in `0..max + 1` has no state, or two
    /// states with the same observation have different numbers of actions.
    pub fn new(mdp: &Mdp, of_state: Vec<u32>) -> Result<ObservationMap> {
        if of_state.len() != mdp.n_states() {
            return Err(Error::setting(
                "observations",
                format!(
                    "has {} entries, the model has {} states",
                    of_state.len(),
                    mdp.n_states()
                ),
            ));
        }
        let n_obs = of_state.iter().map(|&o| o as usize + 1).max().unwrap_or(0);
        let mut actions: Vec<Option<(usize, usize)>> = vec![None; n_obs];
        for (s, &o) in of_state.iter().enumerate() {
            let k = mdp.n_actions(s);
            match actions[o as usize] {
                None => actions[o as usize] = Some((k, s)),
                Some((k0, s0)) if k0 != k => {
                    return Err(Error::setting(
                        "observations",
                        format!(
                        "states {s0} and {s} share observation {o} but have {k0} and {k} actions"
                    ),
                    ))
                }
                _ => {}
            }
        }
        let mut offsets = Vec::with_capacity(n_obs + 1);
        offsets.push(0);
        for (o, a) in actions.iter().enumerate() {
            match a {
                None => {
                    return Err(Error::setting(
                        "observations",
                        format!("observation {o} is not the observation of any state"),
                    ))
                }
                Some((k, _)) => offsets.push(offsets[o] + k),
            }
        }
        Ok(ObservationMap {
            inner: Arc::new(ObservationInner { of_state, offsets }),
        })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.inner.of_state.len()
    }
    /// Number of observations `|O|`.
    pub fn n_observations(&self) -> usize {
        self.inner.offsets.len() - 1
    }
    /// `o(s)`.
    #[inline]
    pub fn observation(&self, s: usize) -> usize {
        self.inner.of_state[s] as usize
    }
    /// The observation of every state.
    pub fn of_state(&self) -> &[u32] {
        &self.inner.of_state
    }
    /// Number of actions at observation `o`.
    pub fn n_actions(&self, o: usize) -> usize {
        self.inner.offsets[o + 1] - self.inner.offsets[o]
    }
    /// The number of actions of every observation (what
    /// [`NearestLabelled::check`](crate::measure::NearestLabelled::check) checks a metric against).
    pub fn action_counts(&self) -> Vec<usize> {
        (0..self.n_observations())
            .map(|o| self.n_actions(o))
            .collect()
    }
    /// Number of observation-action pairs (rows of an observation-major table).
    pub fn n_rows(&self) -> usize {
        *self.inner.offsets.last().unwrap()
    }
    /// The rows of observation `o` in an observation-major table.
    #[inline]
    pub fn rows_of(&self, o: usize) -> Range<usize> {
        self.inner.offsets[o]..self.inner.offsets[o + 1]
    }
    /// The observation-major row of `(o(s), a)`.
    #[inline]
    pub fn row(&self, s: usize, a: usize) -> usize {
        self.inner.offsets[self.observation(s)] + a
    }
}

/// A finite-horizon imitation problem (docs/theory.md §0): an undiscounted model (`γ = 1`) with horizon
/// `T ≥ 1`, whose rewards are minus the costs, `C(s, a) = −r(s, a) ∈ [0, 1]`, and an observation
/// map for the learner class. `J(π) = E[Σ_{t=1}^T C(s_t, a_t)]`.
///
/// **Cost convention.** Costs are the negated rewards of the model (as in
/// [`crate::envs::navigation`] and [`crate::envs::imitation`]), so every planner and evaluator
/// of [`crate::plan`] applies unchanged and `J(π) = −(the model's return)`. Every cost must lie
/// in `[0, 1]` (the theorems of docs/theory.md §2 assume it); `−0.0` is accepted as 0.
#[derive(Debug, Clone)]
pub struct ImitationProblem {
    mdp: Mdp,
    horizon: usize,
    costs: Vec<f64>,
    observations: ObservationMap,
}

impl ImitationProblem {
    /// The problem for `mdp` with horizon `horizon` (default: the model's), fully observed.
    /// Errors: horizon 0 or missing (`horizon`), a discount other than 1 (`discount`), a cost
    /// outside `[0, 1]` or not finite (`costs`, naming the row).
    ///
    /// Memory: the algorithms keep per-step tables (`Q^E_t`, `V^E_t`, `d^t`, a non-stationary
    /// expert), about `8·(T + 1)·(2·rows + 2·states)` bytes; a horizon for which that exceeds
    /// the memory budget ([`crate::budget::check_budget`]) is refused here, before anything is
    /// allocated, so every caller is protected.
    pub fn new(mdp: &Mdp, horizon: Option<usize>) -> Result<ImitationProblem> {
        if let Some(t) = horizon.or(mdp.horizon()) {
            crate::budget::check_budget(
                &format!(
                    "imitation with horizon {t} on {} states and {} state-action rows (8·(horizon + 1)·(2·rows + 2·states) bytes of per-step tables)",
                    mdp.n_states(),
                    mdp.n_rows()
                ),
                crate::budget::product(&[
                    t.saturating_add(1),
                    2 * (mdp.n_rows() + mdp.n_states()),
                    8,
                ]),
            )?;
        }
        let horizon = resolve_horizon(mdp, horizon)?;
        if mdp.discount() != 1.0 {
            return Err(Error::setting(
                "discount",
                format!(
                    "imitation learning is undiscounted (docs/theory.md §0, §2.7): the model has γ = {}",
                    mdp.discount()
                ),
            ));
        }
        let mut costs = Vec::with_capacity(mdp.n_rows());
        for s in 0..mdp.n_states() {
            for row in mdp.rows_of(s) {
                let c = -mdp.rewards()[row];
                if !(c.is_finite() && (0.0..=1.0).contains(&c)) {
                    return Err(Error::setting(
                        "costs",
                        format!(
                            "state {s}, action {}: cost {c} (= −reward) is not in [0, 1]",
                            row - mdp.offsets()[s]
                        ),
                    ));
                }
                costs.push(c + 0.0);
            }
        }
        let model = mdp.with_horizon(Some(horizon))?;
        Ok(ImitationProblem {
            observations: ObservationMap::identity(mdp),
            mdp: model,
            horizon,
            costs,
        })
    }

    /// The same problem with another observation map (it must be for this model).
    pub fn with_observations(mut self, observations: ObservationMap) -> Result<ImitationProblem> {
        if observations.n_states() != self.mdp.n_states() {
            return Err(Error::setting(
                "observations",
                format!(
                    "map is for {} states, the model has {}",
                    observations.n_states(),
                    self.mdp.n_states()
                ),
            ));
        }
        for s in 0..self.mdp.n_states() {
            if observations.n_actions(observations.observation(s)) != self.mdp.n_actions(s) {
                return Err(Error::setting(
                    "observations",
                    format!("state {s}: action count differs from its observation's"),
                ));
            }
        }
        self.observations = observations;
        Ok(self)
    }

    /// The same problem with the observation map `of_state` (validated by
    /// [`ObservationMap::new`]).
    pub fn with_observation_map(self, of_state: Vec<u32>) -> Result<ImitationProblem> {
        let map = ObservationMap::new(&self.mdp, of_state)?;
        self.with_observations(map)
    }

    /// The model (its horizon is `T`).
    pub fn mdp(&self) -> &Mdp {
        &self.mdp
    }
    /// The horizon `T`.
    pub fn horizon(&self) -> usize {
        self.horizon
    }
    /// Costs `C(s, a)` per row.
    pub fn costs(&self) -> &[f64] {
        &self.costs
    }
    /// The observation map.
    pub fn observations(&self) -> &ObservationMap {
        &self.observations
    }

    /// `J(π) = E[Σ_t C]` of a non-stationary policy with `T` steps (exact, backward DP).
    pub fn cost(&self, policy: &NonStationaryPolicy) -> Result<f64> {
        Ok(-evaluate_finite_horizon(&self.mdp, policy)?.objective)
    }

    /// `J(π)` of a stationary policy used at every step.
    pub fn stationary_cost(&self, policy: &Policy) -> Result<f64> {
        Ok(-evaluate_stationary_finite_horizon(&self.mdp, policy, Some(self.horizon))?.objective)
    }

    /// The cost-to-go `V^π_t(s) = E[Σ_{k ≥ t} C]` for `t = 0..=T` (index `T` is 0).
    pub fn cost_to_go(&self, policy: &NonStationaryPolicy) -> Result<Vec<Vec<f64>>> {
        let ev = evaluate_finite_horizon(&self.mdp, policy)?;
        Ok(ev
            .values
            .into_iter()
            .map(|v| v.into_iter().map(|x| -x).collect())
            .collect())
    }

    /// The cost-to-go of a stationary policy used at every step, `t = 0..=T` (index `T` is 0).
    pub fn stationary_cost_to_go(&self, policy: &Policy) -> Result<Vec<Vec<f64>>> {
        let ev = evaluate_stationary_finite_horizon(&self.mdp, policy, Some(self.horizon))?;
        Ok(ev
            .values
            .into_iter()
            .map(|v| v.into_iter().map(|x| -x).collect())
            .collect())
    }

    /// `Q^π_t(s, a) = C(s, a) + Σ_{s'} P(s'|s,a) V^π_{t+1}(s')` per row, for `t = 0..T`.
    pub fn q_costs(&self, policy: &NonStationaryPolicy) -> Result<Vec<Vec<f64>>> {
        Ok(self.q_costs_from(&self.cost_to_go(policy)?))
    }

    /// `Q_t(s, a) = C(s, a) + Σ_{s'} P(s'|s,a) V_{t+1}(s')` per row, `t = 0..T`, from a
    /// cost-to-go table `V_0..=V_T`.
    pub fn q_costs_from(&self, v: &[Vec<f64>]) -> Vec<Vec<f64>> {
        (0..self.horizon)
            .map(|t| {
                (0..self.mdp.n_rows())
                    .map(|row| self.costs[row] + self.mdp.expect(row, &v[t + 1]))
                    .collect()
            })
            .collect()
    }

    /// The per-step state distributions `d^t_π` (forward DP from `ρ`).
    pub fn distributions(&self, policy: &NonStationaryPolicy) -> Result<FiniteHorizonOccupancy> {
        finite_horizon_occupancy(&self.mdp, policy)
    }

    /// The per-step state distributions of a stationary policy.
    pub fn stationary_distributions(&self, policy: &Policy) -> Result<FiniteHorizonOccupancy> {
        policy.check(&self.mdp)?;
        finite_horizon_occupancy(
            &self.mdp,
            &NonStationaryPolicy::repeat(policy.clone(), self.horizon),
        )
    }

    /// A stationary policy repeated for `T` steps (checked against the model).
    pub fn repeat(&self, policy: &Policy) -> Result<NonStationaryPolicy> {
        policy.check(&self.mdp)?;
        Ok(NonStationaryPolicy::repeat(policy.clone(), self.horizon))
    }
}

/// `‖d − d'‖₁` of two per-step distribution sequences averaged over steps
/// (`d = (1/T) Σ_t d^t`, Ross et al.'s `d_π`).
pub fn average_l1_distance(a: &FiniteHorizonOccupancy, b: &FiniteHorizonOccupancy) -> f64 {
    let (x, y) = (a.average_state(), b.average_state());
    x.iter().zip(&y).map(|(p, q)| (p - q).abs()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::Rewards;

    fn model(rewards: Vec<f64>, discount: f64) -> Mdp {
        Mdp::builder(2, 2)
            .transitions_rows(vec![
                vec![(0, 1.0)],
                vec![(1, 1.0)],
                vec![(0, 1.0)],
                vec![(1, 1.0)],
            ])
            .rewards(Rewards::PerRow(rewards))
            .discount(discount)
            .horizon(Some(3))
            .build()
            .unwrap()
    }

    #[test]
    fn validation_names_the_setting() {
        let m = model(vec![0.0, -1.0, -0.5, 0.0], 1.0);
        assert!(ImitationProblem::new(&m, None).is_ok());
        assert!(matches!(
            ImitationProblem::new(&m, Some(0)),
            Err(Error::Setting {
                name: "horizon",
                ..
            })
        ));
        let bad = model(vec![0.0, 1.0, 0.0, 0.0], 1.0);
        assert!(matches!(
            ImitationProblem::new(&bad, None),
            Err(Error::Setting { name: "costs", .. })
        ));
        let disc = model(vec![0.0; 4], 0.9);
        assert!(matches!(
            ImitationProblem::new(&disc, None),
            Err(Error::Setting {
                name: "discount",
                ..
            })
        ));
        let p = ImitationProblem::new(&m, Some(5)).unwrap();
        assert_eq!(p.horizon(), 5);
        assert_eq!(p.mdp().horizon(), Some(5));
        assert!(matches!(
            p.clone().with_observation_map(vec![0]),
            Err(Error::Setting {
                name: "observations",
                ..
            })
        ));
        assert!(matches!(
            p.clone().with_observation_map(vec![0, 2]),
            Err(Error::Setting {
                name: "observations",
                ..
            })
        ));
        let q = p.with_observation_map(vec![0, 0]).unwrap();
        assert_eq!(q.observations().n_observations(), 1);
        assert_eq!(q.observations().row(1, 1), 1);
    }

    #[test]
    fn cost_is_minus_return() {
        // Always action 1: 0 → 1 (cost 1) then stay at 1 with action 1 (cost 0).
        let m = model(vec![0.0, -1.0, -0.5, 0.0], 1.0);
        let p = ImitationProblem::new(&m, None).unwrap();
        let pi = Policy::Deterministic(vec![1, 1]);
        let rho = m.initial().to_vec();
        // From 0: 1 + 0 + 0; from 1: 0; uniform start.
        let expected = rho[0] * 1.0;
        assert!((p.stationary_cost(&pi).unwrap() - expected).abs() < 1e-15);
        let q = p.q_costs(&p.repeat(&pi).unwrap()).unwrap();
        assert!((q[0][0] - 1.0).abs() < 1e-15); // state 0, action 0: stay (0), then 1 + 0
        assert!(matches!(
            p.stationary_cost(&Policy::Deterministic(vec![0])),
            Err(Error::Policy(_))
        ));
    }
}
