//! Small diagnostic MDPs after the `seals` suite (Gleave et al.; docs/environments.md §7).
//!
//! Conventions shared by all of them, chosen to match `seals`' tabular models:
//! * rewards are per state, `r(s, a) = R(s)`, collected for the state the step *starts* in
//!   (seals computes the reward of the state left);
//! * the initial state is state 0 unless stated otherwise (seals' default);
//! * features are one-hot states (seals' default feature matrix is the identity);
//! * fixed horizon (seals' `max_episode_steps`) and discount 1 by default (field `discount`;
//!   any value in `[0, 1]` is accepted with a horizon).
//!
//! | world | states | actions | horizon | exact dynamics |
//! |---|---|---|---|---|
//! | [`RiskyPath`] | 4 | 2 | 5 | 0 →(a0) 1 →(a0) 2; 0 →(a1) {2, 3} at ½/½; 1 →(a1) 1; 2, 3 absorbing; `R = [0, 0, 1, −100]` |
//! | [`EarlyTerm`] | 3 | 2 | 10 | 0 →(both) 1; 1 →(a0) 0; 1 →(a1) 2; 2 absorbing (terminal); `R = ±1` |
//! | [`InitShift`] | 7 | 2 | 3 | non-leaf `s ∈ {0,1,2}` →(a) `2s + 1 + a`; leaves 3..6 absorbing; `R = [0,0,0,1,−1,−1,2]`; start 0 (expert) or 1 (learner) |
//! | [`Branching`] | `1 + B·L` = 21 | `B` = 2 | 11 | on-path `s` (multiple of `B`, not last) →(a) `s + a + 1`; every other state absorbing; `R = 1` at the last state |
//! | [`CliffWorld`] | `W·H` = 28 | 4 | 9 | diagonal moves with wind; see [`CliffWorld`] |
//!
//! ```
//! use apprentice::envs::diagnostic::{Branching, CliffWorld, EarlyTerm, InitShift, RiskyPath};
//! let risky = RiskyPath::new().build()?;
//! assert_eq!((risky.n_states(), risky.horizon()), (4, Some(5)));
//! let early = EarlyTerm::negative().build()?;
//! assert_eq!(early.rewards()[0], -1.0);
//! assert_eq!(InitShift::learner().build()?.initial()[1], 1.0);
//! assert_eq!(Branching::new().build()?.n_states(), 21);
//! assert_eq!(CliffWorld::new().build()?.n_states(), 28);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::gridworld::{check_discount, check_probability, Grid};
use crate::error::{Error, Result};
use crate::mdp::{FeatureMap, Mdp, Rewards};

fn delta(n: usize, s: usize) -> Vec<f64> {
    let mut v = vec![0.0; n];
    v[s] = 1.0;
    v
}

/// The parts of a small tabular model, before the horizon and discount.
struct Tabular {
    n: usize,
    a: usize,
    rows: Vec<Vec<(usize, f64)>>,
    rewards: Vec<f64>,
    start: usize,
    features: FeatureMap,
}

impl Tabular {
    fn build(self, discount: f64, horizon: usize) -> Result<Mdp> {
        check_discount(discount, Some(horizon))?;
        Ok(Mdp::builder(self.n, self.a)
            .transitions_rows(self.rows)
            .rewards(Rewards::PerState(self.rewards))
            .discount(discount)
            .horizon(Some(horizon))
            .initial(delta(self.n, self.start))
            .features(self.features)
            .build()?)
    }
}

/// RiskyPath: a safe path 0 → 1 → 2 and a risky action at 0 reaching 2 or 3 with probability
/// ½ each; `R = [0, 0, 1, −100]`, horizon 5, start 0. Action 0 is "safe" (0 → 1, 1 → 2), action
/// 1 is "risky" at 0 and "wait" at 1 (1 → 1); states 2 and 3 are absorbing under both actions.
/// With horizon 5 and γ = 1 the safe path is worth `R(2)·3 = 3` from state 0, the risky action
/// `½·4 + ½·(−400) = −198`.
#[derive(Debug, Clone, PartialEq)]
pub struct RiskyPath {
    /// Horizon (default 5).
    pub horizon: usize,
    /// Discount (default 1).
    pub discount: f64,
}

impl Default for RiskyPath {
    fn default() -> Self {
        RiskyPath {
            horizon: 5,
            discount: 1.0,
        }
    }
}

