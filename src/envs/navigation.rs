//! Target-driven navigation in a maze: a tabular analogue of the THOR navigation report
//! (docs/environments.md §5).
//!
//! **Maze** ([`Maze`]): `n × n` cells (cell `c = y·n + x`) with walls between neighbours and
//! around the border. Generation ([`Maze::generate`], seeded `ChaCha8Rng`): a randomized
//! depth-first search (recursive backtracker, run with an explicit stack) from a uniformly drawn
//! start cell: at the cell on top of the stack, list its unvisited neighbours in direction order
//! (+x, +y, −x, −y), pick one with `rng.random_range(0..count)`, open the wall and push it; pop
//! when there is none. The result is a spanning tree: every cell reachable, exactly `n² − 1`
//! open walls. Then, optionally, extra openings make loops: for every cell in index order and
//! for its +x then +y wall (if that wall is interior and still closed) draw `u ~ U(0, 1)` and
//! open the wall if `u < extra_openings` (default 0: a perfect maze).
//!
//! **Task** ([`NavigationTask`]): states `s = 4·c + h`, heading `h` ∈ {0: +x, 1: +y, 2: −x,
//! 3: −y}. Actions: [`FORWARD`] (move one cell along `h`), [`BACKWARD`] (move one cell against
//! `h`, heading kept), [`TURN_LEFT`] (`h → h + 1 mod 4`, counter-clockwise with `y` upwards),
//! [`TURN_RIGHT`] (`h → h + 3 mod 4`). A move into a wall leaves the state unchanged.
//! Deterministic. The goal cell is absorbing in all four headings (every action stays).
//!
//! **Cost/reward convention.** Cost `C(s, a) = 1` in every state whose cell is not the goal,
//! `C = 0` at the goal (the IL code minimises `C ∈ [0, 1]`); the model's rewards are `−C`
//! (rewards are maximised). Horizon `T = 1000` and `γ = 1` by default, so
//! `J(π) = E[Σ_t C] = E[min(steps to the goal, 1000)]`: the report's "average trajectory
//! length, cut at 1000 steps and counted as 1000". The initial distribution is uniform over the
//! non-goal states (random starts, random headings). The maze needs `n ≥ 2`.
//!
//! **Expert.** [`NavigationTask::distance`] is the shortest number of actions from each state to
//! any goal state (a BFS backwards from the goal states over the deterministic transitions);
//! [`NavigationTask::expert`] takes in every non-goal state the lowest-index action whose
//! successor is one step closer (action 0 at the goal). Following it from `s` reaches the goal
//! in exactly `distance[s]` steps.
//!
//! ```
//! use apprentice::envs::navigation::{Navigation, FORWARD};
//! let task = Navigation::new().size(6).seed(4).build()?;
//! assert_eq!(task.mdp.n_states(), 6 * 6 * 4);
//! assert_eq!(task.maze.passages(), 35); // a spanning tree of 36 cells
//! let s = task.state(task.goal, 0);
//! assert_eq!(task.distance[s], 0);
//! assert_eq!(task.next_state(s, FORWARD), s); // the goal is absorbing
//! # Ok::<(), apprentice::Error>(())
//! ```

use std::collections::VecDeque;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::gridworld::{check_discount, check_probability};
use crate::error::{Error, Result};
use crate::mdp::{FeatureMap, Mdp, Policy, Rewards};
use crate::measure::NearestLabelled;

/// Move one cell along the heading.
pub const FORWARD: usize = 0;
/// Move one cell against the heading (heading kept).
pub const BACKWARD: usize = 1;
/// Turn counter-clockwise: `h → h + 1 mod 4`.
pub const TURN_LEFT: usize = 2;
/// Turn clockwise: `h → h + 3 mod 4`.
pub const TURN_RIGHT: usize = 3;

