//! Empirical quantities of demonstrations: discounted feature expectations (with their
//! standard errors and truncation bound), state-action counts, discounted visitation, the
//! empirical start distribution and the count-based policy.
//!
//! **Feature expectations** (docs/theory.md §0, §4.2; `proofs/feature_expectation_estimates.md`). With
//! `m` trajectories and per-trajectory discounted sums `Z_i = Σ_{t < L_i} γ^t φ(s^i_t)`, the
//! estimate is `μ̂ = (1/m) Σ_i Z_i` — unnormalised, like `μ(π) = E[Σ_t γ^t φ(s_t)]`. A trajectory
//! contributes its first `L_i = min(len, H)` terms (`len` = its number of states for state
//! features, of state-action pairs for state-action features; `H` an optional cut). If the
//! trajectories are independent episodes of a stationary policy `π` from `ρ`, then
//! `E[μ̂] = Σ_i (1/m) Σ_{t<L_i} γ^t E[φ(s_t)]`, so the estimate is unbiased for the truncated
//! sum and `‖E[μ̂] − μ(π)‖∞ ≤ γ^L max|φ| /(1−γ)` with `L = min_i L_i` (the reported
//! `truncation_bound`); its per-coordinate standard deviation is `σ_j/√m` with `σ_j² = Var Z_j`,
//! estimated by the sample variance (divisor `m − 1`, Welford's update). With `γ = 1` (finite
//! horizon, undiscounted) the estimate is of the `L`-step sum and there is no truncation bound.
//! Cost O(Σ_i L_i · k).
//!
//! **Counts and the empirical policy.** `n(s,a)` counts the acted pairs `(s_t, a_t)`,
//! `n(s) = Σ_a n(s,a)`; the empirical policy is `π̂(a|s) = n(s,a)/n(s)` where `n(s) > 0`, and where
//! `n(s) = 0` (a state never acted in — a final state only, or never seen) it follows the
//! documented rule [`Unvisited`]: uniform over the state's actions (the default, as for
//! [`policy_from_occupancy`](crate::measure::policy_from_occupancy)), or a given fallback
//! policy's distribution. Cost O(total length + S·A).
//!
//! ```
//! use apprentice::demos::{empirical_policy, Demonstrations, Unvisited};
//! use apprentice::mdp::{Mdp, Rewards};
//! let mdp = Mdp::builder(3, 2)
//!     .transitions_rows(vec![vec![(1, 1.0)]; 6])
//!     .rewards(Rewards::PerState(vec![0.0; 3])).discount(0.9).build()?;
//! // State 0: actions 1, 1, 0; state 1 only reached; state 2 never seen.
//! let demos = Demonstrations::from_parts(vec![(vec![0, 1], vec![1]), (vec![0, 1], vec![1]),
//!                                             (vec![0], vec![0])])?;
//! let pi = empirical_policy(&mdp, &demos, &Unvisited::Uniform)?;
//! assert_eq!(pi.action_probs(&mdp, 0), vec![1.0 / 3.0, 2.0 / 3.0]);
//! assert_eq!(pi.action_probs(&mdp, 1), vec![0.5, 0.5]);
//! assert_eq!(pi.action_probs(&mdp, 2), vec![0.5, 0.5]);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::trajectory::Demonstrations;
use crate::error::{Error, Result};
use crate::mdp::features::FeatureDomain;
use crate::mdp::{FeatureMap, Mdp, Policy};

/// Settings of the empirical feature-expectation estimate: `FeatureEstimator::new(discount)`
/// (the discount is required), checked by [`FeatureEstimator::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct FeatureEstimator {
    /// Discount `γ ∈ [0, 1]` of the sums.
    pub discount: f64,
    /// Use at most this many terms per trajectory (`None`: all).
    pub horizon: Option<usize>,
}

impl FeatureEstimator {
    /// Discounted sums over every recorded term.
    pub fn new(discount: f64) -> Self {
        FeatureEstimator {
            discount,
            horizon: None,
        }
    }
    /// Uses at most `horizon` terms per trajectory.
    pub fn with_horizon(mut self, horizon: usize) -> Self {
        self.horizon = Some(horizon);
        self
    }

    /// Checks the settings.
    pub fn check(&self) -> Result<()> {
        if !(self.discount.is_finite() && (0.0..=1.0).contains(&self.discount)) {
            return Err(Error::setting(
                "discount",
                format!("must be in [0, 1], got {}", self.discount),
            ));
        }
        if self.horizon == Some(0) {
            return Err(Error::setting("horizon", "must be at least 1"));
        }
        Ok(())
    }

