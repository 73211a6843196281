//! The gridworld and objectworld of Levine, Popović & Koltun (2011) (docs/environments.md §2).
//!
//! Both use the "determinism p" convention ([`Noise::Determinism`]) with the benchmark values
//! `p = 0.7`, `γ = 0.9`: 5 actions {stay, +y, +x, −y, −x}; the intended successor gets `p`, each
//! of the other four actions' successors `(1 − p)/4 = 0.075`; off-grid targets are the current
//! cell; mass of identical successors is summed. States `s = y·n + x`. The initial distribution
//! is uniform (demonstrations start uniformly). No horizon by default (`horizon` field; the
//! protocol's demonstrations have `T = 8` steps).
//!
//! **Gridworld** ([`LevineGridworld`], defaults `n = 32`, `b = 4`): `(n/b)² = 64` macro-cells
//! `m(s) = (y / b)·(n / b) + x / b`; macro-cell `i` (in index order) draws `u_i ~ U(0, 1)` from
//! `ChaCha8Rng::seed_from_u64(seed)` and has reward `u_i^8 · 100`, the same for all its cells
//! and all actions. Features ([`LevineFeatures`]):
//! * `Thresholds` (default): `2(n − 1) = 62` binary features, first `[x + 1 ≤ j]` for
//!   `j = 1..n−1`, then `[y + 1 ≤ j]` for `j = 1..n−1` (coordinates 1-based as in the paper;
//!   with 0-based `x` feature `j − 1` is `[x < j]`). The last column has no x-feature set.
//! * `MacroCells`: the "true" features, one-hot macro-cell indicators (`k = 64`).
//!
//! **Objectworld** ([`Objectworld`], defaults `n = 32`, `q = 0.05`, `C1 = 2` outer colours,
//! `C2 = 2` inner colours). Placement (seeded ChaCha8), exactly:
//! for round `r = 0, 1, …, ⌈C1/2⌉ − 1` (its outer colours are `{2r, 2r + 1} ∩ [0, C1)`), scan
//! the cells in index order `s = 0..n²`; at each cell that holds no object draw `u ~ U(0,1)`
//! (`rng.random::<f64>()`); if `u < q` place an object there, with outer colour
//! `2r + rng.random_range(0..m)` (`m` = number of the round's colours, 2 except possibly the
//! last round) and then inner colour `rng.random_range(0..C2)`. Occupied cells draw nothing.
//! Colours are 0-based here (the paper's colour 1 is colour 0).
//!
//! `d_c(s)` is the Euclidean distance between cell centres from `s` to the nearest object whose
//! colour is `c`, or `n√2` if there is none. "Colours" are the `C1` outer colours followed by
//! the `C2` inner colours. Reward (per state, all actions; values and radii are fields):
//! `+5` if `d_outer0(s) < 3` and `d_outer1(s) < 2`; `−10` if `d_outer0(s) < 3` otherwise; `0`
//! elsewhere. Features ([`ObjectFeatures`]):
//! * `Discrete` (default): `[d_c(s) < d]` for every colour `c` (outer then inner) and
//!   `d = 1..n−1`, colour-major: feature `c·(n − 1) + (d − 1)`; `(n − 1)(C1 + C2) = 124`
//!   features at the defaults.
//! * `Continuous`: the `C1 + C2` distances `d_c(s)`.
//!
//! ```
//! use apprentice::envs::{LevineGridworld, Objectworld};
//! let g = LevineGridworld::new().seed(1).build()?;
//! assert_eq!((g.mdp.n_states(), g.mdp.n_rows()), (1024, 5120));
//! assert_eq!(g.mdp.features().unwrap().dim(), 62);
//! let o = Objectworld::new().seed(1).build()?;
//! assert_eq!(o.mdp.features().unwrap().dim(), 124);
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::gridworld::{check_discount, check_probability, Grid, Noise};
use crate::error::{Error, Result};
use crate::mdp::{FeatureMap, Mdp, Rewards};

