//! Grid geometry and the grid noise conventions shared by every grid world (docs/environments.md
//! §1–§3, §7).
//!
//! **Geometry.** A [`Grid`] is `width × height` cells; cell `(x, y)` (0-based) is state
//! `s = y·width + x`, so for a square grid of side `n`, `s = y·n + x`. A [`Move`] changes one
//! coordinate by ±1 (or nothing, for [`Move::Stay`]). A move that would leave the grid leaves the
//! agent where it is ([`Grid::step`]); for single-axis moves "clamp the target to the grid" and
//! "stay in place" are the same cell, so the two phrasings of the papers agree. Diagonal moves
//! (CliffWorld) clamp each coordinate separately ([`Grid::offset_clamped`]).
//!
//! **Noise conventions** ([`Noise`]); each is a named option and they are never mixed:
//!
//! * [`Noise::Determinism`] `{ p }` (Levine, Popović & Koltun 2011): 5 actions
//!   [`LEVINE_ACTIONS`] = {stay, +y, +x, −y, −x}. Action `a` moves as intended with probability
//!   `p` and as each of the *other four* actions with probability `(1 − p)/4`. Targets off the
//!   grid are the current cell. Mass of moves with the same successor is summed.
//! * [`Noise::Slip`] `{ w }` (the common Python IRL gridworld): 4 actions [`COMPASS_ACTIONS`] =
//!   {+x, +y, −x, −y}. The intended neighbour gets `1 − w + w/4`, each other compass neighbour
//!   `w/4`; mass aimed off the grid stays in place.
//! * [`Noise::Fail`] `{ f }` (Abbeel & Ng 2004): 4 actions [`COMPASS_ACTIONS`]. With probability
//!   `f` the action fails and the agent moves in a direction drawn uniformly from **all four**
//!   compass directions, *the intended one included*. So the intended neighbour gets
//!   `1 − f + f/4` and each other neighbour `f/4`: the same kernel as `Slip { w: f }`. It is kept
//!   as its own name so that a model says which paper's wording it follows.
//!
//! Worked numbers (hand-derived; `tests/envs.rs` checks them). On a 3 × 3 grid at the corner
//! `(0, 0)` (state 0):
//!
//! * `Slip { w: 0.3 }`, action +x: `(1,0)` gets `1 − 0.3 + 0.075 = 0.775`, `(0,1)` gets `0.075`,
//!   and the two off-grid moves (−x, −y) leave the agent at `(0,0)`: `2 · 0.075 = 0.15`.
//!   Action −x (aimed off-grid): `(0,0)` gets `0.775 + 0.075 = 0.85`, `(1,0)` and `(0,1)` get
//!   `0.075` each.
//! * `Determinism { p: 0.7 }`, action +x: `(1,0)` gets `0.7`, `(0,1)` gets `0.075`, and stay, −x,
//!   −y all end at `(0,0)`: `3 · 0.075 = 0.225`. Action stay: `(0,0)` gets
//!   `0.7 + 2 · 0.075 = 0.85`, `(1,0)` and `(0,1)` get `0.075`.
//!
//! ```
//! use apprentice::envs::gridworld::{Grid, Move, Noise};
//! let g = Grid::square(3)?;
//! assert_eq!(g.index(1, 2), 7);
//! assert_eq!(g.coords(7), (1, 2));
//! assert_eq!(g.step(0, Move::MinusX), 0); // off the grid: stay
//! let (row_ptr, next, prob) = g.csr(Noise::Slip { w: 0.3 })?;
//! // State 0, action 0 (+x): successors 0, 1, 3 with 0.15, 0.775, 0.075.
//! let (a, b) = (row_ptr[0], row_ptr[1]);
//! assert_eq!(&next[a..b], &[0, 1, 3]);
//! assert!((prob[a] - 0.15).abs() < 1e-15 && (prob[a + 1] - 0.775).abs() < 1e-15);
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::error::{Error, Result};
use crate::mdp::FeatureMap;

/// A unit move on the grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Move {
    /// No move.
    Stay,
    /// `x + 1`.
    PlusX,
    /// `y + 1`.
    PlusY,
    /// `x − 1`.
    MinusX,
    /// `y − 1`.
    MinusY,
}

impl Move {
    /// `(dx, dy)`.
    pub fn delta(self) -> (isize, isize) {
        match self {
            Move::Stay => (0, 0),
            Move::PlusX => (1, 0),
            Move::PlusY => (0, 1),
            Move::MinusX => (-1, 0),
            Move::MinusY => (0, -1),
        }
    }
}

/// Action order of the "determinism p" convention: {stay, +y, +x, −y, −x} (Levine et al.).
pub const LEVINE_ACTIONS: [Move; 5] = [
    Move::Stay,
    Move::PlusY,
    Move::PlusX,
    Move::MinusY,
    Move::MinusX,
];

