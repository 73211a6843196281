//! What every `apprentice irl METHOD` shares: the method names, the common arguments
//! ([`IrlCommon`]: `--mdp`, `--demos`/`--policy`, `--out`, `--allow-impossible`), and the
//! evaluation against the model's own reward ([`TrueReward`], [`return_of`]). A leaf of the
//! `irl` commands: `irl` dispatches to `irl_entropy` and `irl_bayes`, and all three import only
//! this file.

use std::path::PathBuf;

use apprentice::measure::metrics::{optimal_values, policy_values};
use apprentice::{Mdp, Policy};
use clap::Args;
use serde_json::{json, Map, Value};

pub(super) use apprentice::budget::{check_budget, fmt_bytes as human_bytes};

/// The IRL methods that share `irl`'s read–learn–evaluate pipeline (`maxent` and `mce` have
/// their own, `irl_entropy::EntropyMethod`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IrlMethod {
    /// Ng & Russell (2000).
    NgRussell,
    /// Abbeel & Ng (2004), projection method.
    Projection,
    /// Abbeel & Ng (2004), max-margin (SOCP).
    MaxMargin,
    /// Syed & Schapire's multiplicative-weights apprenticeship learning.
    Mwal,
    /// Maximum-likelihood IRL (Babeş-Vroman et al. 2011).
    Mlirl,
    /// Bayesian IRL by PolicyWalk (Ramachandran & Amir 2007).
    Birl,
}

impl IrlMethod {
    /// The name on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            IrlMethod::NgRussell => "ng-russell",
            IrlMethod::Projection => "projection",
            IrlMethod::MaxMargin => "max-margin",
            IrlMethod::Mwal => "mwal",
            IrlMethod::Mlirl => "mlirl",
            IrlMethod::Birl => "birl",
        }
    }
}

/// The arguments every `apprentice irl METHOD` takes (flattened into each method's own).
#[derive(Debug, Args)]
pub struct IrlCommon {
    /// Model file (its rewards, if any, are taken as the true reward for EVD).
    #[arg(long)]
    pub mdp: PathBuf,
    /// Expert demonstrations (apprentice.demos/1).
    #[arg(long, conflicts_with = "policy", required_unless_present = "policy")]
    pub demos: Option<PathBuf>,
    /// Expert policy (apprentice.solution/1).
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Accept demonstrations with steps of probability 0 under the model (deliberately
    /// mismatched experiments); by default such a step is an error naming it.
    #[arg(long)]
    pub allow_impossible: bool,
    /// Output file for the reward (JSON); standard output when absent or -.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

/// `p`'s action probabilities, one list per state.
pub(super) fn per_state(mdp: &Mdp, p: &Policy) -> Vec<Vec<f64>> {
    (0..mdp.n_states())
        .map(|s| p.action_probs(mdp, s))
        .collect()
}

/// `J(π) = ρᵀV^π` under the model's rewards (finite-horizon `V_0` on a model with a horizon).
pub(super) fn return_of(mdp: &Mdp, p: &Policy) -> apprentice::Result<f64> {
    Ok(policy_values(mdp, p)?.objective(mdp))
}

/// The model's rewards as the true reward of the evaluation: shared by every `irl` method.
pub(super) enum TrueReward {
    /// EVD is measured against the optimal return; `uniform` is the uniform policy's.
    Available { optimal: f64, uniform: f64 },
    /// No EVD, for the reason given.
    Absent(String),
}

impl TrueReward {
    /// From the model and whether its file had rewards (`io::read_mdp_rewards_optional`).
    pub(super) fn new(mdp: &Mdp, rewards_given: bool) -> apprentice::Result<TrueReward> {
        if !rewards_given {
            return Ok(TrueReward::Absent(
                "the model has no rewards, so there is no true reward to measure the expected value difference against".into(),
            ));
        }
        let r = mdp.rewards();
        if let Some(&first) = r.first() {
            if r.iter().all(|x| *x == first) {
                return Ok(TrueReward::Absent(format!(
                    "the model's rewards are all {first}: every policy has the same value, so the expected value difference says nothing and is not reported"
                )));
            }
        }
        Ok(TrueReward::Available {
            optimal: optimal_values(mdp)?.objective(mdp),
            uniform: return_of(mdp, &Policy::uniform(mdp))?,
        })
    }

    /// `evd = J* − j` (`None` without a true reward).
    pub(super) fn evd(&self, j: f64) -> Option<f64> {
        match self {
            TrueReward::Available { optimal, .. } => Some(optimal - j),
            TrueReward::Absent(_) => None,
        }
    }

    /// Inserts `evd` and `evd_normalised` of a policy with return `j` (`None`: its evaluation
    /// failed) into `into`, and `evd_note` when there is no true reward.
    pub(super) fn insert(&self, into: &mut Map<String, Value>, j: Option<f64>) {
        match self {
            TrueReward::Absent(note) => {
                into.insert("evd".into(), Value::Null);
                into.insert("evd_normalised".into(), Value::Null);
                into.insert("evd_note".into(), note.clone().into());
            }
            TrueReward::Available { optimal, uniform } => {
                let evd = j.and_then(|j| self.evd(j));
                into.insert("evd".into(), json!(evd));
                into.insert(
                    "evd_normalised".into(),
                    json!(evd.and_then(|e| normalised_evd(e, *optimal, *uniform))),
                );
            }
        }
    }
}

/// `EVD/(V* − V^uniform)` (both as returns `ρᵀV`): 0 for an optimal policy, 1 for one no better
/// than uniform; `None` when the uniform policy is optimal (to 1e-9 relative), where it is
/// undefined. The same ratio as `apprentice::measure::normalised_evd`, from the returns the
/// command has already computed on the model as learned (its horizon included).
fn normalised_evd(evd: f64, optimal: f64, uniform: f64) -> Option<f64> {
    let den = optimal - uniform;
    (den > 1e-9 * optimal.abs().max(uniform.abs())).then(|| evd / den)
}
