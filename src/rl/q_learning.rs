//! Tabular Q-learning (Watkins & Dayan 1992; docs/theory.md §1.11, `proofs/q_learning.md`), sampled
//! from a known model.
//!
//! **Update** of the visited pair, with `n = n(s,a)` its update count (1 for the first):
//! `Q(s,a) ← Q(s,a) + α_n [r(s,a) + γ max_{a'} Q(s',a') − Q(s,a)]`, `s' ∼ P(·|s,a)`; the reward
//! is the model's expected `r(s,a)`. It converges to `Q*` w.p. 1 when every pair is updated
//! infinitely often, `Σ α_n = ∞` and `Σ α_n² < ∞` (e.g. [`StepSize::Harmonic`],
//! [`StepSize::Polynomial`] with ω ∈ (½, 1], [`StepSize::RescaledLinear`]). Even-Dar & Mansour
//! (2003): `1/n^ω` with ω ∈ (½, 1) has a polynomial rate, while `1/n` can need time exponential
//! in `1/(1−γ)`: on one state with one action (docs/theory.md P6), `e_n/e_1 = Π_{j<n}(1 − (1−γ)/j)
//! ≈ n^{−(1−γ)}/Γ(γ)` with `1/n`, but `e_{n+1}/e_1 = 1/(1 + (1−γ)n)` with the rescaled linear
//! step `1/(1 + (1−γ)n)`.
//!
//! Two drivers:
//! - [`QLearning`]: asynchronous, one trajectory (continuing) or episodes from `ρ` of fixed
//!   length, ε-greedy behaviour (greedy ties → lowest action).
//! - [`SynchronousQLearning`]: every pair updated each round from the previous round's `Q`,
//!   with a sampled next state ([`SyncTarget::Sampled`]) or the exact expectation
//!   ([`SyncTarget::Expected`]). With the expectation and `α = 1` this is Q-value iteration, so
//!   `‖Q_k − Q*‖∞ ≤ γ^k ‖Q_0 − Q*‖∞` (docs/theory.md §1.11 (i)).
//!
//! Randomness comes only from a `ChaCha8Rng` seeded by the settings' `seed`. Non-finite values
//! are an error. Cost: O(A + b) per asynchronous update, O(nnz) per synchronous round.
//!
//! ```
//! use apprentice::mdp::{Mdp, Rewards};
//! use apprentice::rl::{QLearning, Regime, StepSize};
//! // docs/theory.md P6: one state, one action, r = 1, γ = 0.9: Q* = 10.
//! let mdp = Mdp::builder(1, 1).transition(0, 0, 0, 1.0)
//!     .rewards(Rewards::PerRow(vec![1.0])).discount(0.9).build()?;
//! let run = QLearning::default().with_step_size(StepSize::RescaledLinear)
//!     .with_regime(Regime::Continuing { steps: 99 }).run(&mdp)?;
//! // e_{n+1}/e_1 = 1/(1 + (1−γ)n): after 99 updates the error is 10/(1 + 9.9).
//! assert!((10.0 - run.q[0] - 10.0 / 10.9).abs() < 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::mdp::{Mdp, Policy};

/// Step-size schedule `α_n` as a function of the pair's update count `n ≥ 1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepSize {
    /// `α_n = c`, `c ∈ (0, 1]` (does not converge w.p. 1 unless the model is deterministic).
    Constant(f64),
    /// `α_n = 1/n`.
    Harmonic,
    /// `α_n = 1/n^ω`, `ω ∈ (0, 1]` (convergent for ω ∈ (½, 1]).
    Polynomial {
        /// The exponent ω.
        omega: f64,
    },
    /// `α_n = 1/(1 + (1−γ)n)`.
    RescaledLinear,
}

impl StepSize {
    /// Checks the schedule's parameter.
    pub fn check(&self) -> Result<()> {
        match *self {
            StepSize::Constant(c) if !(c.is_finite() && c > 0.0 && c <= 1.0) => {
                Err(Error::setting(
                    "step_size",
                    format!("a constant step must be in (0, 1], got {c}"),
                ))
            }
            StepSize::Polynomial { omega }
                if !(omega.is_finite() && omega > 0.0 && omega <= 1.0) =>
            {
                Err(Error::setting(
                    "step_size",
                    format!("the exponent ω must be in (0, 1], got {omega}"),
                ))
            }
            _ => Ok(()),
        }
    }

