//! What an IRL method learns from: one input type for every method.
//!
//! The literature's methods consume the expert in four forms — the expert's policy itself
//! (Ng & Russell), its feature expectations `μ_E` (Abbeel & Ng, MWAL, the LP of Syed et al.,
//! MaxEnt/MCE with an exact target), demonstrated trajectories (MaxEnt, MCE, MLIRL, BIRL) or
//! weighted state-action visits (MLIRL). [`ExpertData`] holds any of them; each method's
//! `fit(mdp, expert)` documents which forms it accepts and converts the others where the
//! conversion is exact (a policy's feature expectations by an exact occupancy solve, a
//! deterministic policy's state-action pairs), and refuses the rest with
//! [`Error::Unsupported`] naming the method and the forms it accepts.

use std::borrow::Cow;

use crate::demos::{empirical_initial, Demonstrations, FeatureEstimator};
use crate::error::{ensure_finite, Error, Result};
use crate::mdp::{Mdp, Policy};
use crate::measure::metrics::exact_feature_expectations;

/// One weighted demonstrated decision: action `action` in state `state` at step `time`
/// (`time` is ignored by the discounted model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Visit {
    /// Step within its trajectory, from 0.
    pub time: usize,
    /// State.
    pub state: usize,
    /// Action.
    pub action: usize,
    /// Weight `w ≥ 0` (1 for an observed pair).
    pub weight: f64,
}

impl Visit {
    /// A visit `(time, state, action, weight)`.
    pub fn new(time: usize, state: usize, action: usize, weight: f64) -> Visit {
        Visit {
            time,
            state,
            action,
            weight,
        }
    }
}

/// The visits of each trajectory of `demos` (weight 1, `time` = position in the trajectory).
pub fn trajectory_visits(demos: &Demonstrations) -> Vec<Vec<Visit>> {
    demos
        .trajectories()
        .iter()
        .map(|t| {
            t.pairs()
                .enumerate()
                .map(|(i, (s, a))| Visit::new(i, s as usize, a as usize, 1.0))
                .collect()
        })
        .collect()
}

/// The expert, in any of the forms IRL methods learn from.
///
/// Build it with `From`: `ExpertData::from(&policy)`, `ExpertData::from(&demos)`,
/// `ExpertData::from(mu.as_slice())` (feature expectations) or `ExpertData::Visits(&visits)`.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub enum ExpertData<'a> {
    /// The expert's policy, known exactly.
    Policy(&'a Policy),
    /// Demonstrated trajectories.
    Demonstrations(&'a Demonstrations),
    /// The expert's feature expectations `μ_E` under the model's features, its discount and (on
    /// a horizon model) its horizon, from the model's start distribution.
    FeatureExpectations(&'a [f64]),
    /// Weighted state-action visits, one list per trajectory.
    Visits(&'a [Vec<Visit>]),
}

impl<'a> From<&'a Policy> for ExpertData<'a> {
    fn from(p: &'a Policy) -> Self {
        ExpertData::Policy(p)
    }
}

impl<'a> From<&'a Demonstrations> for ExpertData<'a> {
    fn from(d: &'a Demonstrations) -> Self {
        ExpertData::Demonstrations(d)
    }
}

impl<'a> From<&'a [f64]> for ExpertData<'a> {
    fn from(mu: &'a [f64]) -> Self {
        ExpertData::FeatureExpectations(mu)
    }
}

impl<'a> From<&'a Vec<f64>> for ExpertData<'a> {
    fn from(mu: &'a Vec<f64>) -> Self {
        ExpertData::FeatureExpectations(mu)
    }
}

impl<'a, const N: usize> From<&'a [f64; N]> for ExpertData<'a> {
    fn from(mu: &'a [f64; N]) -> Self {
        ExpertData::FeatureExpectations(mu)
    }
}

impl<'a> From<&'a [Vec<Visit>]> for ExpertData<'a> {
    fn from(v: &'a [Vec<Visit>]) -> Self {
        ExpertData::Visits(v)
    }
}

impl<'a> From<&'a Vec<Vec<Visit>>> for ExpertData<'a> {
    fn from(v: &'a Vec<Vec<Visit>>) -> Self {
        ExpertData::Visits(v)
    }
}

/// The expert's feature expectations and the model they refer to.
#[derive(Debug, Clone)]
pub struct ExpertFeatures<'m> {
    /// `μ_E`, one entry per feature.
    pub mu: Vec<f64>,
    /// The model to learn on: the given model, or — for demonstrations — the same model with
    /// the demonstrations' empirical start distribution, so that the learner's exact `μ` and
    /// the estimate `μ̂_E` describe episodes from the same start (docs/theory.md §4).
    pub model: Cow<'m, Mdp>,
}

