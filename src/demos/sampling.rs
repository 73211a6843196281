//! Seeded sampling of demonstrations from a stationary (deterministic or stochastic) or a
//! non-stationary policy on a known model.
//!
//! An episode of length `T` is `s_0 ∼ start`, then for `t = 0..T`: `a_t ∼ π_t(·|s_t)`,
//! `s_{t+1} ∼ P(·|s_t, a_t)`; the trajectory records the `T + 1` states `s_0..s_T` and the `T`
//! actions (the last state is reached but not acted in). The start distribution is the model's
//! `ρ` unless another is given.
//!
//! **Random stream** (ChaCha8 seeded with `seed_from_u64(seed)`, rand 0.9): each episode uses
//! exactly `1 + 2T` draws of `random::<f64>()` — the start, then per step one for the action and
//! one for the next state, *also* when the action or the successor is certain. So the stream
//! layout does not depend on the policy's representation (a deterministic policy and its
//! one-hot stochastic form give identical trajectories), and the first `m` episodes of a run
//! with `N > m` episodes are the run with `m` episodes. A categorical draw with `u ∈ [0, 1)`
//! picks the first outcome whose cumulative probability exceeds `u` (outcomes of probability 0
//! are never picked; if rounding leaves `u` above the total, the last outcome of positive
//! probability is picked). Cost: O(N·T·(A + b)) plus O(S) once for the start distribution.
//!
//! ```
//! use apprentice::demos::Sampling;
//! use apprentice::envs::Garnet;
//! use apprentice::mdp::Policy;
//! let mdp = Garnet::new(10, 3, 2).seed(4).build()?;
//! let demos = Sampling::new(5, 8).with_seed(42).sample(&mdp, &Policy::uniform(&mdp))?;
//! assert_eq!(demos.n_trajectories(), 5);
//! assert!(demos.trajectories().iter().all(|t| t.states().len() == 9 && t.actions().len() == 8));
//! demos.check_transitions(&mdp)?;   // every step follows the model
//! let again = Sampling::new(5, 8).with_seed(42).sample(&mdp, &Policy::uniform(&mdp))?;
//! assert_eq!(again, demos);
//! # Ok::<(), apprentice::Error>(())
//! ```

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::trajectory::{Demonstrations, Metadata, Trajectory};
use crate::error::{Error, Result};
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};

/// Settings of the sampler: `Sampling::new(episodes, length).with_seed(1)...` (the episode
/// count and length are required), checked by [`Sampling::check`] at the start of every
/// `sample*` call.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Sampling {
    /// Number of episodes `N ≥ 1`.
    pub episodes: usize,
    /// Actions per episode `T ≥ 1` (each trajectory records `T + 1` states).
    pub length: usize,
    /// Seed of the ChaCha8 stream.
    pub seed: u64,
    /// Start distribution; `None` uses the model's `ρ`.
    pub initial: Option<Vec<f64>>,
}

impl Sampling {
    /// `episodes` episodes of `length` actions, seed 0, starting from the model's `ρ`.
    pub fn new(episodes: usize, length: usize) -> Self {
        Sampling {
            episodes,
            length,
            seed: 0,
            initial: None,
        }
    }
    /// Sets the seed.
    pub fn with_seed(mut self, seed: u64) -> Self {
        self.seed = seed;
        self
    }
    /// Sets the start distribution (instead of the model's `ρ`).
    pub fn with_initial(mut self, initial: Vec<f64>) -> Self {
        self.initial = Some(initial);
        self
    }

    /// Checks the settings: `episodes` and `length` at least 1.
    /// The error names the field.
    pub fn check(&self) -> Result<()> {
        if self.episodes == 0 {
            return Err(Error::setting("episodes", "must be at least 1"));
        }
        if self.length == 0 {
            return Err(Error::setting("length", "must be at least 1"));
        }
        Ok(())
    }

    /// Checks the settings against the model (the start distribution is one over its states).
    fn check_model(&self, mdp: &Mdp) -> Result<()> {
        self.check()?;
        if let Some(init) = &self.initial {
            // The model's own check of a distribution over its states.
            mdp.with_initial(init.clone())?;
        }
        Ok(())
    }

    /// Samples from a stationary policy (deterministic or stochastic).
    pub fn sample(&self, mdp: &Mdp, policy: &Policy) -> Result<Demonstrations> {
        let mut trajectories = Vec::new();
        self.sample_each(mdp, policy, |t| {
            trajectories.push(t);
            Ok(())
        })?;
        Ok(Demonstrations::new(trajectories)?.with_metadata(self.metadata(policy_kind(policy))))
    }

    /// Samples from a non-stationary policy: step `t` uses `policy.steps[t]`; the policy needs
    /// at least `length` steps (extra steps are unused).
    pub fn sample_non_stationary(
        &self,
        mdp: &Mdp,
        policy: &NonStationaryPolicy,
    ) -> Result<Demonstrations> {
        let mut trajectories = Vec::new();
        self.sample_non_stationary_each(mdp, policy, |t| {
            trajectories.push(t);
            Ok(())
        })?;
        Ok(Demonstrations::new(trajectories)?.with_metadata(self.metadata(NON_STATIONARY)))
    }

    /// [`sample`](Self::sample) one episode at a time: each trajectory is handed to `sink` as
    /// soon as it is drawn (in order; the same trajectories and random stream as `sample`), so
    /// memory is `O(T)` whatever the number of episodes — for writing large files as a stream.
    /// An error from `sink` stops the sampling and is returned.
    pub fn sample_each(
        &self,
        mdp: &Mdp,
        policy: &Policy,
        sink: impl FnMut(Trajectory) -> Result<()>,
    ) -> Result<()> {
        self.check_model(mdp)?;
        policy.check(mdp)?;
        self.run(mdp, |_| policy, sink)
    }