    /// The estimate `μ̂` with its standard errors, for state features (one row per state) or
    /// state-action features (one row per state-action row of `mdp`). The demonstrations are
    /// validated against `mdp` first.
    pub fn estimate(
        &self,
        mdp: &Mdp,
        demos: &Demonstrations,
        features: &FeatureMap,
    ) -> Result<FeatureEstimate> {
        self.check()?;
        demos.validate(mdp)?;
        let expected = match features.domain() {
            FeatureDomain::States => mdp.n_states(),
            FeatureDomain::Rows => mdp.n_rows(),
        };
        if features.len() != expected {
            return Err(Error::Shape {
                what: "features (rows)",
                expected,
                found: features.len(),
            });
        }
        let k = features.dim();
        let g = self.discount;
        let cut = self.horizon.unwrap_or(usize::MAX);
        let mut mean = vec![0.0; k];
        let mut m2 = vec![0.0; k];
        let mut z = vec![0.0; k];
        let mut min_terms = usize::MAX;
        for (i, t) in demos.trajectories().iter().enumerate() {
            z.iter_mut().for_each(|x| *x = 0.0);
            let mut w = 1.0;
            let terms = match features.domain() {
                FeatureDomain::States => {
                    let l = t.states().len().min(cut);
                    for &s in &t.states()[..l] {
                        add(&mut z, w, features.row(s as usize));
                        w *= g;
                    }
                    l
                }
                FeatureDomain::Rows => {
                    let l = t.n_steps().min(cut);
                    for (s, a) in t.pairs().take(l) {
                        add(&mut z, w, features.row(mdp.row(s as usize, a as usize)));
                        w *= g;
                    }
                    l
                }
            };
            min_terms = min_terms.min(terms);
            // Welford's update of the mean and the sum of squared deviations.
            let n = (i + 1) as f64;
            for j in 0..k {
                let d = z[j] - mean[j];
                mean[j] += d / n;
                m2[j] += d * (z[j] - mean[j]);
            }
        }
        let m = demos.n_trajectories();
        let std_dev: Vec<f64> = if m > 1 {
            m2.iter().map(|v| (v / (m - 1) as f64).sqrt()).collect()
        } else {
            vec![0.0; k]
        };
        let standard_error = std_dev.iter().map(|s| s / (m as f64).sqrt()).collect();
        let phi_max = features.data().iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let truncation_bound = (g < 1.0).then(|| g.powf(min_terms as f64) * phi_max / (1.0 - g));
        crate::error::ensure_finite(&mean, "empirical feature expectations")?;
        Ok(FeatureEstimate {
            mean,
            std_dev,
            standard_error,
            trajectories: m,
            min_terms,
            truncation_bound,
        })
    }
}

fn add(z: &mut [f64], w: f64, phi: &[f64]) {
    for (a, b) in z.iter_mut().zip(phi) {
        *a += w * b;
    }
}

/// An empirical feature-expectation estimate with its evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct FeatureEstimate {
    /// `μ̂ = (1/m) Σ_i Σ_{t<L_i} γ^t φ(s^i_t)` (unnormalised).
    pub mean: Vec<f64>,
    /// Per-coordinate sample standard deviation of the per-trajectory sums `Z_i` (divisor
    /// `m − 1`; 0 when `m = 1`).
    pub std_dev: Vec<f64>,
    /// `std_dev/√m`, the estimated standard deviation of `mean`.
    pub standard_error: Vec<f64>,
    /// Number of trajectories `m`.
    pub trajectories: usize,
    /// `L = min_i L_i`, the fewest terms any trajectory contributed.
    pub min_terms: usize,
    /// `γ^L · max|φ| /(1−γ)`: bounds `‖E[mean] − μ(π)‖∞` for episodes of a stationary `π` from
    /// `ρ` (`None` when `γ = 1`).
    pub truncation_bound: Option<f64>,
}

/// `μ̂` with the model's state features and discount over every recorded state (an error if
/// the model has no features). See [`FeatureEstimator`] for cuts and standard errors.
pub fn empirical_feature_expectations(mdp: &Mdp, demos: &Demonstrations) -> Result<Vec<f64>> {
    let phi = mdp.features().ok_or_else(|| {
        Error::Unsupported(
            "empirical feature expectations need state features, and the model has none".into(),
        )
    })?;
    Ok(FeatureEstimator::new(mdp.discount())
        .estimate(mdp, demos, phi)?
        .mean)
}

