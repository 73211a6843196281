//! Demonstrations: trajectories, seeded sampling, JSON Lines I/O and empirical quantities.
//!
//! - [`trajectory`]: [`Trajectory`] (`len(states) = len(actions)` or `len(actions) + 1`) and
//!   [`Demonstrations`] (at least one trajectory, plus metadata), validated against a model by
//!   [`Demonstrations::validate`] with typed [`DemoError`]s naming trajectory, step and value.
//! - [`sampling`]: [`Sampling`] draws `N` episodes of `T` steps from a deterministic,
//!   stochastic or non-stationary policy (ChaCha8, reproducible by seed).
//! - [`jsonl`]: the `apprentice.demos/1` JSON Lines format of docs/formats.md.
//! - [`empirical`]: discounted feature expectations `μ̂ = (1/m) Σ_i Σ_t γ^t φ(s^i_t)` (docs/theory.md's
//!   unnormalised convention, so `μ̂` estimates `μ(π)` up to the documented truncation),
//!   state-action counts, discounted visitation, the empirical start distribution and the
//!   count-based policy.
//!
//! ```
//! use apprentice::demos::{empirical_feature_expectations, Sampling};
//! use apprentice::envs::Garnet;
//! use apprentice::mdp::{FeatureMap, Policy};
//! use apprentice::measure::feature_expectations;
//! let mdp = Garnet::new(6, 2, 3).discount(0.5).seed(3).build()?
//!     .with_features(Some(FeatureMap::one_hot_states(6)))?;
//! let pi = Policy::uniform(&mdp);
//! // 4000 episodes of 40 steps: the truncation bias is ≤ 0.5^41/(1 − 0.5) ≈ 1e-12.
//! let demos = Sampling::new(4000, 40).with_seed(1).sample(&mdp, &pi)?;
//! let mu_hat = empirical_feature_expectations(&mdp, &demos)?;
//! let mu = feature_expectations(&mdp, &pi)?;
//! // Each coordinate of a one-hot sum lies in [0, 2], so its standard deviation is ≤ 1 and
//! // 5 standard errors are ≤ 5/√4000 ≈ 0.08.
//! for (a, b) in mu_hat.iter().zip(&mu) {
//!     assert!((a - b).abs() < 0.08);
//! }
//! # Ok::<(), apprentice::Error>(())
//! ```

pub mod empirical;
pub mod jsonl;
pub mod sampling;
pub mod trajectory;

pub use empirical::{
    counts, empirical_feature_expectations, empirical_initial, empirical_policy,
    empirical_visitation, Counts, FeatureEstimate, FeatureEstimator, Unvisited, Visitation,
};
pub use jsonl::DEMOS_FORMAT;
pub use sampling::Sampling;
pub use trajectory::{DemoError, Demonstrations, Metadata, Trajectory};
