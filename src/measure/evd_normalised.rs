//! The expected value difference as a fraction of what is at stake: `EVD / (J* − J^unif)`.
//!
//! An absolute EVD `J* − J(π̂)` (Levine et al. 2011; [`expected_value_difference`]) depends on
//! the reward's scale and on how much a policy can matter at all: 0.001 is excellent on a
//! model where the best policy beats the uniformly random one by 10, and worthless where it
//! beats it by 0.001. Dividing by `J* − J^unif` (both under the model's own reward and start
//! distribution, over its horizon when it has one) gives 0 for an optimal policy and 1 for a
//! policy no better than uniform (above 1 for worse); it is undefined when every policy of the
//! model is as good as the uniform one (`J* = J^unif`).
//!
//! [`expected_value_difference`]: super::expected_value_difference
//!
//! ```
//! use apprentice::mdp::{Mdp, Rewards};
//! use apprentice::measure::normalised_evd;
//! // One state, two self-loops with rewards 0 and 1, γ = 1/2: J* = 1/(1−γ) = 2 and the
//! // uniform policy earns 1/2 per step, J^unif = 1; an EVD of 0.25 is a quarter of the gap.
//! let mdp = Mdp::builder(1, 2).transition(0, 0, 0, 1.0).transition(0, 1, 0, 1.0)
//!     .rewards(Rewards::PerRow(vec![0.0, 1.0])).discount(0.5).build()?;
//! let n = normalised_evd(&mdp, 0.25)?;
//! assert!((n.optimal - 2.0).abs() < 1e-12 && (n.uniform - 1.0).abs() < 1e-12);
//! assert!((n.value - 0.25).abs() < 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::metrics::{optimal_values, policy_values};
use crate::error::{ensure_finite, Error, Result};
use crate::mdp::{Mdp, Policy};

/// A normalised EVD with the returns it is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalisedEvd {
    /// `evd / (J* − J^unif)`.
    pub value: f64,
    /// `J* = ρᵀV*` under the model's reward.
    pub optimal: f64,
    /// `J^unif`, the return of the uniformly random policy.
    pub uniform: f64,
}

/// `evd / (J* − J^unif)` on `mdp` (module docs). Cost: one optimal solve and one policy
/// evaluation.
///
/// Errors: a non-finite `evd`; a model where `J* − J^unif` is not above the rounding of the
/// two returns (every policy is as good as uniform, so the ratio is undefined); the errors of
/// the solves.
pub fn normalised_evd(mdp: &Mdp, evd: f64) -> Result<NormalisedEvd> {
    ensure_finite(&[evd], "the EVD to normalise")?;
    let opt = optimal_values(mdp)?;
    let unif = policy_values(mdp, &Policy::uniform(mdp))?;
    let (optimal, uniform) = (opt.objective(mdp), unif.objective(mdp));
    ensure_finite(&[optimal, uniform], "returns J* and J^unif")?;
    let spread = optimal - uniform;
    let noise = opt.bound + unif.bound + 4.0 * f64::EPSILON * optimal.abs().max(uniform.abs());
    if spread <= noise {
        return Err(Error::Unsupported(format!(
            "the normalised EVD is undefined: the optimal return {optimal} equals the uniform \
             policy's {uniform} (within {noise:.1e})"
        )));
    }
    Ok(NormalisedEvd {
        value: evd / spread,
        optimal,
        uniform,
    })
}