/// Feature choice of the Levine gridworld.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LevineFeatures {
    /// `2(n − 1)` thresholds `[x + 1 ≤ j]`, `[y + 1 ≤ j]`, `j = 1..n−1`.
    #[default]
    Thresholds,
    /// One-hot macro-cell indicators (the "true" features).
    MacroCells,
}

/// Settings of the Levine gridworld; defaults are docs/environments.md §2.
#[derive(Debug, Clone, PartialEq)]
pub struct LevineGridworld {
    /// Grid side `n` (default 32, at least 2).
    pub size: usize,
    /// Macro-cell side `b` (default 4); must divide `n`.
    pub block: usize,
    /// Determinism `p` (default 0.7).
    pub determinism: f64,
    /// Discount `γ` (default 0.9).
    pub discount: f64,
    /// Reward scale (default 100): macro reward `u^exponent · scale`.
    pub scale: f64,
    /// Exponent (default 8).
    pub exponent: f64,
    /// Features the model carries (default thresholds).
    pub features: LevineFeatures,
    /// Optional horizon (default none).
    pub horizon: Option<usize>,
    /// Seed of the macro-reward draw.
    pub seed: u64,
}

impl Default for LevineGridworld {
    fn default() -> Self {
        LevineGridworld {
            size: 32,
            block: 4,
            determinism: 0.7,
            discount: 0.9,
            scale: 100.0,
            exponent: 8.0,
            features: LevineFeatures::Thresholds,
            horizon: None,
            seed: 0,
        }
    }
}

/// A generated Levine gridworld.
#[derive(Debug, Clone)]
pub struct LevineWorld {
    /// The model: rewards per state, the chosen features.
    pub mdp: Mdp,
    /// The grid geometry.
    pub grid: Grid,
    /// Macro-cell side `b`.
    pub block: usize,
    /// Reward of each macro-cell (`u_i^8 · 100`), which are also the true weights on
    /// `macro_features`.
    pub macro_rewards: Vec<f64>,
    /// Reward per state.
    pub state_rewards: Vec<f64>,
    /// The threshold features (`2(n − 1)`).
    pub threshold_features: FeatureMap,
    /// The one-hot macro-cell ("true") features.
    pub macro_features: FeatureMap,
}

impl LevineGridworld {
    /// The docs/environments.md §2 defaults (n = 32, b = 4, p = 0.7, γ = 0.9, seed 0).
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets the grid side.
    pub fn size(mut self, n: usize) -> Self {
        self.size = n;
        self
    }
    /// Sets the macro-cell side.
    pub fn block(mut self, b: usize) -> Self {
        self.block = b;
        self
    }
    /// Sets the determinism `p`.
    pub fn determinism(mut self, p: f64) -> Self {
        self.determinism = p;
        self
    }
    /// Sets `γ`.
    pub fn discount(mut self, g: f64) -> Self {
        self.discount = g;
        self
    }
    /// Chooses the features the model carries.
    pub fn features(mut self, f: LevineFeatures) -> Self {
        self.features = f;
        self
    }
    /// Sets the horizon.
    pub fn horizon(mut self, t: Option<usize>) -> Self {
        self.horizon = t;
        self
    }
    /// Sets the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Checks the parameters; errors name `size`, `block`, `determinism`, `discount`, `scale`,
    /// `exponent` or `horizon`.
    pub fn check(&self) -> Result<()> {
        check_size(self.size)?;
        Grid::square(self.size)?.blocks(self.block)?;
        check_probability("determinism", self.determinism)?;
        check_discount(self.discount, self.horizon)?;
        if !self.scale.is_finite() {
            return Err(Error::setting("scale", "must be finite"));
        }
        if !(self.exponent.is_finite() && self.exponent > 0.0) {
            return Err(Error::setting(
                "exponent",
                format!("must be a positive finite number, got {}", self.exponent),
            ));
        }
        Ok(())
    }

