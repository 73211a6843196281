//! Target-driven navigation with many targets and perceptual features: the task set of the THOR
//! navigation report in tabular form (docs/environments.md §5).
//!
//! **Model.** One maze ([`Maze`]) and targets `g_1..g_K` (cells). A state is `(k, c, h)`:
//! target index `k`, cell `c`, heading `h`, numbered `s = k·4n² + 4c + h`; the target is drawn
//! at the start and never changes, and each block `k` is the single-target task of
//! [`Navigation::task`] for goal `g_k` (same actions, deterministic moves, cost 1 per step off
//! the target, the target absorbing). Start: uniform over the targets and, within a target, over
//! its non-goal states (random start cell and heading). Horizon `T` (default 1000) and `γ = 1`,
//! so `J(π)` is the average episode length from random starts to random targets of the set, cut
//! at `T` and counted as `T` — the report's measure.
//!
//! **Perceptual features** (the model's state feature map, `d = 8`, what a learner that
//! generalises across targets sees; a tabular learner ignores them): in the agent's own frame,
//! with `(u_x, u_y)` the heading's unit vector and `(δ_x, δ_y)` the displacement from the cell to
//! the target,
//! - feature 1: `1` (a constant);
//! - features 2–5: whether the wall ahead, to the left, behind and to the right is open (1) or
//!   closed (0) (directions `h`, `h + 1`, `h + 2`, `h + 3`);
//! - features 6–7: the target's direction relative to the heading,
//!   `(cos θ, sin θ) = (δ·u, δ·u^⊥)/‖δ‖` with `u^⊥ = (−u_y, u_x)` (to the left), `(0, 0)` at the
//!   target;
//! - feature 8: the distance `‖δ‖₂/(√2·(n − 1))` (1 across the maze's diagonal).
//!
//! The features depend on the walls around the agent and the target's relative position only,
//! so two states of different targets with the same surroundings and relative target position
//! look alike: a policy over them can be asked about targets it was never trained on.
//!
//! **Success** ([`TargetTask::success_probability`]): the exact probability that an episode
//! reaches its target in fewer than `L` steps, by forward dynamic programming over the
//! deterministic moves of the policy's per-state action distributions.
//!
//! ```
//! use apprentice::envs::navigation_targets::TargetNavigation;
//! let task = TargetNavigation::new(6).with_targets(vec![0, 35]).with_seed(2).build()?;
//! assert_eq!(task.mdp.n_states(), 2 * 4 * 36);
//! // The shortest-path expert reaches every target from every start within the horizon.
//! let p = task.success_probability(&task.expert_policy()?, 1000)?;
//! assert!((p - 1.0).abs() < 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::navigation::{Maze, Navigation, DIRECTIONS};
use crate::error::{Error, Result};
use crate::mdp::{FeatureMap, Mdp, Policy, Rewards};

/// Number of perceptual features.
pub const N_FEATURES: usize = 8;

/// Settings of a target-navigation task set: the maze side `n`, the targets (explicit, or
/// `n_targets` distinct cells drawn by the seed), the horizon, the maze's extra openings and the
/// seed (maze first, then targets, from one ChaCha8 stream).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct TargetNavigation {
    /// Maze side `n ≥ 2`.
    pub size: usize,
    /// Probability of opening each remaining interior wall after the DFS (default 0).
    pub extra_openings: f64,
    /// Explicit target cells (default: `n_targets` drawn cells).
    pub targets: Option<Vec<usize>>,
    /// Number of drawn targets (default 20; at most `n²`).
    pub n_targets: usize,
    /// Horizon (default 1000).
    pub horizon: usize,
    /// Seed (default 0).
    pub seed: u64,
}

impl TargetNavigation {
    /// A task set on an `n × n` maze with the defaults.
    pub fn new(size: usize) -> TargetNavigation {
        TargetNavigation {
            size,
            extra_openings: 0.0,
            targets: None,
            n_targets: 20,
            horizon: 1000,
            seed: 0,
        }
    }

