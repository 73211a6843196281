//! Reward parameterisations `r_θ(s,a) = θ·f(s,a)` of the probabilistic IRL methods
//! ([`maxent`](super::maxent), [`mce`](super::mce)) and the empirical feature counts `f̃` of
//! demonstrations in the same coordinates.
//!
//! | variant | `θ` | `f(s,a)` |
//! |---|---|---|
//! | [`RewardModel::States`] | one weight per state | the one-hot indicator `e_s` (never stored) |
//! | [`RewardModel::StateActions`] | one weight per state-action row | the one-hot indicator `e_{(s,a)}` |
//! | [`RewardModel::Features`] | one weight per feature | the model's state features `φ(s)` |
//!
//! One-hot features are never materialised: a dense `S × S` matrix is 2 GiB at 16 384 states,
//! while the indicator form costs O(S) or O(rows).
//!
//! **Empirical counts** ([`RewardModel::empirical`]): with discount `γ` and an optional cut `H`,
//! `f̃ = (1/m) Σ_i Σ_{t < L_i} γ^t f_t`, where for state-based variants `f_t = f(s_t)` runs over the
//! trajectory's recorded states and `L_i = min(#states, H)`, and for state-action rows `f_t`
//! runs over the acted pairs and `L_i = min(#steps, H)` — the convention of
//! [`FeatureEstimator`], which gives the same numbers with
//! explicit one-hot features. With `H = T` and trajectories of at least `T` steps this is the
//! unbiased estimate of the model's `E[Σ_{t<T} γ^t f(s_t,a_t)]`.
//!
//! ```
//! use apprentice::demos::Demonstrations;
//! use apprentice::irl::reward_model::RewardModel;
//! use apprentice::mdp::{Mdp, Rewards};
//! let mdp = Mdp::builder(2, 2).transitions_rows(vec![vec![(1, 1.0)]; 4])
//!     .rewards(Rewards::PerState(vec![0.0; 2])).discount(0.5).build()?;
//! let demos = Demonstrations::from_parts(vec![(vec![0, 1, 1], vec![1, 0])])?;
//! // States 0, 1, 1 with weights 1, 0.5, 0.25.
//! assert_eq!(RewardModel::States.empirical(&mdp, &demos, None, 0.5)?, vec![1.0, 0.75]);
//! // Pairs (0, 1), (1, 0) with weights 1, 0.5; rows are s·2 + a.
//! assert_eq!(RewardModel::StateActions.empirical(&mdp, &demos, None, 0.5)?,
//!            vec![0.0, 1.0, 0.5, 0.0]);
//! assert_eq!(RewardModel::States.row_rewards(&mdp, &[3.0, 4.0])?, vec![3.0, 3.0, 4.0, 4.0]);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::{LearnedReward, RewardForm};
use crate::demos::{Demonstrations, FeatureEstimator};
use crate::error::{ensure_finite, Error, Result};
use crate::mdp::{FeatureMap, Mdp};

/// How `θ` parameterises the reward (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RewardModel {
    /// `r(s,a) = θ_s` (one-hot state features).
    #[default]
    States,
    /// `r(s,a) = θ_{(s,a)}` (one-hot state-action features).
    StateActions,
    /// `r(s,a) = θ·φ(s)` with the model's state feature map.
    Features,
}