impl<'a> ExpertData<'a> {
    /// The form's name as written in errors and files (`"policy"`, `"demonstrations"`,
    /// `"feature-expectations"`, `"visits"`).
    pub fn kind(&self) -> &'static str {
        match self {
            ExpertData::Policy(_) => "policy",
            ExpertData::Demonstrations(_) => "demonstrations",
            ExpertData::FeatureExpectations(_) => "feature-expectations",
            ExpertData::Visits(_) => "visits",
        }
    }

    /// The error for a form `method` does not accept; `accepted` lists the forms it does.
    pub fn unsupported(&self, method: &str, accepted: &str) -> Error {
        Error::Unsupported(format!(
            "{method} cannot learn from the expert's {}: it accepts {accepted}",
            self.kind()
        ))
    }

    /// `μ_E`: exact for a policy (occupancy solve, on horizon models the T-step sum), the
    /// empirical estimate for demonstrations (with the empirical start, see
    /// [`ExpertFeatures::model`]), checked (length, finite) when given; visits are refused.
    pub fn feature_expectations<'m>(
        &self,
        mdp: &'m Mdp,
        method: &str,
    ) -> Result<ExpertFeatures<'m>> {
        let phi = mdp
            .features()
            .ok_or_else(|| Error::Unsupported(format!("{method} needs the model's features")))?;
        match self {
            ExpertData::Policy(p) => Ok(ExpertFeatures {
                mu: exact_feature_expectations(mdp, *p)?,
                model: Cow::Borrowed(mdp),
            }),
            ExpertData::Demonstrations(d) => {
                let mut est = FeatureEstimator::new(mdp.discount());
                if let Some(h) = mdp.horizon() {
                    est = est.with_horizon(h);
                }
                let mu = est.estimate(mdp, d, phi)?.mean;
                let model = mdp.with_initial(empirical_initial(mdp, d)?)?;
                Ok(ExpertFeatures {
                    mu,
                    model: Cow::Owned(model),
                })
            }
            ExpertData::FeatureExpectations(mu) => {
                if mu.len() != phi.dim() {
                    return Err(Error::Shape {
                        what: "expert feature expectations",
                        expected: phi.dim(),
                        found: mu.len(),
                    });
                }
                ensure_finite(mu, "expert feature expectations")?;
                Ok(ExpertFeatures {
                    mu: mu.to_vec(),
                    model: Cow::Borrowed(mdp),
                })
            }
            ExpertData::Visits(_) => {
                Err(self.unsupported(method, "a policy, demonstrations or feature expectations"))
            }
        }
    }

    /// The expert's policy (only the `Policy` form holds one exactly).
    pub fn policy(&self, method: &str) -> Result<&'a Policy> {
        match self {
            ExpertData::Policy(p) => Ok(p),
            _ => Err(self.unsupported(method, "a policy")),
        }
    }

    /// Weighted visits, one list per trajectory: the demonstrations' pairs (weight 1, `time` =
    /// step), the given visits, or — for a deterministic policy — one visit `(0, s, π(s), 1)` per
    /// state (the policy observed once everywhere). Stochastic policies and feature expectations
    /// are refused: no finite set of visits is exactly equivalent to them.
    pub fn visits(&self, mdp: &Mdp, method: &str) -> Result<Cow<'a, [Vec<Visit>]>> {
        match self {
            ExpertData::Demonstrations(d) => {
                d.validate(mdp)?;
                Ok(Cow::Owned(trajectory_visits(d)))
            }
            ExpertData::Visits(v) => Ok(Cow::Borrowed(*v)),
            ExpertData::Policy(Policy::Deterministic(acts)) => {
                Policy::Deterministic(acts.clone()).check(mdp)?;
                Ok(Cow::Owned(
                    acts.iter()
                        .enumerate()
                        .map(|(s, &a)| vec![Visit::new(0, s, a as usize, 1.0)])
                        .collect(),
                ))
            }
            _ => Err(self.unsupported(method, "demonstrations, visits or a deterministic policy")),
        }
    }

    /// Unweighted `(state, action)` pairs: [`ExpertData::visits`] with every weight 1 required.
    pub fn pairs(&self, mdp: &Mdp, method: &str) -> Result<Vec<(usize, usize)>> {
        let visits = self.visits(mdp, method)?;
        let mut out = Vec::new();
        for v in visits.iter().flatten() {
            if v.weight != 1.0 {
                return Err(Error::Unsupported(format!(
                    "{method} counts each observed pair once: visit (state {}, action {}) has weight {}",
                    v.state, v.action, v.weight
                )));
            }
            out.push((v.state, v.action));
        }
        Ok(out)
    }
}