    /// The seed's four scenes, with about the location counts of the THOR report's Table 1
    /// (180, 408, 676, 468) as square mazes: 13² = 169, 20² = 400, 26² = 676, 22² = 484 cells
    /// (`scene` in 1..=4).
    pub fn scene(scene: usize) -> Result<TargetNavigation> {
        let size = match scene {
            1 => 13,
            2 => 20,
            3 => 26,
            4 => 22,
            _ => {
                return Err(Error::setting(
                    "scene",
                    format!("must be 1, 2, 3 or 4, got {scene}"),
                ))
            }
        };
        Ok(TargetNavigation::new(size).with_seed(scene as u64))
    }

    /// Sets explicit target cells.
    pub fn with_targets(mut self, targets: Vec<usize>) -> Self {
        self.targets = Some(targets);
        self
    }
    /// Sets the number of drawn targets.
    pub fn with_n_targets(mut self, k: usize) -> Self {
        self.n_targets = k;
        self
    }
    /// Sets the horizon.
    pub fn with_horizon(mut self, t: usize) -> Self {
        self.horizon = t;
        self
    }
    /// Sets the extra-opening probability.
    pub fn with_extra_openings(mut self, q: f64) -> Self {
        self.extra_openings = q;
        self
    }
    /// Sets the seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    fn single(&self) -> Navigation {
        Navigation::new()
            .size(self.size)
            .extra_openings(self.extra_openings)
            .horizon(self.horizon)
            .seed(self.seed)
    }

    /// Checks the settings; errors name `size`, `extra_openings`, `horizon`, `targets` or
    /// `n_targets`.
    pub fn check(&self) -> Result<()> {
        self.single().check()?;
        let cells = self.size * self.size;
        match &self.targets {
            Some(t) => {
                if t.is_empty() {
                    return Err(Error::setting("targets", "need at least one target"));
                }
                if let Some(&c) = t.iter().find(|&&c| c >= cells) {
                    return Err(Error::setting(
                        "targets",
                        format!("cell {c} is not in 0..{cells}"),
                    ));
                }
                let mut sorted = t.clone();
                sorted.sort_unstable();
                if sorted.windows(2).any(|w| w[0] == w[1]) {
                    return Err(Error::setting("targets", "a target is listed twice"));
                }
            }
            None => {
                if self.n_targets == 0 || self.n_targets > cells {
                    return Err(Error::setting(
                        "n_targets",
                        format!("must be in 1..={cells}, got {}", self.n_targets),
                    ));
                }
            }
        }
        crate::budget::check_budget(
            "the target-navigation model",
            (self.targets.as_ref().map_or(self.n_targets, Vec::len) as u64)
                .saturating_mul(cells as u64)
                .saturating_mul(16 * (16 + 8 * N_FEATURES as u64)),
        )?;
        Ok(())
    }

    /// Generates the maze and the targets, and builds the model.
    pub fn build(&self) -> Result<TargetTask> {
        self.check()?;
        let (maze, _) = self.single().maze()?;
        let targets = match &self.targets {
            Some(t) => t.clone(),
            None => {
                let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0x7A26_E7A2);
                let mut cells: Vec<usize> = (0..maze.n_cells()).collect();
                cells.shuffle(&mut rng);
                cells.truncate(self.n_targets);
                cells
            }
        };
        self.task(maze, targets)
    }

    /// The model for a given maze and targets (one maze, many target sets: e.g. training
    /// targets and new targets on the same scene).
    pub fn task(&self, maze: Maze, targets: Vec<usize>) -> Result<TargetTask> {
        let single = self.single();
        let block = 4 * maze.n_cells();
        let k = targets.len();
        let n = k * block;
        let (mut row_ptr, mut succ, mut rewards) = (vec![0usize], Vec::new(), Vec::new());
        let (mut expert, mut distance) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut initial = vec![0.0; n];
        let mut features = Vec::with_capacity(n * N_FEATURES);
        let scale = std::f64::consts::SQRT_2 * (maze.size() - 1) as f64;
        for (i, &g) in targets.iter().enumerate() {
            let t = single.task(maze.clone(), g)?;
            let off = i * block;
            for s in 0..block {
                for a in 0..4 {
                    succ.push((off + t.next_state(s, a)) as u64);
                    row_ptr.push(succ.len());
                    rewards.push(-t.cost[4 * s + a]);
                }
                expert.push(t.expert[s]);
                distance.push(t.distance[s]);
                if s / 4 != g {
                    initial[off + s] = 1.0 / (k * (block - 4)) as f64;
                }
                let (c, h) = (s / 4, s % 4);
                features.push(1.0);
                for turn in 0..4 {
                    features.push(if maze.is_open(c, (h + turn) % 4) {
                        1.0
                    } else {
                        0.0
                    });
                }
                let ((x, y), (gx, gy)) = (maze.coords(c), maze.coords(g));
                let (dx, dy) = (gx as f64 - x as f64, gy as f64 - y as f64);
                let norm = (dx * dx + dy * dy).sqrt();
                let (ux, uy) = (DIRECTIONS[h].0 as f64, DIRECTIONS[h].1 as f64);
                if norm > 0.0 {
                    features.push((dx * ux + dy * uy) / norm);
                    features.push((-dx * uy + dy * ux) / norm);
                } else {
                    features.extend([0.0, 0.0]);
                }
                features.push(norm / scale);
            }
        }
        let prob = vec![1.0; succ.len()];
        let mdp = Mdp::builder(n, 4)
            .transitions_csr(row_ptr, succ, prob)
            .rewards(Rewards::PerRow(rewards))
            .discount(1.0)
            .horizon(Some(self.horizon))
            .initial(initial)
            .features(FeatureMap::states(n, N_FEATURES, features)?)
            .build()?;
        Ok(TargetTask {
            mdp,
            maze,
            targets,
            expert,
            distance,
        })
    }
}