/// Action order of the 4-action conventions ("slip w", "fail f"): {+x, +y, −x, −y}.
/// In a picture with `y` growing upwards: right, up, left, down.
pub const COMPASS_ACTIONS: [Move; 4] = [Move::PlusX, Move::PlusY, Move::MinusX, Move::MinusY];

/// A grid-noise convention; see the module docs for the exact probabilities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Noise {
    /// Levine et al.: 5 actions [`LEVINE_ACTIONS`]; intended successor `p`, each of the other
    /// four actions' successors `(1 − p)/4`.
    Determinism {
        /// Probability of the intended successor.
        p: f64,
    },
    /// 4 actions [`COMPASS_ACTIONS`]; intended neighbour `1 − w + w/4`, each other `w/4`.
    Slip {
        /// Slip weight.
        w: f64,
    },
    /// Abbeel & Ng: 4 actions [`COMPASS_ACTIONS`]; with probability `f` a uniformly random one
    /// of the 4 directions (the intended one included), so the intended neighbour gets
    /// `1 − f + f/4` and each other `f/4`.
    Fail {
        /// Failure probability.
        f: f64,
    },
}

impl Noise {
    /// The moves the actions intend, in action order.
    pub fn actions(&self) -> &'static [Move] {
        match self {
            Noise::Determinism { .. } => &LEVINE_ACTIONS,
            Noise::Slip { .. } | Noise::Fail { .. } => &COMPASS_ACTIONS,
        }
    }

    /// Number of actions (5 or 4).
    pub fn n_actions(&self) -> usize {
        self.actions().len()
    }

    /// Checks that the parameter is a probability; the error names `determinism`, `slip` or
    /// `fail`.
    pub fn check(&self) -> Result<()> {
        let (name, v) = match *self {
            Noise::Determinism { p } => ("determinism", p),
            Noise::Slip { w } => ("slip", w),
            Noise::Fail { f } => ("fail", f),
        };
        check_probability(name, v)
    }

    /// Probability of each move (in [`Noise::actions`] order) when action `a` is taken, before
    /// the grid boundary is applied.
    pub fn move_probabilities(&self, a: usize) -> Vec<(Move, f64)> {
        let moves = self.actions();
        let (hit, miss) = match *self {
            Noise::Determinism { p } => (p, (1.0 - p) / 4.0),
            Noise::Slip { w: e } | Noise::Fail { f: e } => ((1.0 - e) + e / 4.0, e / 4.0),
        };
        moves
            .iter()
            .enumerate()
            .map(|(j, &m)| (m, if j == a { hit } else { miss }))
            .collect()
    }
}

/// Checks `value ∈ [0, 1]` (finite), naming the setting.
pub(crate) fn check_probability(name: &'static str, value: f64) -> Result<()> {
    if !(value.is_finite() && (0.0..=1.0).contains(&value)) {
        return Err(Error::setting(
            name,
            format!(
                "must be a probability in [0, 1], got {}",
                crate::error::Num(value)
            ),
        ));
    }
    Ok(())
}

/// Checks a discount (and horizon) before the builder does, so the error names the setting.
pub(crate) fn check_discount(g: f64, horizon: Option<usize>) -> Result<()> {
    if horizon == Some(0) {
        return Err(Error::setting("horizon", "must be at least 1"));
    }
    let ok = match horizon {
        Some(_) => g.is_finite() && (0.0..=1.0).contains(&g),
        None => g.is_finite() && (0.0..1.0).contains(&g),
    };
    if !ok {
        return Err(Error::setting(
            "discount",
            format!(
                "must be in [0, 1) (or [0, 1] with a finite horizon), got {g} with horizon {horizon:?}"
            ),
        ));
    }
    Ok(())
}

/// A rectangular grid of cells; `s = y·width + x`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Grid {
    /// Number of columns.
    pub width: usize,
    /// Number of rows.
    pub height: usize,
}

impl Grid {
    /// A `width × height` grid; both must be at least 1 (errors name `width` / `height`).
    pub fn new(width: usize, height: usize) -> Result<Grid> {
        if width == 0 {
            return Err(Error::setting("width", "must be at least 1"));
        }
        if height == 0 {
            return Err(Error::setting("height", "must be at least 1"));
        }
        match width.checked_mul(height) {
            Some(c) if c <= u32::MAX as usize => Ok(Grid { width, height }),
            _ => Err(Error::setting(
                "width",
                format!("{width} × {height} cells exceed the u32 state range"),
            )),
        }
    }

    /// An `n × n` grid; `n` must be at least 1 (the error names `size`).
    pub fn square(n: usize) -> Result<Grid> {
        if n == 0 {
            return Err(Error::setting("size", "must be at least 1"));
        }
        Grid::new(n, n)
            .map_err(|_| Error::setting("size", format!("{n}² cells exceed the u32 state range")))
    }

    /// Number of cells `width · height`.
    pub fn n_cells(&self) -> usize {
        self.width * self.height
    }