    /// Generates the world.
    pub fn build(&self) -> Result<LevineWorld> {
        self.check()?;
        let grid = Grid::square(self.size)?;
        let b = self.block;
        let k = grid.blocks(b)?;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let macro_rewards: Vec<f64> = (0..k)
            .map(|_| rng.random::<f64>().powf(self.exponent) * self.scale)
            .collect();
        let n = grid.n_cells();
        let state_rewards: Vec<f64> = (0..n).map(|s| macro_rewards[grid.block_of(s, b)]).collect();
        let threshold = threshold_features(&grid)?;
        let macros = grid.block_features(b)?;
        let chosen = match self.features {
            LevineFeatures::Thresholds => threshold.clone(),
            LevineFeatures::MacroCells => macros.clone(),
        };
        let mdp = levine_model(
            &grid,
            self.determinism,
            self.discount,
            self.horizon,
            &state_rewards,
            chosen,
        )?;
        Ok(LevineWorld {
            mdp,
            grid,
            block: b,
            macro_rewards,
            state_rewards,
            threshold_features: threshold,
            macro_features: macros,
        })
    }
}

fn check_size(n: usize) -> Result<()> {
    if n < 2 {
        return Err(Error::setting(
            "size",
            format!("must be at least 2 (features need n − 1 ≥ 1 thresholds), got {n}"),
        ));
    }
    Grid::square(n).map(|_| ())
}

fn levine_model(
    grid: &Grid,
    p: f64,
    discount: f64,
    horizon: Option<usize>,
    state_rewards: &[f64],
    features: FeatureMap,
) -> Result<Mdp> {
    let n = grid.n_cells();
    let (row_ptr, next, prob) = grid.csr(Noise::Determinism { p })?;
    Ok(Mdp::builder(n, 5)
        .transitions_csr(row_ptr, next, prob)
        .rewards(Rewards::PerState(state_rewards.to_vec()))
        .discount(discount)
        .horizon(horizon)
        .initial(vec![1.0 / n as f64; n])
        .features(features)
        .build()?)
}

/// The `2(n − 1)` threshold features of a square grid: feature `j − 1` is `[x + 1 ≤ j]` and
/// feature `n − 1 + j − 1` is `[y + 1 ≤ j]`, for `j = 1..n−1`.
pub fn threshold_features(grid: &Grid) -> Result<FeatureMap> {
    let n = grid.width;
    if grid.height != n || n < 2 {
        return Err(Error::setting(
            "size",
            "threshold features need a square grid of side at least 2",
        ));
    }
    let k = 2 * (n - 1);
    let mut data = vec![0.0; grid.n_cells() * k];
    for s in 0..grid.n_cells() {
        let (x, y) = grid.coords(s);
        for j in 1..n {
            // `[x + 1 ≤ j]` with 1-based coordinates is `x < j` with 0-based ones.
            if x < j {
                data[s * k + (j - 1)] = 1.0;
            }
            if y < j {
                data[s * k + (n - 1) + (j - 1)] = 1.0;
            }
        }
    }
    Ok(FeatureMap::states(grid.n_cells(), k, data)?)
}

/// Feature choice of the objectworld.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ObjectFeatures {
    /// `[d_c(s) < d]` for `d = 1..n−1` and every colour (outer, then inner), colour-major.
    #[default]
    Discrete,
    /// The `C1 + C2` distances `d_c(s)` (outer colours, then inner colours).
    Continuous,
}

/// An object of the objectworld, at cell `(x, y)`, with 0-based colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Object {
    /// Column.
    pub x: usize,
    /// Row.
    pub y: usize,
    /// Outer colour, `0..C1`.
    pub outer: usize,
    /// Inner colour, `0..C2`.
    pub inner: usize,
}

/// Settings of the objectworld; defaults are docs/environments.md §2.
#[derive(Debug, Clone, PartialEq)]
pub struct Objectworld {
    /// Grid side `n` (default 32, at least 2).
    pub size: usize,
    /// Placement probability `q` (default 0.05).
    pub placement: f64,
    /// Number of outer colours `C1` (default 2, at least 2).
    pub outer_colours: usize,
    /// Number of inner colours `C2` (default 2, at least 1).
    pub inner_colours: usize,
    /// Determinism `p` (default 0.7).
    pub determinism: f64,
    /// Discount `γ` (default 0.9).
    pub discount: f64,
    /// Features the model carries (default discrete).
    pub features: ObjectFeatures,
    /// Reward near both outer colours (default +5).
    pub near_both_reward: f64,
    /// Reward near outer colour 0 only (default −10).
    pub near_first_reward: f64,
    /// Radius for outer colour 0 (default 3, strict `<`).
    pub first_radius: f64,
    /// Radius for outer colour 1 (default 2, strict `<`).
    pub second_radius: f64,
    /// Optional horizon (default none).
    pub horizon: Option<usize>,
    /// Seed of the placement.
    pub seed: u64,
}