    /// `α_n` for the `n`-th update (`n ≥ 1`) at discount `γ`.
    pub fn at(&self, n: u64, gamma: f64) -> f64 {
        let n = n as f64;
        match *self {
            StepSize::Constant(c) => c,
            StepSize::Harmonic => 1.0 / n,
            StepSize::Polynomial { omega } => n.powf(-omega),
            StepSize::RescaledLinear => 1.0 / (1.0 + (1.0 - gamma) * n),
        }
    }
}

/// How the asynchronous learner interacts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Regime {
    /// One trajectory of `steps` transitions from `s_0 ∼ ρ`.
    Continuing {
        /// Transitions (updates) in all.
        steps: u64,
    },
    /// `episodes` trajectories of `length` transitions, each from `s_0 ∼ ρ`.
    Episodic {
        /// Episodes.
        episodes: u64,
        /// Transitions per episode.
        length: u64,
    },
}

impl Regime {
    fn total(&self) -> u64 {
        match *self {
            Regime::Continuing { steps } => steps,
            Regime::Episodic { episodes, length } => episodes.saturating_mul(length),
        }
    }
}

/// `Q` after a number of updates (asynchronous) or rounds (synchronous).
#[derive(Debug, Clone, PartialEq)]
pub struct QSnapshot {
    /// Updates (asynchronous) or rounds (synchronous) done.
    pub updates: u64,
    /// `Q` per row at that point.
    pub q: Vec<f64>,
}

/// What a Q-learning run returns.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct QLearningOutcome {
    /// Final `Q` per row.
    pub q: Vec<f64>,
    /// `max_a Q(s,a)` per state.
    pub values: Vec<f64>,
    /// The greedy policy (a deterministic [`Policy`]; ties → lowest action).
    pub policy: Policy,
    /// Updates per row.
    pub visits: Vec<u64>,
    /// Total updates (asynchronous) or rounds (synchronous).
    pub updates: u64,
    /// Snapshots every `trace_every` updates/rounds, starting with `Q_0` (empty if not asked).
    pub trace: Vec<QSnapshot>,
}

/// Settings of asynchronous Q-learning: `QLearning::default()` and the `with_*` setters;
/// [`QLearning::run`] checks them.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct QLearning {
    /// Step-size schedule (per-pair counts).
    pub step_size: StepSize,
    /// Exploration probability ε ∈ [0, 1] of the ε-greedy behaviour.
    pub epsilon: f64,
    /// Continuing or episodic interaction.
    pub regime: Regime,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
    /// `Q_0` per row (default 0).
    pub initial_q: Option<Vec<f64>>,
    /// Record `Q` every this many updates.
    pub trace_every: Option<u64>,
}

impl Default for QLearning {
    fn default() -> Self {
        QLearning {
            step_size: StepSize::RescaledLinear,
            epsilon: 0.1,
            regime: Regime::Continuing { steps: 100_000 },
            seed: 0,
            initial_q: None,
            trace_every: None,
        }
    }
}

/// The settings both drivers share: fields `step_size`, `seed`, `initial_q` and
/// `trace_every`, their `with_*` setters and their part of the checks.
macro_rules! shared_settings {
    ($t:ty) => {
        impl $t {
            /// Sets the step-size schedule ([`StepSize`]).
            pub fn with_step_size(mut self, step_size: StepSize) -> Self {
                self.step_size = step_size;
                self
            }
            /// Sets the seed of the ChaCha8 generator.
            pub fn with_seed(mut self, seed: u64) -> Self {
                self.seed = seed;
                self
            }
            /// Starts from `Q_0 = q` (one value per row of the model; default 0).
            pub fn with_initial_q(mut self, q: Vec<f64>) -> Self {
                self.initial_q = Some(q);
                self
            }
            /// Records `Q` every `every ≥ 1` updates (asynchronous) or rounds (synchronous).
            pub fn with_trace_every(mut self, every: u64) -> Self {
                self.trace_every = Some(every);
                self
            }
            fn check_shared(&self) -> Result<()> {
                self.step_size.check()?;
                if let Some(q) = &self.initial_q {
                    crate::error::ensure_finite(q, "initial Q")?;
                }
                if self.trace_every == Some(0) {
                    return Err(Error::setting("trace_every", "must be at least 1"));
                }
                Ok(())
            }
        }
    };
}

shared_settings!(QLearning);
shared_settings!(SynchronousQLearning);