impl RiskyPath {
    /// Horizon 5, discount 1.
    pub fn new() -> Self {
        Self::default()
    }
    /// Builds the model.
    pub fn build(&self) -> Result<Mdp> {
        let rows = vec![
            vec![(1, 1.0)],
            vec![(2, 0.5), (3, 0.5)],
            vec![(2, 1.0)],
            vec![(1, 1.0)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
            vec![(3, 1.0)],
            vec![(3, 1.0)],
        ];
        Tabular {
            n: 4,
            a: 2,
            rows,
            rewards: vec![0.0, 0.0, 1.0, -100.0],
            start: 0,
            features: FeatureMap::one_hot_states(4),
        }
        .build(self.discount, self.horizon)
    }
}

/// How [`EarlyTerm`] represents its terminal state 2 in a fixed-horizon model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TerminalState {
    /// seals' semantics: entering state 2 ends the episode, so nothing is collected after it.
    /// State 2 is absorbing with reward 0 (the step *into* 2 still earns `R(1)`).
    #[default]
    Terminate,
    /// No termination: state 2 is absorbing and keeps paying `±1` until the horizon, so all
    /// policies earn the same `±horizon`. Useful to show the difference.
    Continue,
}

/// EarlyTerm±: state 0 moves to 1 under both actions; at 1, action 0 returns to 0 and action 1
/// moves to the terminal state 2; `R = ±1` in states 0 and 1; horizon 10; start 0. Under
/// [`TerminalState::Terminate`] (default), with `R = +1` the best policy alternates 0 ↔ 1 and
/// earns 10; with `R = −1` it terminates as early as possible (0 → 1 → 2) and earns −2.
#[derive(Debug, Clone, PartialEq)]
pub struct EarlyTerm {
    /// `+1` (EarlyTerm+) or `−1` (EarlyTerm−) rewards.
    pub positive: bool,
    /// Horizon (default 10).
    pub horizon: usize,
    /// Discount (default 1).
    pub discount: f64,
    /// Terminal-state convention (default: terminate, reward 0 after).
    pub termination: TerminalState,
}

impl EarlyTerm {
    /// EarlyTerm+ (`R = +1`).
    pub fn positive() -> Self {
        EarlyTerm {
            positive: true,
            horizon: 10,
            discount: 1.0,
            termination: TerminalState::Terminate,
        }
    }
    /// EarlyTerm− (`R = −1`).
    pub fn negative() -> Self {
        EarlyTerm {
            positive: false,
            ..Self::positive()
        }
    }
    /// Sets the terminal-state convention.
    pub fn termination(mut self, t: TerminalState) -> Self {
        self.termination = t;
        self
    }
    /// Builds the model.
    pub fn build(&self) -> Result<Mdp> {
        let r = if self.positive { 1.0 } else { -1.0 };
        let r2 = match self.termination {
            TerminalState::Terminate => 0.0,
            TerminalState::Continue => r,
        };
        let rows = vec![
            vec![(1, 1.0)],
            vec![(1, 1.0)],
            vec![(0, 1.0)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
            vec![(2, 1.0)],
        ];
        Tabular {
            n: 3,
            a: 2,
            rows,
            rewards: vec![r, r, r2],
            start: 0,
            features: FeatureMap::one_hot_states(3),
        }
        .build(self.discount, self.horizon)
    }
}

/// InitShift: a depth-2 full binary tree, root 0, inner nodes 1 and 2, leaves 3..6; from a
/// non-leaf `s`, action `a ∈ {0, 1}` moves to `2s + 1 + a`; leaves are absorbing; leaf rewards
/// `[1, −1, −1, 2]` (`R = [0, 0, 0, 1, −1, −1, 2]`); horizon 3. The expert starts at the root
/// 0 (and goes to leaf 6), the learner at node 1 (it can reach only leaves 3 and 4).
#[derive(Debug, Clone, PartialEq)]
pub struct InitShift {
    /// Start state (default 0; must be below 7).
    pub start: usize,
    /// Horizon (default 3).
    pub horizon: usize,
    /// Discount (default 1).
    pub discount: f64,
}

impl InitShift {
    /// The expert's version: start at the root 0.
    pub fn expert() -> Self {
        InitShift {
            start: 0,
            horizon: 3,
            discount: 1.0,
        }
    }
    /// The learner's version: start at node 1.
    pub fn learner() -> Self {
        InitShift {
            start: 1,
            ..Self::expert()
        }
    }
    /// Builds the model; an error names `start` if it is not a state.
    pub fn build(&self) -> Result<Mdp> {
        if self.start >= 7 {
            return Err(Error::setting(
                "start",
                format!("must be a state in 0..7, got {}", self.start),
            ));
        }
        let mut rows = Vec::with_capacity(14);
        for s in 0..7 {
            for a in 0..2 {
                let t = if s < 3 { 2 * s + 1 + a } else { s };
                rows.push(vec![(t, 1.0)]);
            }
        }
        Tabular {
            n: 7,
            a: 2,
            rows,
            rewards: vec![0.0, 0.0, 0.0, 1.0, -1.0, -1.0, 2.0],
            start: self.start,
            features: FeatureMap::one_hot_states(7),
        }
        .build(self.discount, self.horizon)
    }
}

/// Branching(B, L): `1 + B·L` states, `B` actions. A state `s` that is a multiple of `B` and not
/// the last state is on the path: action `a` moves to `s + a + 1`. Every other state is
/// absorbing. So only action `B − 1` stays on the path (to `s + B`); the other actions enter a
/// dead end. Reward 1 in the last state `B·L` (reached from 0 after exactly `L` correct actions),
/// 0 elsewhere; horizon `L + 1` (default 11, so the goal's reward is collected once); start 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Branching {
    /// Branching factor `B` (default 2).
    pub branching: usize,
    /// Path length `L` (default 10).
    pub length: usize,
    /// Horizon (default 11).
    pub horizon: usize,
    /// Discount (default 1).
    pub discount: f64,
}