impl Default for Objectworld {
    fn default() -> Self {
        Objectworld {
            size: 32,
            placement: 0.05,
            outer_colours: 2,
            inner_colours: 2,
            determinism: 0.7,
            discount: 0.9,
            features: ObjectFeatures::Discrete,
            near_both_reward: 5.0,
            near_first_reward: -10.0,
            first_radius: 3.0,
            second_radius: 2.0,
            horizon: None,
            seed: 0,
        }
    }
}

/// A generated objectworld.
#[derive(Debug, Clone)]
pub struct ObjectworldInstance {
    /// The model: rewards per state, the chosen features.
    pub mdp: Mdp,
    /// The grid geometry.
    pub grid: Grid,
    /// The objects, in placement order (for generated worlds: round, then cell index).
    pub objects: Vec<Object>,
    /// `d_c(s)`, state-major, `C1 + C2` per state (outer colours, then inner colours).
    pub distances: Vec<f64>,
    /// Reward per state.
    pub state_rewards: Vec<f64>,
}

impl ObjectworldInstance {
    /// `d_c(s)` for colour index `c` (outer colours `0..C1`, then inner `C1..C1 + C2`).
    pub fn distance(&self, s: usize, c: usize) -> f64 {
        let k = self.distances.len() / self.grid.n_cells();
        self.distances[s * k + c]
    }
}

