//! The slippery gridworld of the common Python IRL codes (docs/environments.md §3), for side-by-side
//! runs against Python peers.
//!
//! * `n × n` grid, `s = y·n + x`; 4 actions {+x, +y, −x, −y}
//!   ([`COMPASS_ACTIONS`](super::gridworld::COMPASS_ACTIONS)).
//! * "slip w" ([`Noise::Slip`], default `w = 0.3`): the intended neighbour gets
//!   `1 − w + w/4 = 0.775`, each other compass neighbour `w/4 = 0.075`; mass aimed off the grid
//!   stays in place (so at a corner, aiming off the grid keeps `1 − w/2 = 0.85` in place).
//! * Reward 1 at `(n − 1, n − 1)` (state `n² − 1`), 0 elsewhere, for every action.
//! * Initial distribution: all mass on state 0, the corner opposite the goal.
//! * `γ = 0.9`; optional finite horizon, `3n` for MCE IRL ([`SlipperyGridworld::finite_horizon`]).
//!   The peers' runs use `n ∈ {16, 32, 64, 128}`, 64 demonstrations of length `3n` from state 0.
//! * Features ([`SlipperyFeatures`]): one-hot states by default (the peers' identity feature
//!   matrix). That matrix is dense, `n⁴` entries, so above [`ONE_HOT_LIMIT`] entries (n = 128:
//!   16 384² ≈ 2.7·10⁸, 2 GiB) it is refused with an error naming `features`; choose
//!   `Coordinates` (one-hot `x` then one-hot `y`, `2n` features) or `None` there.
//!
//! The transition arrays are written directly in CSR form (no triplets), so n = 128
//! (16 384 states, 65 536 rows) builds in milliseconds.
//!
//! ```
//! use apprentice::envs::{SlipperyFeatures, SlipperyGridworld};
//! let mdp = SlipperyGridworld::new(16).finite_horizon().build()?;
//! assert_eq!((mdp.n_states(), mdp.n_rows(), mdp.horizon()), (256, 1024, Some(48)));
//! assert_eq!(mdp.rewards()[mdp.row(255, 0)], 1.0);
//! let big = SlipperyGridworld::new(128).features(SlipperyFeatures::None).build()?;
//! assert_eq!(big.n_states(), 16_384);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::gridworld::{check_discount, check_probability, Grid, Noise};
use crate::error::{Error, Result};
use crate::mdp::{FeatureMap, Mdp, Rewards};

/// Largest dense one-hot feature matrix (entries) the slippery gridworld builds: 2²⁶
/// (512 MiB of f64); n = 64 (2²⁴ entries) fits, n = 128 (2²⁸) does not.
pub const ONE_HOT_LIMIT: usize = 1 << 26;

/// Feature choice of the slippery gridworld.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SlipperyFeatures {
    /// One-hot states (`k = n²`), dense.
    #[default]
    OneHot,
    /// One-hot `x` (features `0..n`) followed by one-hot `y` (features `n..2n`).
    Coordinates,
    /// No feature map.
    None,
}

/// Settings of the slippery gridworld; defaults are docs/environments.md §3.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipperyGridworld {
    /// Grid side `n` (at least 1).
    pub size: usize,
    /// Slip probability `w` (default 0.3).
    pub slip: f64,
    /// Discount `γ` (default 0.9).
    pub discount: f64,
    /// Optional horizon (default none; [`SlipperyGridworld::finite_horizon`] sets `3n`).
    pub horizon: Option<usize>,
    /// Features (default one-hot).
    pub features: SlipperyFeatures,
}

impl SlipperyGridworld {
    /// An `n × n` slippery gridworld with `w = 0.3`, `γ = 0.9`, no horizon, one-hot features.
    pub fn new(n: usize) -> Self {
        SlipperyGridworld {
            size: n,
            slip: 0.3,
            discount: 0.9,
            horizon: None,
            features: SlipperyFeatures::OneHot,
        }
    }
    /// Sets the slip probability `w`.
    pub fn slip(mut self, w: f64) -> Self {
        self.slip = w;
        self
    }
    /// Sets `γ`.
    pub fn discount(mut self, g: f64) -> Self {
        self.discount = g;
        self
    }
    /// Sets the horizon.
    pub fn horizon(mut self, t: Option<usize>) -> Self {
        self.horizon = t;
        self
    }
    /// Sets the horizon to `3n` (the MCE IRL setting).
    pub fn finite_horizon(mut self) -> Self {
        self.horizon = Some(3 * self.size);
        self
    }
    /// Chooses the features.
    pub fn features(mut self, f: SlipperyFeatures) -> Self {
        self.features = f;
        self
    }

    /// Checks the parameters; errors name `size`, `slip`, `discount`, `horizon` or `features`.
    pub fn check(&self) -> Result<()> {
        let grid = Grid::square(self.size)?;
        check_probability("slip", self.slip)?;
        check_discount(self.discount, self.horizon)?;
        if self.features == SlipperyFeatures::OneHot {
            let cells = grid.n_cells();
            if cells.checked_mul(cells).is_none_or(|e| e > ONE_HOT_LIMIT) {
                return Err(Error::setting(
                    "features",
                    format!(
                        "one-hot features for {cells} states need {cells}² dense entries \
                         (limit {ONE_HOT_LIMIT}); use Coordinates or None"
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Generates the model.
    pub fn build(&self) -> Result<Mdp> {
        self.check()?;
        let grid = Grid::square(self.size)?;
        let n = grid.n_cells();
        let (row_ptr, next, prob) = grid.csr(Noise::Slip { w: self.slip })?;
        let mut rewards = vec![0.0; n];
        rewards[n - 1] = 1.0;
        let mut initial = vec![0.0; n];
        initial[0] = 1.0;
        let mut b = Mdp::builder(n, 4)
            .transitions_csr(row_ptr, next, prob)
            .rewards(Rewards::PerState(rewards))
            .discount(self.discount)
            .horizon(self.horizon)
            .initial(initial);
        match self.features {
            SlipperyFeatures::OneHot => b = b.features(FeatureMap::one_hot_states(n)),
            SlipperyFeatures::Coordinates => {
                let side = self.size;
                let k = 2 * side;
                let mut data = vec![0.0; n * k];
                for s in 0..n {
                    let (x, y) = grid.coords(s);
                    data[s * k + x] = 1.0;
                    data[s * k + side + y] = 1.0;
                }
                b = b.features(FeatureMap::states(n, k, data)?);
            }
            SlipperyFeatures::None => {}
        }
        Ok(b.build()?)
    }
}
