//! The reward an IRL method returns: one type for every method, whatever its parameterisation.
//!
//! A learned reward is a function `r(s, a)` on the model it was learned on. Its
//! [`RewardForm`] says how it is parameterised (one value per state, per state-action row, or
//! linear in the model's features `r = w·φ`); whatever the form, [`LearnedReward::reward_at`]
//! evaluates it and [`LearnedReward::row_rewards`] gives it per state-action row, the layout of
//! the model's own rewards, so that `mdp.with_rewards(r.row_rewards().to_vec())` is the model
//! under the learned reward. Files: `apprentice.reward/1` (docs/formats.md), written by
//! `io::RewardFile::from_learned`.

use crate::error::{ensure_finite, Error, Result};
use crate::mdp::features::FeatureDomain;
use crate::mdp::{FeatureMap, Mdp};

/// How a learned reward is parameterised.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum RewardForm {
    /// `r(s, a) = r(s)`: one value per state.
    State(Vec<f64>),
    /// One value per state-action row (state-major, like the model's rows).
    StateAction,
    /// `r = w·φ` with the model's feature map (state or state-action features).
    Linear {
        /// The weights `w`, one per feature.
        weights: Vec<f64>,
        /// Whether `φ` is indexed by state or by state-action row.
        domain: FeatureDomain,
    },
}

/// A reward learned on a model: its form and its value on every state-action row.
#[derive(Debug, Clone, PartialEq)]
pub struct LearnedReward {
    form: RewardForm,
    rows: Vec<f64>,
    row_start: Vec<usize>,
}

fn row_starts(mdp: &Mdp) -> Vec<usize> {
    let mut v = Vec::with_capacity(mdp.n_states() + 1);
    v.extend((0..mdp.n_states()).map(|s| mdp.rows_of(s).start));
    v.push(mdp.n_rows());
    v
}

impl LearnedReward {
    /// A state reward `r(s)` (checked: one finite value per state).
    pub fn state(mdp: &Mdp, state_rewards: Vec<f64>) -> Result<LearnedReward> {
        if state_rewards.len() != mdp.n_states() {
            return Err(Error::Shape {
                what: "state rewards",
                expected: mdp.n_states(),
                found: state_rewards.len(),
            });
        }
        ensure_finite(&state_rewards, "learned state rewards")?;
        let rows = mdp.expand_state_values(&state_rewards);
        Ok(LearnedReward {
            form: RewardForm::State(state_rewards),
            rows,
            row_start: row_starts(mdp),
        })
    }

    /// A state-action reward, one finite value per row.
    pub fn state_action(mdp: &Mdp, row_rewards: Vec<f64>) -> Result<LearnedReward> {
        if row_rewards.len() != mdp.n_rows() {
            return Err(Error::Shape {
                what: "state-action rewards",
                expected: mdp.n_rows(),
                found: row_rewards.len(),
            });
        }
        ensure_finite(&row_rewards, "learned state-action rewards")?;
        Ok(LearnedReward {
            form: RewardForm::StateAction,
            rows: row_rewards,
            row_start: row_starts(mdp),
        })
    }

    /// A reward linear in the model's features, `r = w·φ` (an error without features or with
    /// the wrong number of weights).
    pub fn linear(mdp: &Mdp, weights: Vec<f64>) -> Result<LearnedReward> {
        let phi = mdp.features().ok_or_else(|| {
            Error::Unsupported("a linear reward needs the model's features".into())
        })?;
        Self::linear_in(mdp, phi, weights)
    }

    /// A reward linear in a given feature map `φ` over the model's states or state-action
    /// rows, `r = w·φ` (for a learner that used features other than the model's; an error if
    /// the map does not fit the model or the number of weights is wrong).
    pub fn linear_in(mdp: &Mdp, phi: &FeatureMap, weights: Vec<f64>) -> Result<LearnedReward> {
        let expected = match phi.domain() {
            FeatureDomain::Rows => mdp.n_rows(),
            FeatureDomain::States => mdp.n_states(),
        };
        if phi.len() != expected {
            return Err(Error::Shape {
                what: "feature map",
                expected,
                found: phi.len(),
            });
        }
        if weights.len() != phi.dim() {
            return Err(Error::Shape {
                what: "reward weights",
                expected: phi.dim(),
                found: weights.len(),
            });
        }
        ensure_finite(&weights, "learned reward weights")?;
        let values = phi.linear(&weights);
        let rows = match phi.domain() {
            FeatureDomain::Rows => values,
            FeatureDomain::States => mdp.expand_state_values(&values),
        };
        ensure_finite(&rows, "learned rewards w·φ")?;
        Ok(LearnedReward {
            form: RewardForm::Linear {
                weights,
                domain: phi.domain(),
            },
            rows,
            row_start: row_starts(mdp),
        })
    }