impl RewardModel {
    /// Short name (`"state"`, `"state-action"`, `"features"`).
    pub fn name(self) -> &'static str {
        match self {
            RewardModel::States => "state",
            RewardModel::StateActions => "state-action",
            RewardModel::Features => "features",
        }
    }

    fn features(mdp: &Mdp) -> Result<&FeatureMap> {
        mdp.features().ok_or_else(|| {
            Error::Unsupported(
                "the feature-linear reward needs the model's state features, and the model has none"
                    .into(),
            )
        })
    }

    /// The dimension of `θ` for `mdp` (an error for [`RewardModel::Features`] on a model
    /// without features).
    pub fn dim(self, mdp: &Mdp) -> Result<usize> {
        Ok(match self {
            RewardModel::States => mdp.n_states(),
            RewardModel::StateActions => mdp.n_rows(),
            RewardModel::Features => Self::features(mdp)?.dim(),
        })
    }

    /// Checks that `theta` has the right length and finite entries.
    pub fn check_theta(self, mdp: &Mdp, theta: &[f64]) -> Result<()> {
        let k = self.dim(mdp)?;
        if theta.len() != k {
            return Err(Error::Shape {
                what: "theta",
                expected: k,
                found: theta.len(),
            });
        }
        ensure_finite(theta, "theta")
    }

    /// `r_θ(s,a)` per state-action row. Cost O(rows) (O(S·k) for features).
    pub fn row_rewards(self, mdp: &Mdp, theta: &[f64]) -> Result<Vec<f64>> {
        self.check_theta(mdp, theta)?;
        let r = match self {
            RewardModel::States => mdp.expand_state_values(theta),
            RewardModel::StateActions => theta.to_vec(),
            RewardModel::Features => mdp.expand_state_values(&Self::features(mdp)?.linear(theta)),
        };
        ensure_finite(&r, "rewards θ·f")?;
        Ok(r)
    }

    /// The reward of `θ` as a [`LearnedReward`] of the matching form: a state reward for
    /// [`RewardModel::States`], a state-action reward for [`RewardModel::StateActions`] and a
    /// linear one (`w = θ`) for [`RewardModel::Features`].
    pub fn learned(self, mdp: &Mdp, theta: &[f64]) -> Result<LearnedReward> {
        self.check_theta(mdp, theta)?;
        match self {
            RewardModel::States => LearnedReward::state(mdp, theta.to_vec()),
            RewardModel::StateActions => LearnedReward::state_action(mdp, theta.to_vec()),
            RewardModel::Features => LearnedReward::linear(mdp, theta.to_vec()),
        }
    }

    /// `r_θ(s)` per state when the reward does not depend on the action (`None` for
    /// [`RewardModel::StateActions`]).
    pub fn state_rewards(self, mdp: &Mdp, theta: &[f64]) -> Result<Option<Vec<f64>>> {
        self.check_theta(mdp, theta)?;
        Ok(match self {
            RewardModel::States => Some(theta.to_vec()),
            RewardModel::StateActions => None,
            RewardModel::Features => Some(Self::features(mdp)?.linear(theta)),
        })
    }

    /// `Σ_{(s,a)} x(s,a) f(s,a)` for per-row weights `x` (an occupancy or visitation count).
    /// Cost O(rows) (plus O(S·k) for features).
    pub fn expected_features(self, mdp: &Mdp, row_weights: &[f64]) -> Result<Vec<f64>> {
        if row_weights.len() != mdp.n_rows() {
            return Err(Error::Shape {
                what: "row weights",
                expected: mdp.n_rows(),
                found: row_weights.len(),
            });
        }
        Ok(match self {
            RewardModel::StateActions => row_weights.to_vec(),
            RewardModel::States => state_sums(mdp, row_weights),
            RewardModel::Features => {
                Self::features(mdp)?.weighted_sum(&state_sums(mdp, row_weights))
            }
        })
    }

    /// The empirical counts `f̃` of `demos` with discount `γ ∈ [0, 1]` and optional cut
    /// `horizon` (module docs). The demonstrations are validated against `mdp`.
    pub fn empirical(
        self,
        mdp: &Mdp,
        demos: &Demonstrations,
        horizon: Option<usize>,
        discount: f64,
    ) -> Result<Vec<f64>> {
        let mut est = FeatureEstimator::new(discount);
        if let Some(h) = horizon {
            est = est.with_horizon(h);
        }
        est.check()?;
        demos.validate(mdp)?;
        if self == RewardModel::Features {
            return Ok(est.estimate(mdp, demos, Self::features(mdp)?)?.mean);
        }
        let cut = horizon.unwrap_or(usize::MAX);
        let mut out = vec![0.0; self.dim(mdp)?];
        for t in demos.trajectories() {
            let mut w = 1.0;
            if self == RewardModel::States {
                for &s in t.states().iter().take(cut) {
                    out[s as usize] += w;
                    w *= discount;
                }
            } else {
                for (s, a) in t.pairs().take(cut) {
                    out[mdp.row(s as usize, a as usize)] += w;
                    w *= discount;
                }
            }
        }
        let m = demos.n_trajectories() as f64;
        out.iter_mut().for_each(|x| *x /= m);
        Ok(out)
    }
}

/// The parameters `θ` of a reward built by [`RewardModel::learned`] (or
/// [`Mlirl::learned_reward`](super::mlirl::Mlirl::learned_reward)): the weights of a linear
/// reward, the values of a state reward, the rows of a state-action reward.
pub(crate) fn theta_of(reward: &LearnedReward) -> &[f64] {
    match reward.form() {
        RewardForm::State(v) => v,
        RewardForm::Linear { weights, .. } => weights,
        _ => reward.row_rewards(),
    }
}

/// `Σ_a x(s,a)` per state.
pub(crate) fn state_sums(mdp: &Mdp, row_weights: &[f64]) -> Vec<f64> {
    (0..mdp.n_states())
        .map(|s| row_weights[mdp.rows_of(s)].iter().sum())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demos::Sampling;
    use crate::envs::Garnet;
    use crate::mdp::{FeatureMap, Policy};

    /// The sparse one-hot counts equal FeatureEstimator with explicit one-hot features.
    #[test]
    fn one_hot_counts_match_the_feature_estimator() {
        let mdp = Garnet::new(7, 3, 2).discount(0.8).seed(4).build().unwrap();
        let demos = Sampling::new(20, 9)
            .with_seed(2)
            .sample(&mdp, &Policy::uniform(&mdp))
            .unwrap();
        for h in [None, Some(4)] {
            let mut est = FeatureEstimator::new(0.8);
            if let Some(h) = h {
                est = est.with_horizon(h);
            }
            let a = RewardModel::States.empirical(&mdp, &demos, h, 0.8).unwrap();
            let b = est
                .estimate(&mdp, &demos, &FeatureMap::one_hot_states(7))
                .unwrap()
                .mean;
            let mut eye = vec![0.0; mdp.n_rows() * mdp.n_rows()];
            for i in 0..mdp.n_rows() {
                eye[i * mdp.n_rows() + i] = 1.0;
            }
            let rows = FeatureMap::rows(mdp.n_rows(), mdp.n_rows(), eye).unwrap();
            let c = RewardModel::StateActions
                .empirical(&mdp, &demos, h, 0.8)
                .unwrap();
            let d = est.estimate(&mdp, &demos, &rows).unwrap().mean;
            for (x, y) in a.iter().zip(&b).chain(c.iter().zip(&d)) {
                assert!((x - y).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn bad_theta_is_an_error() {
        let mdp = Garnet::new(3, 2, 2).seed(1).build().unwrap();
        assert!(matches!(
            RewardModel::States.row_rewards(&mdp, &[0.0; 2]),
            Err(Error::Shape { what: "theta", .. })
        ));
        assert!(matches!(
            RewardModel::States.row_rewards(&mdp, &[0.0, f64::NAN, 0.0]),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            RewardModel::Features.dim(&mdp),
            Err(Error::Unsupported(_))
        ));
    }
}