impl Default for Branching {
    fn default() -> Self {
        Branching {
            branching: 2,
            length: 10,
            horizon: 11,
            discount: 1.0,
        }
    }
}

impl Branching {
    /// B = 2, L = 10, horizon 11.
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets `B` and `L`, and the horizon to `L + 1`.
    pub fn shape(mut self, branching: usize, length: usize) -> Self {
        self.branching = branching;
        self.length = length;
        self.horizon = length + 1;
        self
    }
    /// Builds the model; errors name `branching` or `length`.
    pub fn build(&self) -> Result<Mdp> {
        let (b, l) = (self.branching, self.length);
        if b == 0 {
            return Err(Error::setting("branching", "must be at least 1"));
        }
        if l == 0 {
            return Err(Error::setting("length", "must be at least 1"));
        }
        let n = b
            .checked_mul(l)
            .and_then(|x| x.checked_add(1))
            .filter(|&x| x <= u32::MAX as usize)
            .ok_or_else(|| Error::setting("length", "1 + B·L exceeds the u32 state range"))?;
        let mut rows = Vec::with_capacity(n * b);
        for s in 0..n {
            let on_path = s % b == 0 && s != n - 1;
            for a in 0..b {
                rows.push(vec![(if on_path { s + a + 1 } else { s }, 1.0)]);
            }
        }
        let mut r = vec![0.0; n];
        r[n - 1] = 1.0;
        Tabular {
            n,
            a: b,
            rows,
            rewards: r,
            start: 0,
            features: FeatureMap::one_hot_states(n),
        }
        .build(self.discount, self.horizon)
    }
}

/// Features of [`CliffWorld`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CliffFeatures {
    /// One-hot states.
    #[default]
    OneHot,
    /// `(x / (W − 1), y / (H − 1))`, seals' `use_xy_obs`.
    Xy,
}

/// CliffWorld (W × H), seals' layout. Cells `(x, y)`, `s = y·W + x`; row `y = 0` holds the start
/// S = `(0, 0)` (state 0, the initial state), the goal G = `(W − 1, 0)` and the cliff
/// `(1..W−1, 0)` between them; rows `y ≥ 1` are open ground.
///
/// ```text
///   y=0  S C C C C C G      R(S) = −1, R(C) = −10, R(G) = +10, all other cells −1
///   y=1  . . . . . . .      wind pushes towards y = 0 ("one row up" in this picture)
///   y=2  . . . . . . .
///   y=3  . . . . . . .
/// ```
///
/// Four diagonal actions `(dx, dy)`: action 0 = (−1, −1), 1 = (+1, −1), 2 = (−1, +1),
/// 3 = (+1, +1). With probability `1 − f` the agent reaches `(x + dx, y + dy)`, with
/// probability `f` (default 0.3) the wind pushes it one extra row up, to `(x + dx, y + dy − 1)`;
/// each coordinate is clamped to the grid separately, and equal targets sum their mass. No state
/// is absorbing (the agent may walk through the cliff and the goal; rewards keep accruing).
/// Defaults `W = 7`, `H = 4`, horizon 9 (the setting of seals' and imitation's tests), γ = 1.
///
/// Hand-derived example: from `(3, 2)` action 3 goes to `(4, 3)` w.p. 0.7 and `(4, 2)` w.p.
/// 0.3; from `(3, 1)` action 1 goes to `(4, 0)` (a cliff cell) w.p. 0.7 and, the wind target
/// `(4, −1)` being clamped to `(4, 0)`, w.p. 0.3 as well: 1 in total.
#[derive(Debug, Clone, PartialEq)]
pub struct CliffWorld {
    /// Width `W` (default 7, at least 3).
    pub width: usize,
    /// Height `H` (default 4, at least 2).
    pub height: usize,
    /// Horizon (default 9).
    pub horizon: usize,
    /// Wind probability `f` (default 0.3).
    pub fail: f64,
    /// Reward of ordinary cells and the start (default −1).
    pub step_reward: f64,
    /// Reward of the goal (default +10).
    pub goal_reward: f64,
    /// Reward of cliff cells (default −10).
    pub cliff_reward: f64,
    /// Discount (default 1).
    pub discount: f64,
    /// Features (default one-hot).
    pub features: CliffFeatures,
}

