//! [`LearnerSpec`]: a learner kind with its settings, to build learners by name or per
//! observation.

use super::domain::Domain;
use super::ftl::FollowTheLeader;
use super::ftrl::{Ftrl, Regulariser};
use super::hedge::{Hedge, HedgeRate};
use super::learner::OnlineLearner;
use super::multiplicative_weights::MultiplicativeWeights;
use super::ogd::{OnlineGradientDescent, StepSize};
use crate::error::{Error, Result};

/// A learner kind with its settings, to build one learner per observation (DAgger) or from a
/// command-line choice. Learners are built on the simplex Δ_K.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LearnerSpec {
    /// [`FollowTheLeader`].
    FollowTheLeader,
    /// [`Hedge`] with the given rate, losses in [0, 1].
    Hedge(HedgeRate),
    /// [`MultiplicativeWeights`] with the given β.
    MultiplicativeWeights {
        /// β ∈ (0, 1).
        beta: f64,
    },
    /// [`Ftrl`].
    Ftrl(Regulariser),
    /// [`OnlineGradientDescent`] on the simplex.
    Ogd(StepSize),
}

impl LearnerSpec {
    /// Builds the learner over `k ≥ 1` actions (settings validated here).
    pub fn build(&self, k: usize) -> Result<Box<dyn OnlineLearner + Send + Sync>> {
        Ok(match *self {
            LearnerSpec::FollowTheLeader => Box::new(FollowTheLeader::new(k)?),
            LearnerSpec::Hedge(rate) => Box::new(Hedge::new(k, rate)?),
            LearnerSpec::MultiplicativeWeights { beta } => {
                Box::new(MultiplicativeWeights::new(k, beta)?)
            }
            LearnerSpec::Ftrl(r) => Box::new(Ftrl::new(k, r)?),
            LearnerSpec::Ogd(step) => {
                Box::new(OnlineGradientDescent::new(Domain::simplex(k)?, step)?)
            }
        })
    }

    /// Parses a short name: `ftl`, `hedge` (anytime rate), `ogd` (Zinkevich steps with
    /// G = √K/2, the centred-gradient bound for losses in [0, 1]^K; see
    /// [`OnlineGradientDescent`]).
    pub fn build_named(name: &str, k: usize) -> Result<Box<dyn OnlineLearner + Send + Sync>> {
        match name {
            "ftl" => LearnerSpec::FollowTheLeader.build(k),
            "hedge" => LearnerSpec::Hedge(HedgeRate::Anytime).build(k),
            "ogd" => LearnerSpec::Ogd(StepSize::Zinkevich {
                lipschitz: (k.max(1) as f64).sqrt() / 2.0,
            })
            .build(k),
            other => Err(Error::setting(
                "learner",
                format!("unknown learner `{other}` (expected ftl, hedge or ogd)"),
            )),
        }
    }
}
