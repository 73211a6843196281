//! The L2 penalty `(λ/2)‖θ‖²` of the likelihood-based fits (MaxEnt, MCE IRL, MLIRL). On
//! sampled demonstrations their likelihoods often have no finite maximiser (the counts are not
//! exactly achievable, or the expert is deterministic); a small `λ > 0` makes the maximiser
//! unique and finite. `λ = 0` leaves the objective unchanged. Also the two range checks the
//! probabilistic methods' settings share ([`check_positive`], [`check_non_negative`]).

use crate::error::{Error, Result};
use crate::numeric::dot;

/// Checks `λ`: a finite number ≥ 0.
pub(crate) fn check_l2(l2: f64) -> Result<()> {
    if l2.is_finite() && l2 >= 0.0 {
        Ok(())
    } else {
        Err(Error::setting(
            "l2",
            format!("must be a finite number ≥ 0, got {l2}"),
        ))
    }
}

/// Checks a setting that must be a positive finite number.
pub(crate) fn check_positive(name: &'static str, x: f64) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(Error::setting(
            name,
            format!("must be a positive finite number, got {x}"),
        ))
    }
}

/// Checks a setting that must be finite and non-negative.
pub(crate) fn check_non_negative(name: &'static str, x: f64) -> Result<()> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        Err(Error::setting(
            name,
            format!("must be finite and non-negative, got {x}"),
        ))
    }
}

/// Penalises an objective at `θ`: returns `value − (λ/2)‖θ‖²` and subtracts `λθ` from
/// `gradient` in place.
pub(crate) fn penalise(l2: f64, theta: &[f64], value: f64, gradient: &mut [f64]) -> f64 {
    for (g, t) in gradient.iter_mut().zip(theta) {
        *g -= l2 * t;
    }
    value - 0.5 * l2 * dot(theta, theta)
}

/// The penalised log-linear dual shared by MaxEnt and MCE IRL:
/// `θ·f̃ − log Z(θ) − (λ/2)‖θ‖²` and its gradient `f̃ − μ_θ − λθ`.
pub(crate) fn log_linear_dual(
    l2: f64,
    target: &[f64],
    theta: &[f64],
    log_partition: f64,
    expected_features: &[f64],
) -> (f64, Vec<f64>) {
    let mut gradient: Vec<f64> = target
        .iter()
        .zip(expected_features)
        .map(|(f, m)| f - m)
        .collect();
    let objective = penalise(l2, theta, dot(theta, target) - log_partition, &mut gradient);
    (objective, gradient)
}