impl Default for CliffWorld {
    fn default() -> Self {
        CliffWorld {
            width: 7,
            height: 4,
            horizon: 9,
            fail: 0.3,
            step_reward: -1.0,
            goal_reward: 10.0,
            cliff_reward: -10.0,
            discount: 1.0,
            features: CliffFeatures::OneHot,
        }
    }
}

impl CliffWorld {
    /// W = 7, H = 4, horizon 9, f = 0.3.
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets `W × H`.
    pub fn size(mut self, width: usize, height: usize) -> Self {
        self.width = width;
        self.height = height;
        self
    }
    /// Sets the horizon.
    pub fn horizon(mut self, t: usize) -> Self {
        self.horizon = t;
        self
    }
    /// Sets the wind probability.
    pub fn fail(mut self, f: f64) -> Self {
        self.fail = f;
        self
    }
    /// Chooses the features.
    pub fn features(mut self, f: CliffFeatures) -> Self {
        self.features = f;
        self
    }

    /// Builds the model; errors name `width`, `height`, `fail`, a reward, `discount` or
    /// `horizon`.
    pub fn build(&self) -> Result<Mdp> {
        if self.width < 3 {
            return Err(Error::setting(
                "width",
                format!("must be at least 3, got {}", self.width),
            ));
        }
        if self.height < 2 {
            return Err(Error::setting(
                "height",
                format!("must be at least 2, got {}", self.height),
            ));
        }
        check_probability("fail", self.fail)?;
        for (name, v) in [
            ("step_reward", self.step_reward),
            ("goal_reward", self.goal_reward),
            ("cliff_reward", self.cliff_reward),
        ] {
            if !v.is_finite() {
                return Err(Error::setting(name, format!("must be finite, got {v}")));
            }
        }
        let grid = Grid::new(self.width, self.height)?;
        let n = grid.n_cells();
        let (w, h) = (self.width, self.height);
        let moves: [(isize, isize); 4] = [(-1, -1), (1, -1), (-1, 1), (1, 1)];
        let mut rows = Vec::with_capacity(n * 4);
        let mut rewards = Vec::with_capacity(n);
        for s in 0..n {
            let (x, y) = grid.coords(s);
            rewards.push(if y > 0 || x == 0 {
                self.step_reward
            } else if x == w - 1 {
                self.goal_reward
            } else {
                self.cliff_reward
            });
            for &(dx, dy) in &moves {
                let ok = grid.offset_clamped(s, dx, dy);
                let wind = grid.offset_clamped(s, dx, dy - 1);
                let mut row = vec![(ok, 1.0 - self.fail)];
                if wind == ok {
                    row[0].1 += self.fail;
                } else {
                    row.push((wind, self.fail));
                }
                rows.push(row);
            }
        }
        let features = match self.features {
            CliffFeatures::OneHot => FeatureMap::one_hot_states(n),
            CliffFeatures::Xy => {
                let mut data = Vec::with_capacity(2 * n);
                for s in 0..n {
                    let (x, y) = grid.coords(s);
                    data.push(x as f64 / (w - 1) as f64);
                    data.push(y as f64 / (h - 1) as f64);
                }
                FeatureMap::states(n, 2, data)?
            }
        };
        Tabular {
            n,
            a: 4,
            rows,
            rewards,
            start: 0,
            features,
        }
        .build(self.discount, self.horizon)
    }
}
