//! Garnet(S, A, b) random MDPs (Archibald et al. 1995; docs/environments.md §4; docs/theory.md family P3).
//!
//! For every `(s, a)`: `b` distinct next states drawn uniformly (or, in the local variant,
//! uniformly within `±window` of `s`, clamped to the state range); probabilities from splitting
//! `[0, 1]` at `b − 1` sorted uniform points; reward `U(0, 1)`. The CSR arrays are written
//! directly (no triplets), so building Garnet(10⁶, 4, 5) needs little more than its own size.
//!
//! ```
//! use apprentice::envs::Garnet;
//! let mdp = Garnet::new(100, 4, 5).discount(0.9).seed(7).build()?;
//! assert_eq!((mdp.n_states(), mdp.n_rows(), mdp.nnz()), (100, 400, 2000));
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::mdp::{Mdp, Rewards};

/// Where successors are drawn from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Successors {
    /// Uniformly among all states (expander-like: every read of V is a cache miss at scale).
    Random,
    /// Uniformly among the states within `±window` of `s` (clamped at the ends).
    Local {
        /// Half-width of the window.
        window: usize,
    },
}

/// The Garnet generator (a builder: `Garnet::new(states, actions, branching)` then the bare
/// setters `.discount(..)`, `.seed(..)`, ... and `.build()`).
#[derive(Debug, Clone, PartialEq)]
pub struct Garnet {
    /// Number of states.
    pub states: usize,
    /// Actions per state.
    pub actions: usize,
    /// Successors per state-action pair.
    pub branching: usize,
    /// Discount of the built model.
    pub discount: f64,
    /// Where successors are drawn from.
    pub successors: Successors,
    /// Seed of the generator (ChaCha8).
    pub seed: u64,
}

impl Garnet {
    /// Garnet(S, A, b) with γ = 0.9, random successors and seed 0.
    pub fn new(states: usize, actions: usize, branching: usize) -> Self {
        Garnet {
            states,
            actions,
            branching,
            discount: 0.9,
            successors: Successors::Random,
            seed: 0,
        }
    }
    /// Sets γ.
    pub fn discount(mut self, g: f64) -> Self {
        self.discount = g;
        self
    }
    /// Sets the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Draws successors within `±window` of each state.
    pub fn local(mut self, window: usize) -> Self {
        self.successors = Successors::Local { window };
        self
    }

    /// Checks the parameters.
    pub fn check(&self) -> Result<()> {
        if self.states == 0 {
            return Err(Error::setting("states", "must be at least 1"));
        }
        if self.actions == 0 {
            return Err(Error::setting("actions", "must be at least 1"));
        }
        if self.branching == 0 || self.branching > self.states {
            return Err(Error::setting(
                "branching",
                format!(
                    "must be in 1..={} (the number of states), got {}",
                    self.states, self.branching
                ),
            ));
        }
        if let Successors::Local { window } = self.successors {
            if 2 * window + 1 < self.branching {
                return Err(Error::setting(
                    "window",
                    format!(
                        "a window of ±{window} holds fewer than {} states",
                        self.branching
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Generates the model.
    pub fn build(&self) -> Result<Mdp> {
        self.check()?;
        let (n, a, b) = (self.states, self.actions, self.branching);
        let rows = n * a;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut row_ptr = Vec::with_capacity(rows + 1);
        let mut next: Vec<u32> = Vec::with_capacity(rows * b);
        let mut prob: Vec<f64> = Vec::with_capacity(rows * b);
        let mut rewards = Vec::with_capacity(rows);
        let mut cuts = vec![0.0f64; b + 1];
        let mut chosen: Vec<u32> = Vec::with_capacity(b);
        row_ptr.push(0usize);
        for s in 0..n {
            let (lo, hi) = match self.successors {
                Successors::Random => (0, n),
                Successors::Local { window } => {
                    let lo = s.saturating_sub(window);
                    let hi = (s + window + 1).min(n);
                    // Shift a clamped window so it still holds 2·window + 1 states when possible.
                    let width = (2 * window + 1).min(n);
                    if hi - lo < width {
                        if lo == 0 {
                            (0, width)
                        } else {
                            (n - width, n)
                        }
                    } else {
                        (lo, hi)
                    }
                }
            };
            for _ in 0..a {
                chosen.clear();
                while chosen.len() < b {
                    let c = rng.random_range(lo..hi) as u32;
                    if !chosen.contains(&c) {
                        chosen.push(c);
                    }
                }
                chosen.sort_unstable();
                cuts[0] = 0.0;
                cuts[b] = 1.0;
                for x in cuts.iter_mut().take(b).skip(1) {
                    *x = rng.random::<f64>();
                }
                cuts[1..b].sort_by(f64::total_cmp);
                let base = next.len();
                for (j, &c) in chosen.iter().enumerate() {
                    next.push(c);
                    prob.push(cuts[j + 1] - cuts[j]);
                }
                // Make the row sum exactly representable as 1 up to rounding: fix the last entry.
                let partial: f64 = prob[base..base + b - 1].iter().sum();
                prob[base + b - 1] = 1.0 - partial;
                row_ptr.push(next.len());
                rewards.push(rng.random::<f64>());
            }
        }
        let mdp = Mdp::builder(n, a)
            .transitions_csr_u32(row_ptr, next, prob)
            .rewards(Rewards::PerRow(rewards))
            .discount(self.discount)
            .build()?;
        Ok(mdp)
    }
}