/// `(dx, dy)` of direction / heading `d` ∈ {0: +x, 1: +y, 2: −x, 3: −y}.
pub const DIRECTIONS: [(isize, isize); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// An `n × n` maze: which of each cell's four walls are open.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Maze {
    size: usize,
    /// Bit `d` of `open[c]` is set when the wall of cell `c` in direction `d` is open.
    open: Vec<u8>,
}

impl Maze {
    /// A maze with every wall closed; `n ≥ 1` (the error names `size`).
    pub fn closed(n: usize) -> Result<Maze> {
        if n == 0 {
            return Err(Error::setting("size", "must be at least 1"));
        }
        let cells = n
            .checked_mul(n)
            .and_then(|c| c.checked_mul(4))
            .filter(|&s| s <= u32::MAX as usize)
            .ok_or_else(|| Error::setting("size", "4·n² states exceed the u32 range"))?
            / 4;
        Ok(Maze {
            size: n,
            open: vec![0; cells],
        })
    }

    /// A maze with every interior wall open (an empty room).
    pub fn open_plan(n: usize) -> Result<Maze> {
        let mut m = Maze::closed(n)?;
        for c in 0..m.n_cells() {
            for d in 0..4 {
                if m.neighbour(c, d).is_some() {
                    m.open[c] |= 1 << d;
                }
            }
        }
        Ok(m)
    }

    /// The seeded randomized-DFS maze with optional extra openings (module docs).
    /// `extra_openings` must be in `[0, 1]`.
    pub fn generate(n: usize, extra_openings: f64, rng: &mut impl Rng) -> Result<Maze> {
        check_probability("extra_openings", extra_openings)?;
        let mut m = Maze::closed(n)?;
        let cells = m.n_cells();
        let mut visited = vec![false; cells];
        let start = rng.random_range(0..cells);
        visited[start] = true;
        let mut stack = vec![start];
        let mut choices: Vec<(usize, usize)> = Vec::with_capacity(4);
        while let Some(&c) = stack.last() {
            choices.clear();
            for d in 0..4 {
                if let Some(t) = m.neighbour(c, d) {
                    if !visited[t] {
                        choices.push((d, t));
                    }
                }
            }
            if choices.is_empty() {
                stack.pop();
                continue;
            }
            let (d, t) = choices[rng.random_range(0..choices.len())];
            m.set_open(c, d);
            visited[t] = true;
            stack.push(t);
        }
        for c in 0..cells {
            for d in [0usize, 1] {
                if m.neighbour(c, d).is_some()
                    && !m.is_open(c, d)
                    && rng.random::<f64>() < extra_openings
                {
                    m.set_open(c, d);
                }
            }
        }
        Ok(m)
    }

