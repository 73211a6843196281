//! Seeded generators of benchmark worlds (docs/environments.md). Every generator is deterministic
//! given its parameters and seed (ChaCha8).

pub mod diagnostic;
pub mod garnet;
pub mod gridworld;
pub mod imitation;
pub mod levine;
pub mod macro_gridworld;
pub mod navigation;
pub mod navigation_targets;
pub mod slippery;
pub mod theory;

pub use garnet::{Garnet, Successors};
pub use gridworld::{Grid, Move, Noise};
pub use levine::{
    LevineFeatures, LevineGridworld, LevineWorld, Object, ObjectFeatures, Objectworld,
    ObjectworldInstance,
};
pub use macro_gridworld::{MacroGridworld, MacroWorld};
pub use navigation::{Maze, Navigation, NavigationFeatures, NavigationTask};
pub use slippery::{SlipperyFeatures, SlipperyGridworld};