/// The checks against the model: discounted, `initial_q` of one value per row.
fn check_model(mdp: &Mdp, q0: &Option<Vec<f64>>) -> Result<()> {
    crate::plan::require_discounted(mdp, "Q-learning")?;
    if let Some(q) = q0 {
        if q.len() != mdp.n_rows() {
            return Err(Error::setting(
                "initial_q",
                format!(
                    "has length {}, the model has {} rows",
                    q.len(),
                    mdp.n_rows()
                ),
            ));
        }
    }
    Ok(())
}

#[inline]
fn sample_index(rng: &mut ChaCha8Rng, probs: &[f64]) -> usize {
    let u: f64 = rng.random::<f64>();
    let mut acc = 0.0;
    for (i, p) in probs.iter().enumerate() {
        acc += p;
        if u < acc {
            return i;
        }
    }
    // Rounding left u above the last partial sum: take the last entry with positive mass.
    probs.iter().rposition(|p| *p > 0.0).unwrap_or(0)
}

#[inline]
fn sample_next(rng: &mut ChaCha8Rng, mdp: &Mdp, row: usize) -> usize {
    let (ns, ps) = mdp.successors(row);
    ns[sample_index(rng, ps)] as usize
}

/// `(max_a Q(s,a), lowest argmax)`.
#[inline]
fn greedy(mdp: &Mdp, q: &[f64], s: usize) -> (f64, usize) {
    let rows = mdp.rows_of(s);
    let qs = &q[rows];
    let a = crate::mdp::policy::argmax(qs);
    (qs[a], a)
}

fn finish(
    mdp: &Mdp,
    q: Vec<f64>,
    visits: Vec<u64>,
    updates: u64,
    trace: Vec<QSnapshot>,
) -> Result<QLearningOutcome> {
    crate::error::ensure_finite(&q, "Q-learning values")?;
    let n = mdp.n_states();
    let mut values = vec![0.0; n];
    let mut policy = vec![0u32; n];
    for s in 0..n {
        let (v, a) = greedy(mdp, &q, s);
        values[s] = v;
        policy[s] = a as u32;
    }
    Ok(QLearningOutcome {
        q,
        values,
        policy: Policy::Deterministic(policy),
        visits,
        updates,
        trace,
    })
}

impl QLearning {
    /// Sets the exploration probability ε ∈ [0, 1] of the ε-greedy behaviour.
    pub fn with_epsilon(mut self, epsilon: f64) -> Self {
        self.epsilon = epsilon;
        self
    }
    /// Sets the interaction ([`Regime`]).
    pub fn with_regime(mut self, regime: Regime) -> Self {
        self.regime = regime;
        self
    }

    /// Checks the settings (`step_size`, `epsilon`, `regime`, a finite `initial_q`,
    /// `trace_every ≥ 1`); [`run`](Self::run) also checks them against the model (discounted,
    /// one `initial_q` value per row).
    pub fn check(&self) -> Result<()> {
        self.check_shared()?;
        if !(self.epsilon.is_finite() && (0.0..=1.0).contains(&self.epsilon)) {
            return Err(Error::setting(
                "epsilon",
                format!("must be in [0, 1], got {}", self.epsilon),
            ));
        }
        if self.regime.total() == 0 {
            return Err(Error::setting("regime", "needs at least one step"));
        }
        Ok(())
    }

    /// Runs asynchronous Q-learning (it samples the model as an environment while learning).
    pub fn run(&self, mdp: &Mdp) -> Result<QLearningOutcome> {
        check_model(mdp, &self.initial_q)?;
        self.check()?;
        let g = mdp.discount();
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut q = self
            .initial_q
            .clone()
            .unwrap_or_else(|| vec![0.0; mdp.n_rows()]);
        let mut visits = vec![0u64; mdp.n_rows()];
        let mut trace = Vec::new();
        if self.trace_every.is_some() {
            trace.push(QSnapshot {
                updates: 0,
                q: q.clone(),
            });
        }
        let (episodes, length) = match self.regime {
            Regime::Continuing { steps } => (1, steps),
            Regime::Episodic { episodes, length } => (episodes, length),
        };
        let mut updates = 0u64;
        for _ in 0..episodes {
            let mut s = sample_index(&mut rng, mdp.initial());
            for _ in 0..length {
                let n_a = mdp.n_actions(s);
                let a = if self.epsilon > 0.0 && rng.random::<f64>() < self.epsilon {
                    rng.random_range(0..n_a)
                } else {
                    greedy(mdp, &q, s).1
                };
                let row = mdp.row(s, a);
                let next = sample_next(&mut rng, mdp, row);
                visits[row] += 1;
                let alpha = self.step_size.at(visits[row], g);
                let target = mdp.rewards()[row] + g * greedy(mdp, &q, next).0;
                q[row] += alpha * (target - q[row]);
                updates += 1;
                if let Some(k) = self.trace_every {
                    if updates.is_multiple_of(k) {
                        crate::error::ensure_finite(&q, "Q-learning values")?;
                        trace.push(QSnapshot {
                            updates,
                            q: q.clone(),
                        });
                    }
                }
                s = next;
            }
        }
        finish(mdp, q, visits, updates, trace)
    }
}