    /// Side `n`.
    pub fn size(&self) -> usize {
        self.size
    }
    /// Number of cells `n²`.
    pub fn n_cells(&self) -> usize {
        self.size * self.size
    }
    /// Cell `(x, y)` as an index.
    pub fn cell(&self, x: usize, y: usize) -> usize {
        y * self.size + x
    }
    /// `(x, y)` of a cell.
    pub fn coords(&self, c: usize) -> (usize, usize) {
        (c % self.size, c / self.size)
    }
    /// The neighbouring cell in direction `d`, if it is on the grid (walls ignored).
    pub fn neighbour(&self, c: usize, d: usize) -> Option<usize> {
        let (x, y) = self.coords(c);
        let (dx, dy) = DIRECTIONS[d % 4];
        let (tx, ty) = (x as isize + dx, y as isize + dy);
        let n = self.size as isize;
        (tx >= 0 && ty >= 0 && tx < n && ty < n).then(|| self.cell(tx as usize, ty as usize))
    }
    /// Whether the wall of cell `c` in direction `d` is open.
    pub fn is_open(&self, c: usize, d: usize) -> bool {
        self.open[c] & (1 << (d % 4)) != 0
    }
    /// Opens the wall between cell `c` and its neighbour in direction `d`; an error names
    /// `wall` if that is the border or `c` is not a cell.
    pub fn open_wall(&mut self, c: usize, d: usize) -> Result<()> {
        if c >= self.n_cells() || d >= 4 || self.neighbour(c, d).is_none() {
            return Err(Error::setting(
                "wall",
                format!("cell {c}, direction {d} is not an interior wall"),
            ));
        }
        self.set_open(c, d);
        Ok(())
    }
    fn set_open(&mut self, c: usize, d: usize) {
        let t = self.neighbour(c, d).expect("interior wall");
        self.open[c] |= 1 << d;
        self.open[t] |= 1 << ((d + 2) % 4);
    }
    /// The cell reached by moving from `c` in direction `d`: the neighbour if the wall is open,
    /// else `c`.
    pub fn move_from(&self, c: usize, d: usize) -> usize {
        if self.is_open(c, d) {
            self.neighbour(c, d).unwrap_or(c)
        } else {
            c
        }
    }
    /// Number of open interior walls (each counted once).
    pub fn passages(&self) -> usize {
        (0..self.n_cells())
            .map(|c| (0..4).filter(|&d| self.is_open(c, d)).count())
            .sum::<usize>()
            / 2
    }
    /// BFS distances in cells (moves through open walls) from `from`; `None` if unreachable.
    pub fn cell_distances(&self, from: usize) -> Vec<Option<usize>> {
        let mut dist = vec![None; self.n_cells()];
        let mut q = VecDeque::new();
        dist[from] = Some(0);
        q.push_back(from);
        while let Some(c) = q.pop_front() {
            let dc = dist[c].unwrap_or(0);
            for d in 0..4 {
                let t = self.move_from(c, d);
                if dist[t].is_none() {
                    dist[t] = Some(dc + 1);
                    q.push_back(t);
                }
            }
        }
        dist
    }
}

/// Features of a navigation model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NavigationFeatures {
    /// No feature map (tabular imitation learning needs none).
    #[default]
    None,
    /// One-hot cell (`n²` features) followed by one-hot heading (4 features).
    CellHeading,
    /// One-hot states (`4n²` features, dense).
    OneHot,
}

/// Settings of the navigation world. Defaults: `n = 8`, perfect maze (`extra_openings = 0`),
/// goal drawn by the seed, horizon 1000, `γ = 1`, no features, seed 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Navigation {
    /// Maze side `n` (at least 2).
    pub size: usize,
    /// Probability of opening each remaining interior wall after the DFS.
    pub extra_openings: f64,
    /// Goal cell `(x, y)`; `None` draws it uniformly (after the maze, same RNG).
    pub goal: Option<(usize, usize)>,
    /// Horizon (default 1000: the report's episode cut).
    pub horizon: usize,
    /// Discount (default 1).
    pub discount: f64,
    /// Features (default none).
    pub features: NavigationFeatures,
    /// Seed of the maze (and goal) draw.
    pub seed: u64,
}

impl Default for Navigation {
    fn default() -> Self {
        Navigation {
            size: 8,
            extra_openings: 0.0,
            goal: None,
            horizon: 1000,
            discount: 1.0,
            features: NavigationFeatures::None,
            seed: 0,
        }
    }
}

/// A navigation task: the maze, the goal, the model and the shortest-path expert.
#[derive(Debug, Clone)]
pub struct NavigationTask {
    /// The model: rewards `−C`, horizon, uniform start over non-goal states.
    pub mdp: Mdp,
    /// The maze.
    pub maze: Maze,
    /// The goal cell.
    pub goal: usize,
    /// Cost `C(s, a)` per row (1 off the goal, 0 at the goal).
    pub cost: Vec<f64>,
    /// Shortest number of actions from each state to the goal.
    pub distance: Vec<usize>,
    /// The BFS expert: one action per state (lowest index among the shortest-path actions).
    pub expert: Vec<u32>,
}

