//! Potential-based reward shaping (Ng, Harada & Russell 1999; docs/theory.md §4.8;
//! `proofs/shaping_invariance.md`).
//!
//! The shaping term `F(s,a,s') = γΦ(s') − Φ(s)` of a potential `Φ: S → ℝ` turns `R` into
//! `R' = R + F`. Planning sees expected rewards per row, so [`shaped_rewards`] returns
//! `r'(s,a) = r(s,a) + γ Σ_{s'} P(s'|s,a) Φ(s') − Φ(s)`. For every stationary policy `π` of a
//! discounted model, `V'^π = V^π − Φ` and `Q'^π(s,a) = Q^π(s,a) − Φ(s)`, hence `Q'* = Q* − Φ` and
//! the optimal (and soft-optimal) policies are unchanged. With a finite horizon the invariance
//! needs `Φ = 0` at the horizon: in general `J' = J + γ^T E[Φ(s_T)] − E[Φ(s_0)]`, which depends on
//! the policy. To compare rewards on `(s, a, s')` without taking the expectation over `s'`, see
//! [`TransitionReward::shaped`](crate::measure::epic::TransitionReward::shaped).
//! Cost O(nnz).
//!
//! ```
//! use apprentice::envs::Garnet;
//! use apprentice::measure::shaping::shaped_rewards;
//! use apprentice::plan::{evaluate_policy, PolicyIteration};
//! let mdp = Garnet::new(8, 3, 3).discount(0.9).seed(5).build()?;
//! let phi: Vec<f64> = (0..8).map(|s| (s as f64).sin() * 4.0).collect();
//! let shaped = mdp.with_rewards(shaped_rewards(&mdp, mdp.rewards(), &phi)?)?;
//! let (a, b) = (PolicyIteration::default().solve(&mdp)?, PolicyIteration::default().solve(&shaped)?);
//! assert_eq!(a.policy, b.policy);                                   // same optimal policy
//! for s in 0..8 {
//!     assert!((b.values[s] - (a.values[s] - phi[s])).abs() < 1e-9);   // V'* = V* − Φ
//! }
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::error::{ensure_finite, Error, Result};
use crate::mdp::Mdp;

/// Checks that a potential has one finite entry per state.
pub fn check_potential(mdp: &Mdp, potential: &[f64]) -> Result<()> {
    if potential.len() != mdp.n_states() {
        return Err(Error::Shape {
            what: "potential (one per state)",
            expected: mdp.n_states(),
            found: potential.len(),
        });
    }
    ensure_finite(potential, "potential")
}

/// `r'(s,a) = r(s,a) + γ Σ_{s'} P(s'|s,a) Φ(s') − Φ(s)` for every row (the expected shaped
/// reward under the model's dynamics and discount).
pub fn shaped_rewards(mdp: &Mdp, rewards: &[f64], potential: &[f64]) -> Result<Vec<f64>> {
    if rewards.len() != mdp.n_rows() {
        return Err(Error::Shape {
            what: "rewards (one per state-action row)",
            expected: mdp.n_rows(),
            found: rewards.len(),
        });
    }
    ensure_finite(rewards, "rewards")?;
    check_potential(mdp, potential)?;
    let g = mdp.discount();
    let mut out = Vec::with_capacity(mdp.n_rows());
    for s in 0..mdp.n_states() {
        for row in mdp.rows_of(s) {
            out.push(rewards[row] + g * mdp.expect(row, potential) - potential[s]);
        }
    }
    ensure_finite(&out, "shaped rewards")?;
    Ok(out)
}