/// Counts of demonstrations on a model.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Counts {
    /// `n(s,a)` per state-action row: how often `a` was taken in `s`.
    pub state_action: Vec<u64>,
    /// `n(s) = Σ_a n(s,a)` per state: how often `s` was acted in.
    pub acted: Vec<u64>,
    /// Every occurrence of each state, including final (unacted) states.
    pub visits: Vec<u64>,
    /// How often each state starts a trajectory.
    pub initial: Vec<u64>,
}

/// State-action, state and start counts (validated against `mdp`). Cost O(total length + S·A).
pub fn counts(mdp: &Mdp, demos: &Demonstrations) -> Result<Counts> {
    demos.validate(mdp)?;
    let n = mdp.n_states();
    let mut c = Counts {
        state_action: vec![0; mdp.n_rows()],
        acted: vec![0; n],
        visits: vec![0; n],
        initial: vec![0; n],
    };
    for t in demos.trajectories() {
        c.initial[t.states()[0] as usize] += 1;
        for &s in t.states() {
            c.visits[s as usize] += 1;
        }
        for (s, a) in t.pairs() {
            c.state_action[mdp.row(s as usize, a as usize)] += 1;
            c.acted[s as usize] += 1;
        }
    }
    Ok(c)
}

/// Discounted empirical visitation: estimates of the unnormalised occupancies `x^π`.
#[derive(Debug, Clone, PartialEq)]
pub struct Visitation {
    /// `x̂(s) = (1/m) Σ_i Σ_t γ^t 1[s^i_t = s]` over every recorded state.
    pub state: Vec<f64>,
    /// `x̂(s,a) = (1/m) Σ_i Σ_t γ^t 1[(s^i_t, a^i_t) = (s,a)]` over the acted steps.
    pub state_action: Vec<f64>,
}

/// Discounted empirical visitation with discount `γ ∈ [0, 1]` (validated against `mdp`).
/// `x̂(s)` equals [`FeatureEstimator`] with one-hot state features; the two sums differ by the
/// final states' terms when trajectories end in an unacted state.
pub fn empirical_visitation(
    mdp: &Mdp,
    demos: &Demonstrations,
    discount: f64,
) -> Result<Visitation> {
    FeatureEstimator::new(discount).check()?;
    demos.validate(mdp)?;
    let mut v = Visitation {
        state: vec![0.0; mdp.n_states()],
        state_action: vec![0.0; mdp.n_rows()],
    };
    let c = 1.0 / demos.n_trajectories() as f64;
    for t in demos.trajectories() {
        let mut w = c;
        for (i, &s) in t.states().iter().enumerate() {
            v.state[s as usize] += w;
            if let Some(&a) = t.actions().get(i) {
                v.state_action[mdp.row(s as usize, a as usize)] += w;
            }
            w *= discount;
        }
    }
    Ok(v)
}

/// The empirical start distribution: the share of trajectories starting in each state.
pub fn empirical_initial(mdp: &Mdp, demos: &Demonstrations) -> Result<Vec<f64>> {
    let c = counts(mdp, demos)?;
    let m = demos.n_trajectories() as f64;
    Ok(c.initial.iter().map(|&x| x as f64 / m).collect())
}

/// What the empirical policy does in states that were never acted in.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Unvisited {
    /// Uniform over the state's actions.
    #[default]
    Uniform,
    /// The distribution of this policy at that state.
    Policy(Policy),
}

