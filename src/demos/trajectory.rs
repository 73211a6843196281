//! [`Trajectory`] and [`Demonstrations`]: the data of imitation and inverse RL, with their
//! structural invariants and their validation against a model.
//!
//! A trajectory is `s_0, a_0, s_1, a_1, …`: `states` and `actions` with
//! `len(states) == len(actions)` (every state has its action) or `len(states) == len(actions) + 1`
//! (the last state was reached but not acted in), and at least one state (docs/formats.md,
//! `apprentice.demos/1`). A [`Demonstrations`] value holds at least one trajectory plus free-form
//! metadata. Both invariants are checked on construction, so a value that exists is well formed;
//! whether its states and actions exist in a given model, and whether every recorded step
//! `(s_t, a_t, s_{t+1})` has positive probability under it, is checked by
//! [`Demonstrations::validate`] — which every library function taking demonstrations calls —
//! so demonstrations recorded on another model, or a corrupted file, are rejected with the
//! trajectory, step and states named. For deliberately mismatched experiments,
//! [`Demonstrations::allowing_impossible_transitions`] marks demonstrations whose steps need
//! not be possible (then only the index ranges are checked).

use std::collections::BTreeMap;

use crate::mdp::Mdp;

/// Free-form metadata of a demonstrations file (the header line minus its `format` tag).
pub type Metadata = BTreeMap<String, serde_json::Value>;

pub use crate::error::DemoError;

/// One demonstrated episode: `s_0, a_0, s_1, a_1, …` (see the module docs for the invariant).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Trajectory {
    states: Vec<u32>,
    actions: Vec<u32>,
}

impl Trajectory {
    /// A trajectory from its states and actions; needs at least one state and
    /// `len(states) ∈ {len(actions), len(actions) + 1}`.
    ///
    /// ```
    /// use apprentice::demos::Trajectory;
    /// let t = Trajectory::new(vec![0, 1, 1], vec![1, 0])?;   // s0 a0 s1 a1 s2
    /// assert_eq!(t.pairs().collect::<Vec<_>>(), vec![(0, 1), (1, 0)]);
    /// assert!(t.has_final_state());
    /// assert!(Trajectory::new(vec![0], vec![1, 0]).is_err());
    /// # Ok::<(), apprentice::demos::DemoError>(())
    /// ```
    pub fn new(states: Vec<u32>, actions: Vec<u32>) -> Result<Trajectory, DemoError> {
        if states.is_empty() {
            return Err(DemoError::EmptyTrajectory { trajectory: None });
        }
        if states.len() != actions.len() && states.len() != actions.len() + 1 {
            return Err(DemoError::Lengths {
                trajectory: None,
                states: states.len(),
                actions: actions.len(),
            });
        }
        Ok(Trajectory { states, actions })
    }

    /// The visited states `s_0, s_1, …` (including a final, unacted state if present).
    pub fn states(&self) -> &[u32] {
        &self.states
    }
    /// The actions `a_0, a_1, …` (`actions()[t]` was taken in `states()[t]`).
    pub fn actions(&self) -> &[u32] {
        &self.actions
    }
    /// Number of state-action pairs (steps acted).
    pub fn n_steps(&self) -> usize {
        self.actions.len()
    }
    /// True when the last state has no action (`len(states) = len(actions) + 1`).
    pub fn has_final_state(&self) -> bool {
        self.states.len() == self.actions.len() + 1
    }
    /// The state-action pairs `(s_t, a_t)` for `t < len(actions)`.
    pub fn pairs(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.states
            .iter()
            .copied()
            .zip(self.actions.iter().copied())
    }
    /// The transitions `(s_t, a_t, s_{t+1})` for which the next state is recorded.
    pub fn transitions(&self) -> impl Iterator<Item = (u32, u32, u32)> + '_ {
        self.states
            .windows(2)
            .zip(&self.actions)
            .map(|(w, &a)| (w[0], a, w[1]))
    }
    /// The parts `(states, actions)`.
    pub fn into_parts(self) -> (Vec<u32>, Vec<u32>) {
        (self.states, self.actions)
    }
}

/// A non-empty set of trajectories plus metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstrations {
    trajectories: Vec<Trajectory>,
    metadata: Metadata,
    /// Set by [`Demonstrations::allowing_impossible_transitions`]: [`validate`](Self::validate)
    /// then checks index ranges only.
    allow_impossible: bool,
}

impl Demonstrations {
    /// Demonstrations from trajectories (at least one) and no metadata.
    pub fn new(trajectories: Vec<Trajectory>) -> Result<Demonstrations, DemoError> {
        if trajectories.is_empty() {
            return Err(DemoError::Empty);
        }
        Ok(Demonstrations {
            trajectories,
            metadata: Metadata::new(),
            allow_impossible: false,
        })
    }