    /// How the reward is parameterised.
    pub fn form(&self) -> &RewardForm {
        &self.form
    }

    /// The form's name as written to files: `"state"`, `"state-action"` or `"linear"`.
    pub fn form_name(&self) -> &'static str {
        match self.form {
            RewardForm::State(_) => "state",
            RewardForm::StateAction => "state-action",
            RewardForm::Linear { .. } => "linear",
        }
    }

    /// `r(s, a)`, `a` indexing the state's own actions.
    ///
    /// # Panics
    /// If `s` or `a` is out of range for the model the reward was learned on.
    pub fn reward_at(&self, s: usize, a: usize) -> f64 {
        let (lo, hi) = (self.row_start[s], self.row_start[s + 1]);
        assert!(
            a < hi - lo,
            "action {a} out of range at state {s} ({} actions)",
            hi - lo
        );
        self.rows[lo + a]
    }

    /// The reward on every state-action row (the layout of `Mdp::rewards`).
    pub fn row_rewards(&self) -> &[f64] {
        &self.rows
    }

    /// One value per state, when the reward depends on the state only (form `State`, or a
    /// linear reward over state features).
    pub fn state_rewards(&self) -> Option<Vec<f64>> {
        match &self.form {
            RewardForm::State(v) => Some(v.clone()),
            RewardForm::Linear {
                domain: FeatureDomain::States,
                ..
            } => Some(
                self.row_start[..self.row_start.len() - 1]
                    .iter()
                    .map(|&i| self.rows[i])
                    .collect(),
            ),
            _ => None,
        }
    }

    /// The weights `w` of a linear reward.
    pub fn weights(&self) -> Option<&[f64]> {
        match &self.form {
            RewardForm::Linear { weights, .. } => Some(weights),
            _ => None,
        }
    }

    /// Number of states of the model it was learned on.
    pub fn n_states(&self) -> usize {
        self.row_start.len() - 1
    }

    /// The model `mdp` with its rewards replaced by this one (an error if the shapes differ).
    pub fn apply_to(&self, mdp: &Mdp) -> Result<Mdp> {
        if mdp.n_rows() != self.rows.len() || mdp.n_states() != self.n_states() {
            return Err(Error::Shape {
                what: "learned reward rows",
                expected: mdp.n_rows(),
                found: self.rows.len(),
            });
        }
        Ok(mdp.with_rewards(self.rows.clone())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::FeatureMap;

    /// A 2-state model with 2 and 1 actions: rows 0, 1 at state 0 and row 2 at state 1.
    fn model() -> Mdp {
        Mdp::builder_per_state(vec![2, 1])
            .transition(0, 0, 0, 1.0)
            .transition(0, 1, 1, 1.0)
            .transition(1, 0, 1, 1.0)
            .rewards(crate::mdp::Rewards::PerState(vec![0.0; 2]))
            .discount(0.5)
            .build()
            .unwrap()
    }

    /// By hand: a state reward repeats on each state's rows; a linear reward over state
    /// features is `w·φ(s)` on each of the state's rows.
    #[test]
    fn forms_evaluate_per_row() {
        let m = model();
        let r = LearnedReward::state(&m, vec![2.0, -1.0]).unwrap();
        assert_eq!(r.row_rewards(), &[2.0, 2.0, -1.0]);
        assert_eq!(r.reward_at(1, 0), -1.0);
        assert_eq!(r.form_name(), "state");
        let phi = FeatureMap::states(2, 2, vec![1.0, 0.0, 0.5, 1.0]).unwrap();
        let m = m.with_features(Some(phi)).unwrap();
        let r = LearnedReward::linear(&m, vec![2.0, 4.0]).unwrap();
        assert_eq!(r.row_rewards(), &[2.0, 2.0, 5.0]);
        assert_eq!(r.state_rewards().unwrap(), vec![2.0, 5.0]);
        assert_eq!(r.weights().unwrap(), &[2.0, 4.0]);
        let r = LearnedReward::state_action(&m, vec![1.0, 3.0, 7.0]).unwrap();
        assert_eq!(r.reward_at(0, 1), 3.0);
        assert!(r.state_rewards().is_none());
        assert_eq!(r.apply_to(&m).unwrap().rewards(), &[1.0, 3.0, 7.0]);
    }

    /// Wrong lengths and non-finite values are typed errors.
    #[test]
    fn bad_rewards_are_refused() {
        let m = model();
        assert!(matches!(
            LearnedReward::state(&m, vec![1.0]),
            Err(Error::Shape {
                expected: 2,
                found: 1,
                ..
            })
        ));
        assert!(LearnedReward::state_action(&m, vec![0.0, f64::NAN, 0.0]).is_err());
        assert!(LearnedReward::linear(&m, vec![1.0]).is_err());
    }
}
