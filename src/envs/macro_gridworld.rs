//! The macro-cell gridworld of Abbeel & Ng (2004) (docs/environments.md §1; the seed report's §4.1
//! experiment).
//!
//! * An `n × n` grid (default `n = 16`), `s = y·n + x`, split into `(n/b)²` macro-cells of
//!   `b × b` cells (default `b = 2`, so 64 macro-cells), numbered like cells:
//!   `m(s) = (y / b)·(n / b) + x / b`.
//! * Features `φ(s)`: the one-hot macro-cell indicator (`k = (n/b)² = 64`).
//! * True reward `R*(s) = w*·φ(s) = w*_{m(s)}`, with sparse random weights: `u_i ~ U(0, 1)`
//!   drawn for `i = 0..k` in order from `ChaCha8Rng::seed_from_u64(seed)`, `w_i = u_i^8`, then
//!   `w* = w / ‖w‖₁` (so `‖w*‖₁ = 1`). The exponent 8 is the field `exponent`.
//! * Dynamics: the "fail f" convention with `f = 0.3` ([`Noise::Fail`]): 4 actions
//!   [`COMPASS_ACTIONS`](super::gridworld::COMPASS_ACTIONS) = {+x, +y, −x, −y} (right, up, left, down with `y` upwards); with
//!   probability `f` the action fails and the agent moves in a uniformly random one of the 4
//!   directions, **the intended one included**, so the intended neighbour gets
//!   `1 − f + f/4 = 0.775` and each other neighbour `f/4 = 0.075`; moves off the grid leave the
//!   agent in place.
//! * Initial distribution uniform over all `n²` cells; episodes last `T = 20` steps (the model's
//!   horizon, field `horizon`); `γ = 0.99` (the model's discount, used for feature
//!   expectations). The model carries both: discounted solvers use `γ` and ignore `T`;
//!   finite-horizon methods use `T` steps discounted by `γ`. Set `horizon = None` for a purely
//!   discounted model.
//!
//! The returned [`MacroWorld`] holds the model (rewards `R*` for every action, features `φ`) and
//! the weights `w*`.
//!
//! ```
//! use apprentice::envs::MacroGridworld;
//! let world = MacroGridworld::new().seed(3).build()?;
//! assert_eq!(world.mdp.n_states(), 256);
//! assert_eq!(world.mdp.n_rows(), 256 * 4);
//! assert_eq!(world.mdp.features().unwrap().dim(), 64);
//! assert!((world.true_weights.iter().sum::<f64>() - 1.0).abs() < 1e-12);
//! assert_eq!(world.mdp.horizon(), Some(20));
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::gridworld::{check_discount, check_probability, Grid, Noise};
use crate::error::{Error, Result};
use crate::mdp::{Mdp, Rewards};

/// Settings of the macro-cell gridworld; defaults are docs/environments.md §1.
#[derive(Debug, Clone, PartialEq)]
pub struct MacroGridworld {
    /// Grid side `n` (default 16).
    pub size: usize,
    /// Macro-cell side `b` (default 2); must divide `n`.
    pub block: usize,
    /// Failure probability `f` (default 0.3).
    pub fail: f64,
    /// Sparsity exponent: `w_i = u_i^exponent` before normalising (default 8).
    pub exponent: f64,
    /// Discount `γ` (default 0.99).
    pub discount: f64,
    /// Episode length `T` (default `Some(20)`).
    pub horizon: Option<usize>,
    /// Seed of the weight draw.
    pub seed: u64,
}

impl Default for MacroGridworld {
    fn default() -> Self {
        MacroGridworld {
            size: 16,
            block: 2,
            fail: 0.3,
            exponent: 8.0,
            discount: 0.99,
            horizon: Some(20),
            seed: 0,
        }
    }
}

/// A generated macro-cell gridworld.
#[derive(Debug, Clone)]
pub struct MacroWorld {
    /// The model: rewards `R*(s)` for every action, one-hot macro-cell features.
    pub mdp: Mdp,
    /// The grid geometry.
    pub grid: Grid,
    /// Macro-cell side `b`.
    pub block: usize,
    /// The true weights `w*` (length `(n/b)²`, `‖w*‖₁ = 1`).
    pub true_weights: Vec<f64>,
    /// `R*(s)` per state.
    pub state_rewards: Vec<f64>,
}

impl MacroGridworld {
    /// The docs/environments.md §1 defaults (n = 16, b = 2, f = 0.3, γ = 0.99, T = 20, seed 0).
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets the grid side `n`.
    pub fn size(mut self, n: usize) -> Self {
        self.size = n;
        self
    }
    /// Sets the macro-cell side `b`.
    pub fn block(mut self, b: usize) -> Self {
        self.block = b;
        self
    }
    /// Sets the failure probability `f`.
    pub fn fail(mut self, f: f64) -> Self {
        self.fail = f;
        self
    }
    /// Sets the sparsity exponent.
    pub fn exponent(mut self, e: f64) -> Self {
        self.exponent = e;
        self
    }
    /// Sets `γ`.
    pub fn discount(mut self, g: f64) -> Self {
        self.discount = g;
        self
    }
    /// Sets the episode length (`None`: purely discounted).
    pub fn horizon(mut self, t: Option<usize>) -> Self {
        self.horizon = t;
        self
    }
    /// Sets the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Checks the parameters; errors name `size`, `block`, `fail`, `exponent`, `discount` or
    /// `horizon`.
    pub fn check(&self) -> Result<()> {
        let grid = Grid::square(self.size)?;
        grid.blocks(self.block)?;
        check_probability("fail", self.fail)?;
        if !(self.exponent.is_finite() && self.exponent > 0.0) {
            return Err(Error::setting(
                "exponent",
                format!("must be a positive finite number, got {}", self.exponent),
            ));
        }
        check_discount(self.discount, self.horizon)
    }

    /// Generates the world.
    pub fn build(&self) -> Result<MacroWorld> {
        self.check()?;
        let grid = Grid::square(self.size)?;
        let b = self.block;
        let k = grid.blocks(b)?;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let raw: Vec<f64> = (0..k)
            .map(|_| rng.random::<f64>().powf(self.exponent))
            .collect();
        let total: f64 = raw.iter().sum();
        if !(total > 0.0 && total.is_finite()) {
            return Err(Error::setting(
                "seed",
                "drew weights that are all zero; use another seed",
            ));
        }
        let true_weights: Vec<f64> = raw.iter().map(|w| w / total).collect();
        let n = grid.n_cells();
        let state_rewards: Vec<f64> = (0..n).map(|s| true_weights[grid.block_of(s, b)]).collect();
        let (row_ptr, next, prob) = grid.csr(Noise::Fail { f: self.fail })?;
        let mdp = Mdp::builder(n, 4)
            .transitions_csr(row_ptr, next, prob)
            .rewards(Rewards::PerState(state_rewards.clone()))
            .discount(self.discount)
            .horizon(self.horizon)
            .initial(vec![1.0 / n as f64; n])
            .features(grid.block_features(b)?)
            .build()?;
        Ok(MacroWorld {
            mdp,
            grid,
            block: b,
            true_weights,
            state_rewards,
        })
    }
}