/// The count-based policy `π̂(a|s) = n(s,a)/n(s)`, with [`Unvisited`] where `n(s) = 0`.
pub fn empirical_policy(
    mdp: &Mdp,
    demos: &Demonstrations,
    unvisited: &Unvisited,
) -> Result<Policy> {
    if let Unvisited::Policy(p) = unvisited {
        p.check(mdp)?;
    }
    let c = counts(mdp, demos)?;
    let mut probs = vec![0.0; mdp.n_rows()];
    for s in 0..mdp.n_states() {
        let rows = mdp.rows_of(s);
        if c.acted[s] > 0 {
            let total = c.acted[s] as f64;
            for row in rows {
                probs[row] = c.state_action[row] as f64 / total;
            }
        } else {
            match unvisited {
                Unvisited::Uniform => {
                    let u = 1.0 / rows.len() as f64;
                    probs[rows].iter_mut().for_each(|p| *p = u);
                }
                Unvisited::Policy(p) => {
                    for (a, row) in rows.enumerate() {
                        probs[row] = p.prob(mdp, s, a);
                    }
                }
            }
        }
    }
    Ok(Policy::stochastic(mdp, probs)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::Rewards;

    fn two_state() -> Mdp {
        Mdp::builder(2, 2)
            .transitions_rows(vec![
                vec![(0, 1.0)],
                vec![(1, 1.0)],
                vec![(1, 1.0)],
                vec![(0, 1.0)],
            ])
            .rewards(Rewards::PerState(vec![0.0, 1.0]))
            .discount(0.5)
            .features(FeatureMap::states(2, 2, vec![1.0, 0.0, 0.0, 2.0]).unwrap())
            .build()
            .unwrap()
    }

    #[test]
    fn hand_computed_estimates() {
        let m = two_state();
        // Z_1 = φ(0) + ½φ(1) + ¼φ(1) = (1, 1.5); Z_2 = φ(1) = (0, 2).
        let d = Demonstrations::from_parts(vec![(vec![0, 1, 1], vec![1, 0]), (vec![1], vec![])])
            .unwrap();
        let e = FeatureEstimator::new(0.5)
            .estimate(&m, &d, m.features().unwrap())
            .unwrap();
        assert_eq!(e.mean, vec![0.5, 1.75]);
        // Sample std with divisor 1: |Z_1 − Z_2|/√2.
        assert!((e.std_dev[0] - 1.0 / 2f64.sqrt()).abs() < 1e-15);
        assert!((e.std_dev[1] - 0.5 / 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(e.min_terms, 1);
        assert_eq!(e.truncation_bound, Some(0.5 * 2.0 / 0.5));
        let cut = FeatureEstimator::new(0.5)
            .with_horizon(1)
            .estimate(&m, &d, m.features().unwrap())
            .unwrap();
        assert_eq!(cut.mean, vec![0.5, 1.0]);
        assert_eq!(empirical_feature_expectations(&m, &d).unwrap(), e.mean);
        // State-action features: only acted steps count.
        let rows = FeatureMap::rows(4, 1, vec![1.0, 10.0, 100.0, 1000.0]).unwrap();
        let e = FeatureEstimator::new(0.5).estimate(&m, &d, &rows).unwrap();
        assert_eq!(e.mean, vec![(10.0 + 0.5 * 100.0) / 2.0]);
        let v = empirical_visitation(&m, &d, 0.5).unwrap();
        assert_eq!(v.state, vec![0.5, (0.5 + 0.25 + 1.0) / 2.0]);
        assert_eq!(v.state_action, vec![0.0, 0.5, 0.25, 0.0]);
        assert_eq!(empirical_initial(&m, &d).unwrap(), vec![0.5, 0.5]);
        let c = counts(&m, &d).unwrap();
        assert_eq!(c.state_action, vec![0, 1, 1, 0]);
        assert_eq!(c.acted, vec![1, 1]);
        assert_eq!(c.visits, vec![1, 3]);
    }

    #[test]
    fn settings_and_shapes_are_checked() {
        let m = two_state();
        let d = Demonstrations::from_parts(vec![(vec![0], vec![0])]).unwrap();
        let phi = m.features().unwrap();
        for g in [-0.1, 1.5, f64::NAN] {
            assert!(matches!(
                FeatureEstimator::new(g).estimate(&m, &d, phi),
                Err(Error::Setting {
                    name: "discount",
                    ..
                })
            ));
        }
        assert!(FeatureEstimator::new(0.5)
            .with_horizon(0)
            .estimate(&m, &d, phi)
            .is_err());
        let wrong = FeatureMap::states(3, 1, vec![0.0; 3]).unwrap();
        assert!(matches!(
            FeatureEstimator::new(0.5).estimate(&m, &d, &wrong),
            Err(Error::Shape {
                expected: 2,
                found: 3,
                ..
            })
        ));
        let fallback = Unvisited::Policy(Policy::Deterministic(vec![0, 1]));
        let pi = empirical_policy(&m, &d, &fallback).unwrap();
        assert_eq!(pi.action_probs(&m, 1), vec![0.0, 1.0]);
        let bad = Unvisited::Policy(Policy::Deterministic(vec![0]));
        assert!(empirical_policy(&m, &d, &bad).is_err());
        let gamma_one = FeatureEstimator::new(1.0).estimate(&m, &d, phi).unwrap();
        assert_eq!(gamma_one.truncation_bound, None);
    }
}