impl Objectworld {
    /// The docs/environments.md §2 defaults (n = 32, q = 0.05, C1 = C2 = 2, p = 0.7, γ = 0.9).
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets the grid side.
    pub fn size(mut self, n: usize) -> Self {
        self.size = n;
        self
    }
    /// Sets the placement probability `q`.
    pub fn placement(mut self, q: f64) -> Self {
        self.placement = q;
        self
    }
    /// Sets the numbers of outer and inner colours.
    pub fn colours(mut self, outer: usize, inner: usize) -> Self {
        self.outer_colours = outer;
        self.inner_colours = inner;
        self
    }
    /// Sets the determinism `p`.
    pub fn determinism(mut self, p: f64) -> Self {
        self.determinism = p;
        self
    }
    /// Sets `γ`.
    pub fn discount(mut self, g: f64) -> Self {
        self.discount = g;
        self
    }
    /// Chooses the features the model carries.
    pub fn features(mut self, f: ObjectFeatures) -> Self {
        self.features = f;
        self
    }
    /// Sets the horizon.
    pub fn horizon(mut self, t: Option<usize>) -> Self {
        self.horizon = t;
        self
    }
    /// Sets the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Checks the parameters; errors name `size`, `placement`, `outer_colours`,
    /// `inner_colours`, `determinism`, `discount`, `horizon`, a reward or a radius.
    pub fn check(&self) -> Result<()> {
        check_size(self.size)?;
        check_probability("placement", self.placement)?;
        if self.outer_colours < 2 {
            return Err(Error::setting(
                "outer_colours",
                format!(
                    "the reward rule needs at least 2 outer colours, got {}",
                    self.outer_colours
                ),
            ));
        }
        if self.inner_colours < 1 {
            return Err(Error::setting("inner_colours", "must be at least 1"));
        }
        check_probability("determinism", self.determinism)?;
        check_discount(self.discount, self.horizon)?;
        for (name, v) in [
            ("near_both_reward", self.near_both_reward),
            ("near_first_reward", self.near_first_reward),
        ] {
            if !v.is_finite() {
                return Err(Error::setting(name, format!("must be finite, got {v}")));
            }
        }
        for (name, v) in [
            ("first_radius", self.first_radius),
            ("second_radius", self.second_radius),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::setting(
                    name,
                    format!("must be a finite non-negative number, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// The seeded object placement described in the module docs.
    pub fn place_objects(&self) -> Result<Vec<Object>> {
        self.check()?;
        let grid = Grid::square(self.size)?;
        let n = grid.n_cells();
        let mut occupied = vec![false; n];
        let mut objects = Vec::new();
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let rounds = self.outer_colours.div_ceil(2);
        for r in 0..rounds {
            let first = 2 * r;
            let m = (self.outer_colours - first).min(2);
            for (s, occ) in occupied.iter_mut().enumerate() {
                if *occ {
                    continue;
                }
                if rng.random::<f64>() < self.placement {
                    let outer = first + rng.random_range(0..m);
                    let inner = rng.random_range(0..self.inner_colours);
                    let (x, y) = grid.coords(s);
                    objects.push(Object { x, y, outer, inner });
                    *occ = true;
                }
            }
        }
        Ok(objects)
    }

    /// Generates the world with seeded placement.
    pub fn build(&self) -> Result<ObjectworldInstance> {
        let objects = self.place_objects()?;
        self.build_with_objects(objects)
    }

    /// Builds the world with the given objects (e.g. a hand-placed configuration). Each object
    /// must be on the grid, with colours in range, and at most one object per cell; errors name
    /// `objects`.
    pub fn build_with_objects(&self, objects: Vec<Object>) -> Result<ObjectworldInstance> {
        self.check()?;
        let grid = Grid::square(self.size)?;
        let n = grid.n_cells();
        let (c1, c2) = (self.outer_colours, self.inner_colours);
        let mut occupied = vec![false; n];
        for (i, o) in objects.iter().enumerate() {
            if o.x >= grid.width || o.y >= grid.height {
                return Err(Error::setting(
                    "objects",
                    format!("object {i} at ({}, {}) is off the grid", o.x, o.y),
                ));
            }
            if o.outer >= c1 || o.inner >= c2 {
                return Err(Error::setting(
                    "objects",
                    format!(
                        "object {i} has colours ({}, {}); outer must be < {c1}, inner < {c2}",
                        o.outer, o.inner
                    ),
                ));
            }
            let s = grid.index(o.x, o.y);
            if occupied[s] {
                return Err(Error::setting(
                    "objects",
                    format!("two objects share cell ({}, {})", o.x, o.y),
                ));
            }
            occupied[s] = true;
        }
        let nc = c1 + c2;
        let none = self.size as f64 * std::f64::consts::SQRT_2;
        let mut distances = vec![none; n * nc];
        for s in 0..n {
            let d = &mut distances[s * nc..(s + 1) * nc];
            for o in &objects {
                let e = grid.distance(s, grid.index(o.x, o.y));
                if e < d[o.outer] {
                    d[o.outer] = e;
                }
                if e < d[c1 + o.inner] {
                    d[c1 + o.inner] = e;
                }
            }
        }
        let state_rewards: Vec<f64> = (0..n)
            .map(|s| {
                let (d0, d1) = (distances[s * nc], distances[s * nc + 1]);
                if d0 < self.first_radius && d1 < self.second_radius {
                    self.near_both_reward
                } else if d0 < self.first_radius {
                    self.near_first_reward
                } else {
                    0.0
                }
            })
            .collect();
        let features = match self.features {
            ObjectFeatures::Continuous => FeatureMap::states(n, nc, distances.clone())?,
            ObjectFeatures::Discrete => {
                let m = self.size - 1;
                let k = nc * m;
                let mut data = vec![0.0; n * k];
                for s in 0..n {
                    for c in 0..nc {
                        let dc = distances[s * nc + c];
                        for d in 1..=m {
                            if dc < d as f64 {
                                data[s * k + c * m + (d - 1)] = 1.0;
                            }
                        }
                    }
                }
                FeatureMap::states(n, k, data)?
            }
        };
        let mdp = levine_model(
            &grid,
            self.determinism,
            self.discount,
            self.horizon,
            &state_rewards,
            features,
        )?;
        Ok(ObjectworldInstance {
            mdp,
            grid,
            objects,
            distances,
            state_rewards,
        })
    }
}