    /// Demonstrations from `(states, actions)` pairs; errors name the trajectory index.
    ///
    /// ```
    /// use apprentice::demos::{DemoError, Demonstrations};
    /// let d = Demonstrations::from_parts(vec![(vec![0, 1], vec![1]), (vec![2], vec![0])])?;
    /// assert_eq!((d.n_trajectories(), d.n_steps()), (2, 2));
    /// let e = Demonstrations::from_parts(vec![(vec![0], vec![]), (vec![0], vec![0, 0])]);
    /// assert_eq!(e.unwrap_err().to_string(),
    ///     "trajectory 1 has 1 states and 2 actions (expected as many states as actions, or one more)");
    /// assert_eq!(Demonstrations::from_parts(vec![]).unwrap_err(), DemoError::Empty);
    /// # Ok::<(), DemoError>(())
    /// ```
    pub fn from_parts(parts: Vec<(Vec<u32>, Vec<u32>)>) -> Result<Demonstrations, DemoError> {
        let trajectories = parts
            .into_iter()
            .enumerate()
            .map(|(i, (s, a))| Trajectory::new(s, a).map_err(|e| e.in_trajectory(i)))
            .collect::<Result<Vec<_>, _>>()?;
        Demonstrations::new(trajectories)
    }

    /// The same demonstrations with `metadata`.
    pub fn with_metadata(mut self, metadata: Metadata) -> Demonstrations {
        self.metadata = metadata;
        self
    }

    /// The same demonstrations, marked so that [`validate`](Self::validate) accepts steps of
    /// probability 0 under the model it is given (for deliberately mismatched experiments, e.g.
    /// demonstrations recorded on a perturbed model); index ranges are still checked.
    pub fn allowing_impossible_transitions(mut self) -> Demonstrations {
        self.allow_impossible = true;
        self
    }

    /// True when [`allowing_impossible_transitions`](Self::allowing_impossible_transitions) was
    /// applied.
    pub fn allows_impossible_transitions(&self) -> bool {
        self.allow_impossible
    }

    /// The trajectories, in order.
    pub fn trajectories(&self) -> &[Trajectory] {
        &self.trajectories
    }
    /// Number of trajectories `m ≥ 1`.
    pub fn n_trajectories(&self) -> usize {
        self.trajectories.len()
    }
    /// Total number of state-action pairs.
    pub fn n_steps(&self) -> usize {
        self.trajectories.iter().map(Trajectory::n_steps).sum()
    }
    /// Fewest states of any trajectory.
    pub fn min_states(&self) -> usize {
        self.trajectories
            .iter()
            .map(|t| t.states.len())
            .min()
            .unwrap_or(0)
    }
    /// The metadata (empty when none was given).
    pub fn metadata(&self) -> &Metadata {
        &self.metadata
    }
    /// Mutable access to the metadata.
    pub fn metadata_mut(&mut self) -> &mut Metadata {
        &mut self.metadata
    }
    /// The trajectories and the metadata.
    pub fn into_parts(self) -> (Vec<Trajectory>, Metadata) {
        (self.trajectories, self.metadata)
    }

    /// Checks the demonstrations against `mdp`: every state is in `0..S`, every action exists in
    /// its state ([`validate_indices`](Self::validate_indices)), and — unless the demonstrations
    /// were marked [`allowing_impossible_transitions`](Self::allowing_impossible_transitions) —
    /// every recorded step `(s_t, a_t, s_{t+1})` has positive probability in the model
    /// ([`check_transitions`](Self::check_transitions)). The first offender is reported with its
    /// trajectory, step and states. Cost O(total length · log b).
    ///
    /// ```
    /// use apprentice::demos::{DemoError, Demonstrations};
    /// use apprentice::mdp::{Mdp, Rewards};
    /// // Two states; every action stays where it is.
    /// let mdp = Mdp::builder(2, 1)
    ///     .transition(0, 0, 0, 1.0).transition(1, 0, 1, 1.0)
    ///     .rewards(Rewards::PerState(vec![0.0; 2])).discount(0.9).build()?;
    /// let jump = Demonstrations::from_parts(vec![(vec![0, 0], vec![0, 0]), (vec![0, 1], vec![0])])?;
    /// assert_eq!(jump.validate(&mdp).unwrap_err().to_string(),
    ///     "trajectory 1, step 0: state 0, action 0 cannot lead to state 1 (probability 0 in the model)");
    /// jump.allowing_impossible_transitions().validate(&mdp)?;
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn validate(&self, mdp: &Mdp) -> Result<(), DemoError> {
        if self.allow_impossible {
            self.validate_indices(mdp)
        } else {
            self.check_transitions(mdp)
        }
    }