/// Where the synchronous update takes its next-state value from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SyncTarget {
    /// One sampled `s' ∼ P(·|s,a)` per pair and round.
    #[default]
    Sampled,
    /// The exact expectation `Σ_{s'} P(s'|s,a) max_{a'} Q(s',a')`.
    Expected,
}

/// Settings of synchronous Q-learning: `SynchronousQLearning::default()` and the `with_*`
/// setters; [`SynchronousQLearning::run`] checks them.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct SynchronousQLearning {
    /// Rounds (each updates every pair once; all are run: no early stop).
    pub max_iterations: usize,
    /// Step-size schedule (the count is the round number).
    pub step_size: StepSize,
    /// Sampled or expected next-state values.
    pub target: SyncTarget,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
    /// `Q_0` per row (default 0).
    pub initial_q: Option<Vec<f64>>,
    /// Record `Q` every this many rounds.
    pub trace_every: Option<u64>,
}

impl Default for SynchronousQLearning {
    fn default() -> Self {
        SynchronousQLearning {
            max_iterations: 1000,
            step_size: StepSize::RescaledLinear,
            target: SyncTarget::Sampled,
            seed: 0,
            initial_q: None,
            trace_every: None,
        }
    }
}

impl SynchronousQLearning {
    /// Sets the number of rounds (each updates every pair once).
    pub fn with_max_iterations(mut self, rounds: usize) -> Self {
        self.max_iterations = rounds;
        self
    }
    /// Sets where the next-state value comes from ([`SyncTarget`]).
    pub fn with_target(mut self, target: SyncTarget) -> Self {
        self.target = target;
        self
    }

