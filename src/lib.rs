#![warn(missing_docs)]
//! # apprentice
//!
//! Exact tabular methods for learning to make decisions: planning in a known Markov decision
//! process with certified error bounds, inverse reinforcement learning and imitation-learning
//! reductions. Every answer is exact or carries a proven bound; every algorithm names its
//! theorem (see `proofs/`), and `cargo test --release` checks it numerically.
//!
//! Layers (data flows down; nothing imports from below): [`mdp`] (the model) → [`plan`]
//! (solvers with certificates) → [`measure`] (occupancy measures, feature expectations) →
//! [`demos`] (demonstrations) → [`online`] (no-regret learners) → [`irl`] (inverse
//! reinforcement learning) → [`imitate`] (imitation-learning reductions with their bounds) →
//! [`rl`] (sample-based baselines) → [`envs`] (generators) → [`io`] (file formats).
//!
//! ```
//! use apprentice::envs::Garnet;
//! use apprentice::plan::{PolicyIteration, ValueIteration};
//! let mdp = Garnet::new(1000, 4, 5).discount(0.99).seed(1).build()?;
//! let vi = ValueIteration::default().with_tolerance(1e-8).solve(&mdp)?;
//! let pi = PolicyIteration::default().solve(&mdp)?;
//! assert!(vi.bound <= 1e-8);
//! for s in 0..1000 {
//!     assert!((vi.values[s] - pi.values[s]).abs() <= vi.bound + pi.bound);
//! }
//! # Ok::<(), apprentice::Error>(())
//! ```

pub mod approx;
pub mod budget;
pub mod demos;
pub mod envs;
pub mod error;
pub mod imitate;
pub mod io;
pub mod irl;
pub mod mdp;
pub mod measure;
mod numeric;
pub mod online;
pub mod optim;
pub mod plan;
pub mod report;
pub mod rl;

pub use error::{Error, ModelError, PolicyError, Result};
pub use mdp::{FeatureMap, Mdp, MdpBuilder, NonStationaryPolicy, Policy, Rewards};

/// Worked examples (their code is compiled and run by `cargo test --release`).
pub mod guide {
    #[doc = include_str!("../docs/getting-started.md")]
    pub mod getting_started {}
    #[doc = include_str!("../docs/defining-an-mdp.md")]
    pub mod defining_an_mdp {}
    #[doc = include_str!("../docs/reading-the-report.md")]
    pub mod reading_the_report {}
    #[doc = include_str!("../docs/planning.md")]
    pub mod planning {}
    #[doc = include_str!("../docs/irl-gridworld.md")]
    pub mod irl_gridworld {}
    #[doc = include_str!("../docs/probabilistic-irl.md")]
    pub mod probabilistic_irl {}
    #[doc = include_str!("../docs/compounding-errors.md")]
    pub mod compounding_errors {}
    #[doc = include_str!("../docs/formats.md")]
    pub mod formats {}
    #[doc = include_str!("../docs/navigation.md")]
    pub mod navigation {}
    #[doc = include_str!("../docs/theory.md")]
    pub mod theory {}
    #[doc = include_str!("../docs/environments.md")]
    pub mod environments {}
}

#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