    /// State of cell `(x, y)`.
    pub fn index(&self, x: usize, y: usize) -> usize {
        debug_assert!(x < self.width && y < self.height);
        y * self.width + x
    }

    /// Cell `(x, y)` of state `s`.
    pub fn coords(&self, s: usize) -> (usize, usize) {
        (s % self.width, s / self.width)
    }

    /// Whether `(x, y)` lies on the grid.
    pub fn contains(&self, x: isize, y: isize) -> bool {
        x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height
    }

    /// The state `(dx, dy)` away from `s`, or `None` if that is off the grid.
    pub fn offset(&self, s: usize, dx: isize, dy: isize) -> Option<usize> {
        let (x, y) = self.coords(s);
        let (tx, ty) = (x as isize + dx, y as isize + dy);
        self.contains(tx, ty)
            .then(|| self.index(tx as usize, ty as usize))
    }

    /// The state one move away from `s`; a move off the grid stays at `s`.
    pub fn step(&self, s: usize, m: Move) -> usize {
        let (dx, dy) = m.delta();
        self.offset(s, dx, dy).unwrap_or(s)
    }

    /// The state `(dx, dy)` away from `s` with each coordinate clamped to the grid separately.
    pub fn offset_clamped(&self, s: usize, dx: isize, dy: isize) -> usize {
        let (x, y) = self.coords(s);
        let tx = (x as isize + dx).clamp(0, self.width as isize - 1) as usize;
        let ty = (y as isize + dy).clamp(0, self.height as isize - 1) as usize;
        self.index(tx, ty)
    }

    /// Euclidean distance between the cells of two states.
    pub fn distance(&self, s: usize, t: usize) -> f64 {
        let (x0, y0) = self.coords(s);
        let (x1, y1) = self.coords(t);
        let dx = x0 as f64 - x1 as f64;
        let dy = y0 as f64 - y1 as f64;
        (dx * dx + dy * dy).sqrt()
    }

    /// Checks that `b × b` blocks tile the grid; returns the number of blocks. Errors name
    /// `block`.
    pub fn blocks(&self, b: usize) -> Result<usize> {
        if b == 0 {
            return Err(Error::setting("block", "must be at least 1"));
        }
        if !self.width.is_multiple_of(b) || !self.height.is_multiple_of(b) {
            return Err(Error::setting(
                "block",
                format!(
                    "a block side of {b} does not divide the grid ({} × {})",
                    self.width, self.height
                ),
            ));
        }
        Ok((self.width / b) * (self.height / b))
    }

    /// Block (macro-cell) index of state `s` for `b × b` blocks: blocks are numbered like
    /// cells, `(y / b)·(width / b) + x / b`. Assumes `b` divides the grid ([`Grid::blocks`]).
    pub fn block_of(&self, s: usize, b: usize) -> usize {
        let (x, y) = self.coords(s);
        (y / b) * (self.width / b) + x / b
    }

    /// One-hot block (macro-cell) indicator features, `k` = number of blocks.
    pub fn block_features(&self, b: usize) -> Result<FeatureMap> {
        let k = self.blocks(b)?;
        let n = self.n_cells();
        let mut data = vec![0.0; n * k];
        for s in 0..n {
            data[s * k + self.block_of(s, b)] = 1.0;
        }
        Ok(FeatureMap::states(n, k, data)?)
    }

    /// The CSR arrays `(row_ptr, next, prob)` of the grid under `noise`, row `s·A + a` for
    /// action `a` of [`Noise::actions`]. Successors of a row are sorted and distinct (the mass of
    /// moves landing on the same cell is summed), with no zero entries. Built directly, without
    /// triplets: O(S·A) time.
    pub fn csr(&self, noise: Noise) -> Result<(Vec<usize>, Vec<u64>, Vec<f64>)> {
        noise.check()?;
        let n = self.n_cells();
        let na = noise.n_actions();
        let rows = n * na;
        let mut row_ptr = Vec::with_capacity(rows + 1);
        let mut next = Vec::with_capacity(rows * 3);
        let mut prob = Vec::with_capacity(rows * 3);
        row_ptr.push(0usize);
        let per_action: Vec<Vec<(Move, f64)>> =
            (0..na).map(|a| noise.move_probabilities(a)).collect();
        let mut acc: Vec<(u64, f64)> = Vec::with_capacity(5);
        for s in 0..n {
            for moves in &per_action {
                acc.clear();
                for &(m, p) in moves {
                    let t = self.step(s, m) as u64;
                    match acc.iter_mut().find(|e| e.0 == t) {
                        Some(e) => e.1 += p,
                        None => acc.push((t, p)),
                    }
                }
                acc.sort_by_key(|e| e.0);
                for &(t, p) in &acc {
                    if p != 0.0 {
                        next.push(t);
                        prob.push(p);
                    }
                }
                row_ptr.push(next.len());
            }
        }
        Ok((row_ptr, next, prob))
    }
}