/// A target-navigation task set (module docs).
#[derive(Debug, Clone)]
pub struct TargetTask {
    /// The model: states `(k, c, h)`, rewards `−C`, horizon `T`, uniform random starts and
    /// targets, the perceptual features as its state feature map.
    pub mdp: Mdp,
    /// The maze.
    pub maze: Maze,
    /// The target cells, in block order.
    pub targets: Vec<usize>,
    /// The shortest-path expert, one action per state.
    pub expert: Vec<u32>,
    /// Shortest number of actions from each state to its target.
    pub distance: Vec<usize>,
}

impl TargetTask {
    /// State `(k, c, h)`.
    pub fn state(&self, target: usize, cell: usize, heading: usize) -> usize {
        target * 4 * self.maze.n_cells() + 4 * cell + heading
    }
    /// The expert as a validated deterministic [`Policy`].
    pub fn expert_policy(&self) -> Result<Policy> {
        Ok(Policy::deterministic(&self.mdp, self.expert.clone())?)
    }
    /// The perceptual features of state `s` (module docs).
    pub fn features_of(&self, s: usize) -> &[f64] {
        self.mdp.features().expect("built with features").row(s)
    }
    /// `P(the episode reaches its target in fewer than `within` steps)` under `policy` from the
    /// model's start distribution, exactly (forward dynamic programming over `within − 1` steps:
    /// the target is absorbing, so this is the start mass at the target after them).
    pub fn success_probability(&self, policy: &Policy, within: usize) -> Result<f64> {
        policy.check(&self.mdp)?;
        let n = self.mdp.n_states();
        let block = 4 * self.maze.n_cells();
        let at_goal = |s: usize| (s % block) / 4 == self.targets[s / block];
        let probs = policy.row_probs(&self.mdp);
        let mut d = self.mdp.initial().to_vec();
        let mut next = vec![0.0; n];
        for _ in 0..within.saturating_sub(1) {
            next.iter_mut().for_each(|x| *x = 0.0);
            for (s, &ds) in d.iter().enumerate() {
                if ds == 0.0 {
                    continue;
                }
                for r in self.mdp.rows_of(s) {
                    let p = probs[r] * ds;
                    if p != 0.0 {
                        let (succ, _) = self.mdp.successors(r);
                        next[succ[0] as usize] += p;
                    }
                }
            }
            std::mem::swap(&mut d, &mut next);
        }
        Ok((0..n).filter(|&s| at_goal(s)).map(|s| d[s]).sum())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::finite_horizon::evaluate_stationary_finite_horizon;

    /// By hand on the open 2 × 2 room with the target at cell 3 = (1, 1): at cell 0 = (0, 0)
    /// heading +x, the walls ahead (+x) and to the left (+y) are open, behind and to the right
    /// are the border; `δ = (1, 1)`, so the target is at 45° to the left: `(cos, sin) =
    /// (1/√2, 1/√2)`, and `‖δ‖/(√2·(n − 1)) = 1`. Heading +y turns the same target to the right
    /// (`sin = −1/√2`). At the target the direction is `(0, 0)` and the distance 0.
    #[test]
    fn perceptual_features_by_hand() {
        let settings = TargetNavigation::new(2).with_horizon(10);
        let task = settings.task(Maze::open_plan(2).unwrap(), vec![3]).unwrap();
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let f = task.features_of(task.state(0, 0, 0));
        let expected = [1.0, 1.0, 1.0, 0.0, 0.0, r, r, 1.0];
        for (i, (a, b)) in f.iter().zip(expected).enumerate() {
            assert!((a - b).abs() < 1e-15, "feature {i}: {a} vs {b}");
        }
        let f = task.features_of(task.state(0, 0, 1));
        assert_eq!(&f[1..5], &[1.0, 0.0, 0.0, 1.0]); // +y open, −x closed, −y closed, +x open
        assert!((f[5] - r).abs() < 1e-15 && (f[6] + r).abs() < 1e-15);
        let f = task.features_of(task.state(0, 3, 2));
        assert_eq!(&f[5..8], &[0.0, 0.0, 0.0]);
    }

    /// The success probability by forward DP equals the fraction of starts whose BFS distance
    /// to their target is below `L` (the expert follows a shortest path; the two computations
    /// share nothing but the model), for every `L` up to past the largest distance; and the
    /// expert's exact return `ρᵀV` (`V` by backward induction, rewards `−C`) is minus the mean distance.
    #[test]
    fn expert_success_and_length_match_the_distances() {
        let task = TargetNavigation::new(5)
            .with_n_targets(3)
            .with_seed(7)
            .with_horizon(200)
            .build()
            .unwrap();
        let expert = task.expert_policy().unwrap();
        let starts: Vec<usize> = (0..task.mdp.n_states())
            .filter(|&s| task.mdp.initial()[s] > 0.0)
            .collect();
        let max = starts.iter().map(|&s| task.distance[s]).max().unwrap();
        for l in 1..=max + 1 {
            let frac = starts.iter().filter(|&&s| task.distance[s] < l).count() as f64
                / starts.len() as f64;
            let p = task.success_probability(&expert, l).unwrap();
            assert!((p - frac).abs() < 1e-12, "L = {l}: {p} vs {frac}");
        }
        let v = evaluate_stationary_finite_horizon(&task.mdp, &expert, None).unwrap();
        let j: f64 = v.values[0]
            .iter()
            .zip(task.mdp.initial())
            .map(|(a, b)| a * b)
            .sum();
        let mean =
            starts.iter().map(|&s| task.distance[s] as f64).sum::<f64>() / starts.len() as f64;
        assert!((j + mean).abs() < 1e-9, "J = {j}, mean distance {mean}");
    }

    /// Bad settings name their field.
    #[test]
    fn bad_settings_are_refused() {
        let e = TargetNavigation::new(4)
            .with_targets(vec![1, 1])
            .check()
            .unwrap_err();
        assert!(e.to_string().contains("targets"), "{e}");
        let e = TargetNavigation::new(4)
            .with_targets(vec![16])
            .check()
            .unwrap_err();
        assert!(e.to_string().contains("targets"), "{e}");
        let e = TargetNavigation::new(4)
            .with_n_targets(17)
            .check()
            .unwrap_err();
        assert!(e.to_string().contains("n_targets"), "{e}");
        assert!(TargetNavigation::scene(5).is_err());
        assert_eq!(TargetNavigation::scene(3).unwrap().size, 26);
    }
}
