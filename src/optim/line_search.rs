//! Line searches along an ascent direction `d` (slope `∇f(x)·d > 0`) for [`super::Lbfgs`].
//!
//! With `φ(α) = f(x + αd)`:
//! - **strong Wolfe** (for quasi-Newton steps): sufficient increase
//!   `φ(α) ≥ φ(0) + c₁ α φ'(0)` and curvature `|φ'(α)| ≤ c₂ φ'(0)`, found by bracketing and
//!   zooming (Nocedal & Wright 2006, Algorithms 3.5–3.6, written for maximisation). The
//!   curvature condition guarantees `sᵀy > 0` for the BFGS pair, so the inverse-Hessian
//!   approximation stays positive definite.
//! - **Armijo backtracking** (for the steepest-ascent fallback): halve `α` until sufficient
//!   increase holds.

use crate::error::Result;
use crate::numeric::dot;

/// Sufficient-increase constant `c₁`.
const C1: f64 = 1e-4;
/// Curvature constant `c₂` (the usual quasi-Newton choice).
const C2: f64 = 0.9;
/// Trial steps allowed in each phase (bracketing, zooming, backtracking).
const MAX_TRIALS: usize = 40;
/// Relative size of rounding noise in objective values (16 ulps).
pub(crate) const NOISE: f64 = 16.0 * f64::EPSILON;

/// Sufficient increase, or — near a maximum, where the predicted increase `c₁αφ'(0)` is below
/// the rounding noise of `f` (16 ulps of `|f|`) — a value within that noise of `f(x)`. The
/// second form lets the curvature condition keep shrinking the gradient once values no longer
/// resolve progress (the "approximate Wolfe" conditions of Hager & Zhang 2005), so a gradient
/// tolerance below `√(ε|f|)` is still reachable; the price is that such a step may lower `f`
/// by at most the rounding noise.
fn acceptable(f0: f64, slope0: f64, alpha: f64, value: f64) -> bool {
    let noise = NOISE * f0.abs();
    value >= f0 + C1 * alpha * slope0 || (C1 * alpha * slope0 <= noise && value >= f0 - noise)
}

/// A trial point of a line search: the point, its value and gradient.
pub(crate) struct Trial {
    pub alpha: f64,
    pub x: Vec<f64>,
    pub value: f64,
    pub gradient: Vec<f64>,
}

/// Evaluates the objective at `x + α d`, returning the trial and the slope `∇f·d` there.
fn probe<F>(eval: &mut F, x: &[f64], d: &[f64], alpha: f64) -> Result<(Trial, f64)>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<f64>,
{
    let point: Vec<f64> = x.iter().zip(d).map(|(xi, di)| xi + alpha * di).collect();
    let mut gradient = vec![0.0; x.len()];
    let value = eval(&point, &mut gradient)?;
    let slope = dot(&gradient, d);
    Ok((
        Trial {
            alpha,
            x: point,
            value,
            gradient,
        },
        slope,
    ))
}

/// Strong-Wolfe line search from `x` (value `f0`, slope `slope0 > 0` along `d`), first trial
/// step `alpha0`. Returns `None` when no acceptable step is found within the trial budget.
pub(crate) fn strong_wolfe<F>(
    eval: &mut F,
    x: &[f64],
    f0: f64,
    slope0: f64,
    d: &[f64],
    alpha0: f64,
) -> Result<Option<Trial>>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<f64>,
{
    let (mut lo, mut f_lo) = (0.0, f0);
    let mut alpha = alpha0;
    for i in 0..MAX_TRIALS {
        let (trial, slope) = probe(eval, x, d, alpha)?;
        if !acceptable(f0, slope0, alpha, trial.value)
            || (i > 0 && trial.value < f_lo - NOISE * f_lo.abs())
        {
            return zoom(eval, x, f0, slope0, d, (lo, f_lo), alpha);
        }
        if slope.abs() <= C2 * slope0 {
            return Ok(Some(trial));
        }
        if slope < 0.0 {
            // Past the maximum along d, and alpha is the better end (its value exceeds f_lo):
            // zoom in the bracket between alpha and the previous step.
            return zoom(eval, x, f0, slope0, d, (alpha, trial.value), lo);
        }
        lo = alpha;
        f_lo = trial.value;
        alpha *= 2.0;
    }
    Ok(None)
}

/// Zoom in the bracket between `lo` (the end with the better acceptable value, given as
/// `(step, value)`) and `hi`.
fn zoom<F>(
    eval: &mut F,
    x: &[f64],
    f0: f64,
    slope0: f64,
    d: &[f64],
    lo: (f64, f64),
    hi: f64,
) -> Result<Option<Trial>>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<f64>,
{
    let (mut lo, mut f_lo) = lo;
    let mut hi = hi;
    for _ in 0..MAX_TRIALS {
        // Bisection: robust, and the bracket shrinks geometrically.
        let alpha = 0.5 * (lo + hi);
        if (hi - lo).abs() <= f64::EPSILON * lo.abs().max(hi.abs()) {
            break;
        }
        let (trial, slope) = probe(eval, x, d, alpha)?;
        if !acceptable(f0, slope0, alpha, trial.value) || trial.value < f_lo - NOISE * f_lo.abs() {
            hi = alpha;
        } else {
            if slope.abs() <= C2 * slope0 {
                return Ok(Some(trial));
            }
            if slope * (hi - lo) < 0.0 {
                hi = lo;
            }
            lo = alpha;
            f_lo = trial.value;
        }
    }
    Ok(None)
}

/// Armijo backtracking from step `alpha0`: the first halving with sufficient increase.
pub(crate) fn backtracking<F>(
    eval: &mut F,
    x: &[f64],
    f0: f64,
    slope0: f64,
    d: &[f64],
    alpha0: f64,
) -> Result<Option<Trial>>
where
    F: FnMut(&[f64], &mut [f64]) -> Result<f64>,
{
    let mut alpha = alpha0;
    for _ in 0..2 * MAX_TRIALS {
        let (trial, _) = probe(eval, x, d, alpha)?;
        if trial.value >= f0 + C1 * alpha * slope0 && trial.value > f0 {
            return Ok(Some(trial));
        }
        alpha *= 0.5;
    }
    Ok(None)
}
