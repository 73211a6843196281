//! Inverse reinforcement learning: recover a reward for which observed behaviour is optimal,
//! or a policy that matches it (docs/theory.md §4).
//!
//! - [`ng_russell`], [`ng_russell_trajectories`]: Ng & Russell (2000), the characterisation of
//!   the rewards that make a policy optimal, its LP, and the trajectory-based variant.
//! - [`abbeel_ng`]: Abbeel & Ng (2004) apprenticeship learning, max-margin and projection.
//! - [`mwal`], [`mwal_lp`]: Syed & Schapire's MWAL and the LP form of the same game.
//! - [`apprenticeship`]: shared pieces (mixtures of policies, planning for `R = w·φ`).
//! - [`maxent`]: MaxEnt IRL (Ziebart et al. 2008), log-space partition functions.
//! - [`mce`]: maximum-causal-entropy IRL (Ziebart et al. 2010), the soft Bellman dual.
//! - [`reward_model`]: their reward parameterisations (`soft_passes`: their shared log-space
//!   passes, crate-internal).
//! - [`birl`]: Bayesian IRL (Ramachandran & Amir 2007) with PolicyWalk; [`mcmc_diagnostics`]:
//!   effective sample size, split-R̂ and Monte-Carlo standard errors of its chains.
//! - [`mlirl`], [`mlirl_em`]: maximum-likelihood IRL (Babeş-Vroman et al. 2011) and its EM
//!   over several intentions.

pub mod abbeel_ng;
pub mod apprenticeship;
pub mod birl;
pub mod entropy_settings;
mod expert_data;
mod fit_method;
pub(crate) mod lane_passes;
mod learned_reward;
pub mod maxent;
pub mod mce;
pub mod mce_selection;
pub mod mcmc_diagnostics;
mod method;
pub mod mlirl;
pub mod mlirl_em;
pub mod mwal;
pub mod mwal_lp;
pub mod ng_russell;
pub mod ng_russell_trajectories;
mod penalty;
pub mod reward_model;
pub(crate) mod soft_math;
pub(crate) mod soft_passes;

pub use expert_data::{trajectory_visits, ExpertData, ExpertFeatures, Visit};
pub use learned_reward::{LearnedReward, RewardForm};
pub use method::{IrlFit, IrlMethod, Termination};