impl Navigation {
    /// The defaults (see [`Navigation`]).
    pub fn new() -> Self {
        Self::default()
    }
    /// Sets the maze side.
    pub fn size(mut self, n: usize) -> Self {
        self.size = n;
        self
    }
    /// Sets the extra-opening probability.
    pub fn extra_openings(mut self, q: f64) -> Self {
        self.extra_openings = q;
        self
    }
    /// Sets the goal cell.
    pub fn goal(mut self, x: usize, y: usize) -> Self {
        self.goal = Some((x, y));
        self
    }
    /// Sets the horizon.
    pub fn horizon(mut self, t: usize) -> Self {
        self.horizon = t;
        self
    }
    /// Sets the discount.
    pub fn discount(mut self, g: f64) -> Self {
        self.discount = g;
        self
    }
    /// Chooses the features.
    pub fn features(mut self, f: NavigationFeatures) -> Self {
        self.features = f;
        self
    }
    /// Sets the seed.
    pub fn seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }

    /// Checks the parameters; errors name `size`, `extra_openings`, `goal`, `horizon` or
    /// `discount`.
    pub fn check(&self) -> Result<()> {
        if self.size < 2 {
            return Err(Error::setting(
                "size",
                format!("must be at least 2, got {}", self.size),
            ));
        }
        Maze::closed(self.size)?;
        check_probability("extra_openings", self.extra_openings)?;
        if let Some((x, y)) = self.goal {
            if x >= self.size || y >= self.size {
                return Err(Error::setting(
                    "goal",
                    format!("({x}, {y}) is not a cell of the {0} × {0} maze", self.size),
                ));
            }
        }
        check_discount(self.discount, Some(self.horizon))
    }

    /// Generates the maze and the goal cell from the seed.
    pub fn maze(&self) -> Result<(Maze, usize)> {
        self.check()?;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let maze = Maze::generate(self.size, self.extra_openings, &mut rng)?;
        let goal = match self.goal {
            Some((x, y)) => maze.cell(x, y),
            None => rng.random_range(0..maze.n_cells()),
        };
        Ok((maze, goal))
    }

    /// Generates the maze and goal, and builds the task.
    pub fn build(&self) -> Result<NavigationTask> {
        let (maze, goal) = self.maze()?;
        self.task(maze, goal)
    }

    /// Builds the task for a given maze and goal cell with these settings' horizon, discount
    /// and features (one maze, many tasks). Errors name `size` (a maze smaller than 2 × 2),
    /// `goal` (not a cell) or `maze` (a cell that cannot reach the goal).
    pub fn task(&self, maze: Maze, goal: usize) -> Result<NavigationTask> {
        check_discount(self.discount, Some(self.horizon))?;
        if maze.size() < 2 {
            return Err(Error::setting("size", "the maze must be at least 2 × 2"));
        }
        let cells = maze.n_cells();
        if goal >= cells {
            return Err(Error::setting(
                "goal",
                format!("cell {goal} is not in 0..{cells}"),
            ));
        }
        let n = 4 * cells;
        let next = |s: usize, a: usize| -> usize { transition(&maze, goal, s, a) };
        // BFS backwards from the goal states.
        let mut pred_count = vec![0usize; n + 1];
        for s in 0..n {
            if s / 4 == goal {
                continue;
            }
            for a in 0..4 {
                let t = next(s, a);
                if t != s {
                    pred_count[t + 1] += 1;
                }
            }
        }
        for i in 0..n {
            pred_count[i + 1] += pred_count[i];
        }
        let mut fill = pred_count.clone();
        let mut preds = vec![0usize; pred_count[n]];
        for s in 0..n {
            if s / 4 == goal {
                continue;
            }
            for a in 0..4 {
                let t = next(s, a);
                if t != s {
                    preds[fill[t]] = s;
                    fill[t] += 1;
                }
            }
        }
        let mut dist = vec![usize::MAX; n];
        let mut queue = VecDeque::new();
        for h in 0..4 {
            dist[4 * goal + h] = 0;
            queue.push_back(4 * goal + h);
        }
        while let Some(t) = queue.pop_front() {
            for &s in &preds[pred_count[t]..pred_count[t + 1]] {
                if dist[s] == usize::MAX {
                    dist[s] = dist[t] + 1;
                    queue.push_back(s);
                }
            }
        }
        if let Some(s) = dist.iter().position(|&d| d == usize::MAX) {
            let (x, y) = maze.coords(s / 4);
            return Err(Error::setting(
                "maze",
                format!("cell ({x}, {y}) cannot reach the goal"),
            ));
        }
        let expert: Vec<u32> = (0..n)
            .map(|s| {
                if s / 4 == goal {
                    return 0;
                }
                (0..4)
                    .find(|&a| dist[next(s, a)] + 1 == dist[s])
                    .expect("BFS distances have a decreasing action") as u32
            })
            .collect();
        let mut row_ptr = Vec::with_capacity(4 * n + 1);
        let mut succ = Vec::with_capacity(4 * n);
        row_ptr.push(0usize);
        let mut cost = Vec::with_capacity(4 * n);
        for s in 0..n {
            let c = if s / 4 == goal { 0.0 } else { 1.0 };
            for a in 0..4 {
                succ.push(next(s, a) as u64);
                row_ptr.push(succ.len());
                cost.push(c);
            }
        }
        let prob = vec![1.0; succ.len()];
        let mut initial = vec![1.0 / (n - 4) as f64; n];
        for h in 0..4 {
            initial[4 * goal + h] = 0.0;
        }
        let rewards: Vec<f64> = cost.iter().map(|c| -c).collect();
        let mut b = Mdp::builder(n, 4)
            .transitions_csr(row_ptr, succ, prob)
            .rewards(Rewards::PerRow(rewards))
            .discount(self.discount)
            .horizon(Some(self.horizon))
            .initial(initial);
        match self.features {
            NavigationFeatures::None => {}
            NavigationFeatures::OneHot => b = b.features(FeatureMap::one_hot_states(n)),
            NavigationFeatures::CellHeading => {
                let k = cells + 4;
                let mut data = vec![0.0; n * k];
                for s in 0..n {
                    data[s * k + s / 4] = 1.0;
                    data[s * k + cells + s % 4] = 1.0;
                }
                b = b.features(FeatureMap::states(n, k, data)?);
            }
        }
        Ok(NavigationTask {
            mdp: b.build()?,
            maze,
            goal,
            cost,
            distance: dist,
            expert,
        })
    }
}