    /// Checks the settings (`step_size`, `max_iterations ≥ 1`, a finite `initial_q`,
    /// `trace_every ≥ 1`); [`run`](Self::run) also checks them against the model.
    pub fn check(&self) -> Result<()> {
        self.check_shared()?;
        if self.max_iterations == 0 {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
        Ok(())
    }

    /// Runs synchronous Q-learning (one sampled transition per pair and round).
    pub fn run(&self, mdp: &Mdp) -> Result<QLearningOutcome> {
        check_model(mdp, &self.initial_q)?;
        self.check()?;
        let g = mdp.discount();
        let n = mdp.n_states();
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut q = self
            .initial_q
            .clone()
            .unwrap_or_else(|| vec![0.0; mdp.n_rows()]);
        let mut vmax = vec![0.0; n];
        let mut trace = Vec::new();
        if self.trace_every.is_some() {
            trace.push(QSnapshot {
                updates: 0,
                q: q.clone(),
            });
        }
        let rounds = self.max_iterations as u64;
        for k in 1..=rounds {
            for (s, v) in vmax.iter_mut().enumerate() {
                *v = greedy(mdp, &q, s).0;
            }
            let alpha = self.step_size.at(k, g);
            for row in 0..mdp.n_rows() {
                let next_value = match self.target {
                    SyncTarget::Expected => mdp.expect(row, &vmax),
                    SyncTarget::Sampled => vmax[sample_next(&mut rng, mdp, row)],
                };
                let target = mdp.rewards()[row] + g * next_value;
                q[row] += alpha * (target - q[row]);
            }
            if let Some(t) = self.trace_every {
                if k.is_multiple_of(t) {
                    crate::error::ensure_finite(&q, "synchronous Q-learning values")?;
                    trace.push(QSnapshot {
                        updates: k,
                        q: q.clone(),
                    });
                }
            }
        }
        let visits = vec![rounds; mdp.n_rows()];
        finish(mdp, q, visits, rounds, trace)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::Garnet;

    #[test]
    fn settings_are_checked() {
        let m = Garnet::new(4, 2, 2).seed(2).build().unwrap();
        for s in [
            StepSize::Constant(0.0),
            StepSize::Constant(1.5),
            StepSize::Constant(f64::NAN),
            StepSize::Polynomial { omega: 0.0 },
            StepSize::Polynomial { omega: 2.0 },
        ] {
            let e = QLearning {
                step_size: s,
                ..Default::default()
            }
            .run(&m)
            .unwrap_err();
            assert!(matches!(
                e,
                Error::Setting {
                    name: "step_size",
                    ..
                }
            ));
        }
        for eps in [-0.1, 1.1, f64::NAN] {
            let e = QLearning {
                epsilon: eps,
                ..Default::default()
            }
            .run(&m)
            .unwrap_err();
            assert!(matches!(
                e,
                Error::Setting {
                    name: "epsilon",
                    ..
                }
            ));
        }
        let e = QLearning {
            regime: Regime::Episodic {
                episodes: 0,
                length: 5,
            },
            ..Default::default()
        }
        .run(&m)
        .unwrap_err();
        assert!(matches!(e, Error::Setting { name: "regime", .. }));
        let e = QLearning {
            initial_q: Some(vec![0.0; 3]),
            ..Default::default()
        }
        .run(&m)
        .unwrap_err();
        assert!(matches!(
            e,
            Error::Setting {
                name: "initial_q",
                ..
            }
        ));
        let e = QLearning {
            initial_q: Some(vec![f64::INFINITY; m.n_rows()]),
            ..Default::default()
        }
        .run(&m)
        .unwrap_err();
        assert!(matches!(e, Error::NonFinite { .. }));
        let e = SynchronousQLearning {
            max_iterations: 0,
            ..Default::default()
        }
        .run(&m)
        .unwrap_err();
        assert!(matches!(
            e,
            Error::Setting {
                name: "max_iterations",
                ..
            }
        ));
        let e = SynchronousQLearning {
            trace_every: Some(0),
            ..Default::default()
        }
        .run(&m)
        .unwrap_err();
        assert!(matches!(
            e,
            Error::Setting {
                name: "trace_every",
                ..
            }
        ));
    }

    #[test]
    fn runs_are_reproducible_and_episodic_counts_add_up() {
        let m = Garnet::new(6, 2, 3).seed(5).build().unwrap();
        let cfg = QLearning {
            regime: Regime::Episodic {
                episodes: 50,
                length: 20,
            },
            epsilon: 0.5,
            seed: 11,
            trace_every: Some(100),
            ..Default::default()
        };
        let a = cfg.run(&m).unwrap();
        let b = cfg.run(&m).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.updates, 1000);
        assert_eq!(a.visits.iter().sum::<u64>(), 1000);
        assert_eq!(a.trace.len(), 11);
        let c = QLearning { seed: 12, ..cfg }.run(&m).unwrap();
        assert_ne!(a.q, c.q);
    }

    #[test]
    fn overflow_is_an_error() {
        let m = Mdp::builder(1, 1)
            .transition(0, 0, 0, 1.0)
            .rewards(crate::mdp::Rewards::PerRow(vec![1e308]))
            .discount(0.99)
            .build()
            .unwrap();
        let e = SynchronousQLearning {
            max_iterations: 10,
            step_size: StepSize::Constant(1.0),
            target: SyncTarget::Expected,
            ..Default::default()
        }
        .run(&m)
        .unwrap_err();
        assert!(matches!(e, Error::NonFinite { .. }));
        let e = QLearning {
            step_size: StepSize::Constant(1.0),
            regime: Regime::Continuing { steps: 10 },
            ..Default::default()
        }
        .run(&m)
        .unwrap_err();
        assert!(matches!(e, Error::NonFinite { .. }));
    }

    #[test]
    fn step_sizes() {
        let g = 0.9;
        assert_eq!(StepSize::Harmonic.at(4, g), 0.25);
        assert_eq!(StepSize::Constant(0.3).at(7, g), 0.3);
        assert!((StepSize::Polynomial { omega: 0.5 }.at(4, g) - 0.5).abs() < 1e-15);
        assert!((StepSize::RescaledLinear.at(10, g) - 0.5).abs() < 1e-15);
    }
}