    /// Checks only that every state is in `0..S` and every action exists in its state; the
    /// first offender is reported with its trajectory, step and value. Cost O(total length).
    pub fn validate_indices(&self, mdp: &Mdp) -> Result<(), DemoError> {
        let n = mdp.n_states();
        for (i, t) in self.trajectories.iter().enumerate() {
            for (step, &s) in t.states.iter().enumerate() {
                if s as usize >= n {
                    return Err(DemoError::StateOutOfRange {
                        trajectory: i,
                        step,
                        state: s,
                        n_states: n,
                    });
                }
                if let Some(&a) = t.actions.get(step) {
                    if a as usize >= mdp.n_actions(s as usize) {
                        return Err(DemoError::ActionOutOfRange {
                            trajectory: i,
                            step,
                            state: s,
                            action: a,
                            n_actions: mdp.n_actions(s as usize),
                        });
                    }
                }
            }
        }
        Ok(())
    }

    /// [`validate_indices`](Self::validate_indices), then checks that every recorded transition
    /// `(s_t, a_t, s_{t+1})` has positive probability in the model (demonstrations from another
    /// model, or a corrupted file, fail here) whatever the demonstrations' mark. Cost
    /// O(total length · log b).
    pub fn check_transitions(&self, mdp: &Mdp) -> Result<(), DemoError> {
        self.validate_indices(mdp)?;
        for (i, t) in self.trajectories.iter().enumerate() {
            for (step, (s, a, next)) in t.transitions().enumerate() {
                let (ns, ps) = mdp.successors(mdp.row(s as usize, a as usize));
                let possible = ns.binary_search(&next).is_ok_and(|k| ps[k] > 0.0);
                if !possible {
                    return Err(DemoError::ImpossibleTransition {
                        trajectory: i,
                        step,
                        state: s,
                        action: a,
                        next,
                    });
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::Rewards;

    fn chain() -> Mdp {
        // 0 --a1--> 1, everything else stays; state 1 has one action.
        Mdp::builder_per_state(vec![2, 1])
            .transitions_rows(vec![vec![(0, 1.0)], vec![(1, 1.0)], vec![(1, 1.0)]])
            .rewards(Rewards::PerRow(vec![0.0; 3]))
            .discount(0.9)
            .build()
            .unwrap()
    }

    #[test]
    fn validation_names_trajectory_step_and_value() {
        let m = chain();
        let ok = Demonstrations::from_parts(vec![(vec![0, 0, 1], vec![0, 1])]).unwrap();
        ok.check_transitions(&m).unwrap();
        let d =
            Demonstrations::from_parts(vec![(vec![0], vec![0]), (vec![0, 2], vec![1])]).unwrap();
        assert_eq!(
            d.validate(&m),
            Err(DemoError::StateOutOfRange {
                trajectory: 1,
                step: 1,
                state: 2,
                n_states: 2
            })
        );
        let d = Demonstrations::from_parts(vec![(vec![0, 1], vec![1, 1])]).unwrap();
        let e = d.validate(&m).unwrap_err();
        assert_eq!(
            e.to_string(),
            "trajectory 0, step 1: action 1 does not exist in state 1, which has 1 actions"
        );
        let d = Demonstrations::from_parts(vec![(vec![0, 1], vec![0])]).unwrap();
        d.validate_indices(&m).unwrap();
        // In the chain, action 0 of state 0 stays in 0: the step 0 → 1 is impossible.
        let impossible = DemoError::ImpossibleTransition {
            trajectory: 0,
            step: 0,
            state: 0,
            action: 0,
            next: 1,
        };
        assert_eq!(d.validate(&m), Err(impossible.clone()));
        let allowed = d.clone().allowing_impossible_transitions();
        assert!(allowed.allows_impossible_transitions());
        allowed.validate(&m).unwrap();
        assert_eq!(allowed.check_transitions(&m), Err(impossible));
        assert_eq!(
            d.check_transitions(&m),
            Err(DemoError::ImpossibleTransition {
                trajectory: 0,
                step: 0,
                state: 0,
                action: 0,
                next: 1
            })
        );
    }

    #[test]
    fn construction_invariants() {
        assert_eq!(
            Trajectory::new(vec![], vec![]),
            Err(DemoError::EmptyTrajectory { trajectory: None })
        );
        assert_eq!(
            Demonstrations::from_parts(vec![(vec![0], vec![]), (vec![], vec![])]),
            Err(DemoError::EmptyTrajectory {
                trajectory: Some(1)
            })
        );
        assert_eq!(Demonstrations::new(vec![]), Err(DemoError::Empty));
        let t = Trajectory::new(vec![3, 4], vec![1, 2]).unwrap();
        assert!(!t.has_final_state());
        assert_eq!(t.transitions().collect::<Vec<_>>(), vec![(3, 1, 4)]);
    }
}