    /// [`sample_non_stationary`](Self::sample_non_stationary) one episode at a time (see
    /// [`sample_each`](Self::sample_each)).
    pub fn sample_non_stationary_each(
        &self,
        mdp: &Mdp,
        policy: &NonStationaryPolicy,
        sink: impl FnMut(Trajectory) -> Result<()>,
    ) -> Result<()> {
        self.check_model(mdp)?;
        if policy.steps.len() < self.length {
            return Err(Error::setting(
                "length",
                format!(
                    "is {}, but the non-stationary policy has only {} steps",
                    self.length,
                    policy.steps.len()
                ),
            ));
        }
        for p in &policy.steps[..self.length] {
            p.check(mdp)?;
        }
        self.run(mdp, |t| &policy.steps[t], sink)
    }

    /// The metadata [`sample`](Self::sample) records: generator, episodes, length, seed, the
    /// policy's kind (`"deterministic"`, `"stochastic"` or `"non-stationary"`) and whether the
    /// start distribution was the model's or given.
    pub fn metadata(&self, policy_kind: &str) -> Metadata {
        let mut meta = Metadata::new();
        meta.insert("generator".into(), "apprentice sampling (ChaCha8)".into());
        meta.insert("episodes".into(), self.episodes.into());
        meta.insert("length".into(), self.length.into());
        meta.insert("seed".into(), self.seed.into());
        meta.insert("policy".into(), policy_kind.into());
        meta.insert(
            "initial".into(),
            if self.initial.is_some() {
                "given"
            } else {
                "model"
            }
            .into(),
        );
        meta
    }

    fn run<'a>(
        &self,
        mdp: &Mdp,
        step: impl Fn(usize) -> &'a Policy,
        mut sink: impl FnMut(Trajectory) -> Result<()>,
    ) -> Result<()> {
        let start = self.initial.as_deref().unwrap_or(mdp.initial());
        let cdf = cumulative(start);
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        for _ in 0..self.episodes {
            let mut states = reserved(self.length.saturating_add(1))?;
            let mut actions = reserved(self.length)?;
            let mut s = draw_cumulative(&cdf, start, rng.random::<f64>());
            states.push(s as u32);
            for t in 0..self.length {
                let a = draw_action(mdp, step(t), s, rng.random::<f64>());
                let (ns, ps) = mdp.successors(mdp.row(s, a));
                s = ns[draw(ps, rng.random::<f64>())] as usize;
                actions.push(a as u32);
                states.push(s as u32);
            }
            // Lengths are T + 1 and T, so construction cannot fail.
            sink(Trajectory::new(states, actions)?)?;
        }
        Ok(())
    }
}

const NON_STATIONARY: &str = "non-stationary";

/// The kind recorded in the metadata for a stationary policy.
pub fn policy_kind(policy: &Policy) -> &'static str {
    if policy.is_deterministic() {
        "deterministic"
    } else {
        "stochastic"
    }
}

/// An empty vector with room for `n` indices, or an error (not an abort) when the memory is
/// not available.
fn reserved(n: usize) -> Result<Vec<u32>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        Error::setting(
            "length",
            format!(
                "is {n}: an episode needs about {} bytes, which cannot be allocated",
                n.saturating_mul(4)
            ),
        )
    })?;
    Ok(v)
}

/// `cdf[i] = Σ_{j ≤ i} p_j`.
fn cumulative(p: &[f64]) -> Vec<f64> {
    let mut acc = 0.0;
    p.iter()
        .map(|x| {
            acc += x;
            acc
        })
        .collect()
}

/// The first index whose cumulative probability exceeds `u`, else the last positive entry.
fn draw_cumulative(cdf: &[f64], p: &[f64], u: f64) -> usize {
    let i = cdf.partition_point(|&c| c <= u);
    if i < p.len() {
        i
    } else {
        last_positive(p)
    }
}

/// A categorical draw from `p` with the uniform `u` (linear scan, for short rows).
fn draw(p: &[f64], u: f64) -> usize {
    let mut acc = 0.0;
    for (i, &x) in p.iter().enumerate() {
        acc += x;
        if acc > u && x > 0.0 {
            return i;
        }
    }
    last_positive(p)
}

fn last_positive(p: &[f64]) -> usize {
    p.iter().rposition(|&x| x > 0.0).unwrap_or(p.len() - 1)
}

/// `a ∼ π(·|s)` with the uniform `u` (the draw is consumed for deterministic policies too).
fn draw_action(mdp: &Mdp, policy: &Policy, s: usize, u: f64) -> usize {
    match policy {
        Policy::Deterministic(acts) => acts[s] as usize,
        Policy::Stochastic(p) => draw(&p[mdp.rows_of(s)], u),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn categorical_draws_follow_the_cumulative_rule() {
        let p = [0.0, 0.25, 0.0, 0.75];
        assert_eq!(draw(&p, 0.0), 1);
        assert_eq!(draw(&p, 0.2499), 1);
        assert_eq!(draw(&p, 0.25), 3);
        assert_eq!(draw(&p, 0.999_999), 3);
        // Rounding: a total below u falls back to the last positive entry.
        assert_eq!(draw(&[0.5, 0.499_999_999_9, 0.0], 0.999_999_999_99), 1);
        let cdf = cumulative(&p);
        for u in [0.0, 0.1, 0.25, 0.5, 0.9999] {
            assert_eq!(draw_cumulative(&cdf, &p, u), draw(&p, u));
        }
        assert_eq!(
            draw_cumulative(&cumulative(&[0.3, 0.7, 0.0]), &[0.3, 0.7, 0.0], 1.0),
            1
        );
    }
}