fn transition(maze: &Maze, goal: usize, s: usize, a: usize) -> usize {
    let (c, h) = (s / 4, s % 4);
    if c == goal {
        return s;
    }
    match a {
        FORWARD => 4 * maze.move_from(c, h) + h,
        BACKWARD => 4 * maze.move_from(c, (h + 2) % 4) + h,
        TURN_LEFT => 4 * c + (h + 1) % 4,
        _ => 4 * c + (h + 3) % 4,
    }
}

impl NavigationTask {
    /// State of cell `c` with heading `h`: `4·c + h`.
    pub fn state(&self, c: usize, h: usize) -> usize {
        4 * c + h
    }
    /// Cell of a state.
    pub fn cell_of(&self, s: usize) -> usize {
        s / 4
    }
    /// Heading of a state.
    pub fn heading_of(&self, s: usize) -> usize {
        s % 4
    }
    /// The (deterministic) successor of `s` under action `a`.
    pub fn next_state(&self, s: usize, a: usize) -> usize {
        transition(&self.maze, self.goal, s, a)
    }
    /// The expert as a validated deterministic [`Policy`].
    pub fn expert_policy(&self) -> Result<Policy> {
        Ok(Policy::deterministic(&self.mdp, self.expert.clone())?)
    }

    /// The corridor metric on states for a generalising learner
    /// ([`NearestLabelled`], `docs/navigation.md`): states `(c, h)` and `(c', h)` are joined
    /// when the wall between cells `c` and `c'` is open, so the distance between two states of
    /// the same heading is the maze's cell distance ([`Maze::cell_distances`]) and the distance
    /// between different headings is infinite.
    ///
    /// **Why this metric.** The expert's action at `(c, h)` is a function of `h` and of the
    /// absolute direction `p(c)` in which the shortest path leaves `c` (forward if `p = h`,
    /// backward if `p = h + 2`, a turn otherwise). The actions are relative to the heading, so
    /// a label is only copied within the same heading; and it is copied along open
    /// passages, not across walls: cells joined by a passage lie on one route and share `p`
    /// along straight corridors, while in a depth-first maze a cell's neighbour across a wall is
    /// often on the other leg of a switchback, heading the other way. The metric uses the walls
    /// only (no goal, no expert), so it is the same for every task on the maze. Cost O(n²) to
    /// build; a fit's nearest-neighbour search is one breadth-first search, O(n²).
    ///
    /// ```
    /// use apprentice::envs::navigation::Navigation;
    /// let task = Navigation::new().size(4).seed(1).build()?;
    /// let nn = task.corridor_metric()?;
    /// let mut labelled = vec![false; task.mdp.n_states()];
    /// let s = task.state(0, 2);
    /// labelled[s] = true; // one label, at cell 0 with heading 2
    /// let near = nn.nearest(&labelled)?;
    /// // Every state with heading 2 copies it (the maze is connected); other headings nothing.
    /// for t in 0..task.mdp.n_states() {
    ///     assert_eq!(near[t], (task.heading_of(t) == 2).then_some(s));
    /// }
    /// # Ok::<(), apprentice::Error>(())
    /// ```
    pub fn corridor_metric(&self) -> Result<NearestLabelled> {
        let mut edges = Vec::new();
        for c in 0..self.maze.n_cells() {
            // Each passage once: the +x and +y walls of every cell.
            for d in [0usize, 1] {
                if self.maze.is_open(c, d) {
                    let t = self.maze.move_from(c, d);
                    edges.extend((0..4).map(|h| (self.state(c, h), self.state(t, h))));
                }
            }
        }
        NearestLabelled::graph(self.mdp.n_states(), &edges)
    }

    /// The position metric on states: the Euclidean distance between cell coordinates `(x, y)`,
    /// infinite between different headings (groups = headings). The plain alternative to
    /// [`NavigationTask::corridor_metric`]: it ignores the walls, so it copies labels across
    /// them. Cost O(n²) to build; a fit's search O(n²·|labelled|) in the worst case.
    ///
    /// ```
    /// use apprentice::envs::navigation::Navigation;
    /// let task = Navigation::new().size(4).seed(1).build()?;
    /// let nn = task.position_metric()?;
    /// let mut labelled = vec![false; task.mdp.n_states()];
    /// let (a, b) = (task.state(task.maze.cell(0, 0), 1), task.state(task.maze.cell(3, 3), 1));
    /// labelled[a] = true;
    /// labelled[b] = true;
    /// let near = nn.nearest(&labelled)?;
    /// assert_eq!(near[task.state(task.maze.cell(1, 1), 1)], Some(a)); // √2 against √8
    /// assert_eq!(near[task.state(task.maze.cell(2, 2), 1)], Some(b));
    /// assert_eq!(near[task.state(task.maze.cell(3, 0), 1)], Some(a)); // a tie: lowest index
    /// assert_eq!(near[task.state(task.maze.cell(1, 1), 0)], None); // another heading
    /// # Ok::<(), apprentice::Error>(())
    /// ```
    pub fn position_metric(&self) -> Result<NearestLabelled> {
        let n = self.mdp.n_states();
        let features: Vec<Vec<f64>> = (0..n)
            .map(|s| {
                let (x, y) = self.maze.coords(self.cell_of(s));
                vec![x as f64, y as f64]
            })
            .collect();
        let groups = (0..n).map(|s| self.heading_of(s) as u32).collect();
        NearestLabelled::euclidean(&features, Some(groups))
    }
}
