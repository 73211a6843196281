//! Limited-memory BFGS for maximisation, with a steepest-ascent fallback.
//!
//! **Update.** With iterate `x_k`, gradient `g_k = ∇f(x_k)` and the last `m` pairs
//! `s_i = x_{i+1} − x_i`, `y_i = g_i − g_{i+1}` (so that `s_iᵀy_i > 0` on concave parts), the
//! two-loop recursion computes `d_k = H_k g_k`, where `H_k` is the BFGS inverse-Hessian
//! approximation of `−∇²f` started from `γ_k I`, `γ_k = s_{k−1}ᵀy_{k−1}/y_{k−1}ᵀy_{k−1}`. A
//! strong-Wolfe line search picks `α_k` and `x_{k+1} = x_k + α_k d_k`. A pair is stored only
//! if `sᵀy > 10⁻¹²·‖s‖‖y‖`, which keeps `H_k` positive definite, so `d_k` is an ascent
//! direction (`g_kᵀd_k > 0`).
//!
//! **Fallback.** If `g_kᵀd_k ≤ 0` or the line search fails, the memory is cleared and a
//! steepest-ascent step `d = g_k` with Armijo backtracking is tried (counted in
//! [`Maximum::fallback_steps`]). If that also fails, the run stops with
//! [`OptimTermination::NoProgress`]: at such a point the objective cannot be increased at the
//! working precision. With `memory = 0` every step is a steepest-ascent step
//! ([`Method::GradientAscent`]).
//!
//! **Stopping.** On `‖∇f(x)‖₂ ≤ gradient_tolerance`, after `max_iterations` iterations, or
//! after `max_evaluations` objective evaluations; the reason and the final gradient norm are
//! reported, never hidden. A non-finite value or gradient is an [`Error::NonFinite`].
//!
//! **Reference.** Liu & Nocedal, "On the limited memory BFGS method for large scale
//! optimization", Math. Programming 45 (1989); Nocedal & Wright, *Numerical Optimization*
//! (2006), §7.2. Cost: one objective evaluation per line-search trial (usually one per
//! iteration) plus `O(m n)` per iteration. Guarantee (`proofs/lbfgs.md`): the objective
//! values of the iterates never decrease (beyond 16 ulps of rounding noise, see below), and
//! for a smooth strongly concave objective the iterates converge to the maximiser.
//!
//! **Near the maximum** the predicted increase `c₁α∇f·d` falls below the rounding noise of
//! `f` once `‖∇f‖ ≲ √(ε|f|)`; from there a step is accepted if `f` stays within 16 ulps and the
//! curvature condition holds (approximate Wolfe conditions, Hager & Zhang 2005), so tighter
//! gradient tolerances remain reachable.
//!
//! ```
//! use apprentice::optim::{Lbfgs, OptimTermination};
//! // f(x) = −(x₀ − 1)² − 10(x₁ + 2)²: the maximiser is (1, −2).
//! let max = Lbfgs::default().with_gradient_tolerance(1e-10).maximise(
//!     |x, g| {
//!         g[0] = -2.0 * (x[0] - 1.0);
//!         g[1] = -20.0 * (x[1] + 2.0);
//!         Ok(-(x[0] - 1.0).powi(2) - 10.0 * (x[1] + 2.0).powi(2))
//!     },
//!     vec![0.0, 0.0],
//! )?;
//! assert_eq!(max.termination, OptimTermination::GradientTolerance);
//! assert!((max.x[0] - 1.0).abs() < 1e-9 && (max.x[1] + 2.0).abs() < 1e-9);
//! # Ok::<(), apprentice::Error>(())
//! ```

use std::cell::Cell;
use std::collections::VecDeque;

use super::line_search::{backtracking, strong_wolfe, Trial};
use crate::error::{ensure_finite, Error, Result};
use crate::numeric::dot;

/// Settings of the optimiser (see the module docs): `Lbfgs::default().with_memory(5)...`,
/// checked by [`Lbfgs::check`] at the start of [`Lbfgs::maximise`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Lbfgs {
    /// Number of stored correction pairs `m`; 0 gives plain gradient ascent. Default 10.
    pub memory: usize,
    /// Stop when `‖∇f‖₂` is at most this. Default `1e-6`.
    pub gradient_tolerance: f64,
    /// Iteration limit (≥ 1). Default 1000.
    pub max_iterations: usize,
    /// Objective-evaluation limit (≥ 1). Default 20 000.
    pub max_evaluations: usize,
}

impl Default for Lbfgs {
    fn default() -> Self {
        Lbfgs {
            memory: 10,
            gradient_tolerance: 1e-6,
            max_iterations: 1000,
            max_evaluations: 20_000,
        }
    }
}

/// Which update the run used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// L-BFGS steps (with steepest-ascent fallback steps when needed).
    Lbfgs,
    /// Steepest ascent with Armijo backtracking only (`memory = 0`).
    GradientAscent,
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OptimTermination {
    /// `‖∇f‖₂ ≤ gradient_tolerance`.
    GradientTolerance,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The evaluation limit was reached first.
    MaxEvaluations,
    /// Neither the quasi-Newton step nor a backtracked gradient step increased `f`.
    NoProgress,
}

impl OptimTermination {
    /// Short name for reports and output files.
    pub fn as_str(self) -> &'static str {
        match self {
            OptimTermination::GradientTolerance => "gradient-tolerance",
            OptimTermination::MaxIterations => "max-iterations",
            OptimTermination::MaxEvaluations => "max-evaluations",
            OptimTermination::NoProgress => "no-progress",
        }
    }

    /// Whether the gradient-norm criterion was met.
    pub fn converged(self) -> bool {
        self == OptimTermination::GradientTolerance
    }
}

/// Result of [`Lbfgs::maximise`]: the best point found and how the run went.
#[derive(Debug, Clone, PartialEq)]
pub struct Maximum {
    /// The final iterate.
    pub x: Vec<f64>,
    /// `f(x)`.
    pub value: f64,
    /// `∇f(x)`.
    pub gradient: Vec<f64>,
    /// `‖∇f(x)‖₂`.
    pub gradient_norm: f64,
    /// Iterations (accepted steps).
    pub iterations: usize,
    /// Objective evaluations, line-search trials included.
    pub evaluations: usize,
    /// Steps taken by the steepest-ascent fallback.
    pub fallback_steps: usize,
    /// `f` at the start and after every iteration (non-decreasing up to 16 ulps of `|f|`).
    pub trace: Vec<f64>,
    /// Why the run stopped.
    pub termination: OptimTermination,
    /// Which update was used.
    pub method: Method,
}

impl Lbfgs {
    /// Sets the memory `m` (0 = gradient ascent).
    pub fn with_memory(mut self, m: usize) -> Self {
        self.memory = m;
        self
    }

    /// Sets the gradient-norm tolerance.
    pub fn with_gradient_tolerance(mut self, tol: f64) -> Self {
        self.gradient_tolerance = tol;
        self
    }

    /// Sets the iteration limit.
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Sets the evaluation limit.
    pub fn with_max_evaluations(mut self, n: usize) -> Self {
        self.max_evaluations = n;
        self
    }

    /// Checks the settings.
    pub fn check(&self) -> Result<()> {
        crate::error::check_non_negative_finite("gradient_tolerance", self.gradient_tolerance)?;
        if self.max_iterations == 0 {
            return Err(Error::setting("max_iterations", "must be at least 1"));
        }
        if self.max_evaluations == 0 {
            return Err(Error::setting("max_evaluations", "must be at least 1"));
        }
        Ok(())
    }

    /// Maximises `f` from `x0`. `objective(x, grad)` returns `f(x)` and writes `∇f(x)` into
    /// `grad` (same length as `x`); an error it returns stops the run and is passed on.
    pub fn maximise<F>(&self, mut objective: F, x0: Vec<f64>) -> Result<Maximum>
    where
        F: FnMut(&[f64], &mut [f64]) -> Result<f64>,
    {
        self.check()?;
        ensure_finite(&x0, "optimiser starting point")?;
        let evaluations = Cell::new(0usize);
        let mut eval = |x: &[f64], g: &mut [f64]| -> Result<f64> {
            evaluations.set(evaluations.get() + 1);
            let v = objective(x, g)?;
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    context: format!("objective value {v} at evaluation {}", evaluations.get()),
                });
            }
            ensure_finite(g, "objective gradient")?;
            Ok(v)
        };

        let mut gradient = vec![0.0; x0.len()];
        let mut value = eval(&x0, &mut gradient)?;
        let mut x = x0;
        let mut pairs: VecDeque<(Vec<f64>, Vec<f64>, f64)> = VecDeque::new();
        let mut trace = vec![value];
        let mut fallback_steps = 0;
        let mut iterations = 0;
        let mut last_ascent: Option<(f64, f64)> = None;
        let method = if self.memory == 0 {
            Method::GradientAscent
        } else {
            Method::Lbfgs
        };

        let termination = loop {
            let gnorm = norm(&gradient);
            if gnorm <= self.gradient_tolerance {
                break OptimTermination::GradientTolerance;
            }
            if iterations >= self.max_iterations {
                break OptimTermination::MaxIterations;
            }
            if evaluations.get() >= self.max_evaluations {
                break OptimTermination::MaxEvaluations;
            }
            let mut step: Option<Trial> = None;
            if !pairs.is_empty() {
                let d = two_loop(&gradient, &pairs);
                let slope = dot(&gradient, &d);
                if slope > 0.0 && slope.is_finite() {
                    step = strong_wolfe(&mut eval, &x, value, slope, &d, 1.0)?;
                }
            }
            if step.is_none() {
                // First iteration, or the quasi-Newton step failed: a steepest-ascent step. Its
                // first trial length follows the last gradient step's (α g·d kept equal,
                // Nocedal & Wright §3.5), or has unit length at the start.
                if !pairs.is_empty() {
                    fallback_steps += 1;
                    pairs.clear();
                }
                let slope = gnorm * gnorm;
                let alpha0 = match last_ascent {
                    Some((alpha, last_slope)) => alpha * last_slope / slope,
                    None => 1.0 / gnorm,
                };
                step = match strong_wolfe(&mut eval, &x, value, slope, &gradient, alpha0)? {
                    Some(t) => Some(t),
                    None => backtracking(&mut eval, &x, value, slope, &gradient, 1.0 / gnorm)?,
                };
                last_ascent = step.as_ref().map(|t| (t.alpha, slope));
            }
            let Some(trial) = step else {
                break OptimTermination::NoProgress;
            };
            if self.memory > 0 {
                let s: Vec<f64> = trial.x.iter().zip(&x).map(|(a, b)| a - b).collect();
                let y: Vec<f64> = gradient
                    .iter()
                    .zip(&trial.gradient)
                    .map(|(a, b)| a - b)
                    .collect();
                let sy = dot(&s, &y);
                if sy > 1e-12 * norm(&s) * norm(&y) {
                    if pairs.len() == self.memory {
                        pairs.pop_front();
                    }
                    pairs.push_back((s, y, 1.0 / sy));
                }
            }
            x = trial.x;
            value = trial.value;
            gradient = trial.gradient;
            trace.push(value);
            iterations += 1;
        };
        Ok(Maximum {
            gradient_norm: norm(&gradient),
            x,
            value,
            gradient,
            iterations,
            evaluations: evaluations.get(),
            fallback_steps,
            trace,
            termination,
            method,
        })
    }
}

fn norm(v: &[f64]) -> f64 {
    dot(v, v).sqrt()
}

/// Two-loop recursion: `H g` for the L-BFGS inverse-Hessian approximation `H` built from the
/// stored pairs `(s, y, 1/sᵀy)`, oldest first.
fn two_loop(g: &[f64], pairs: &VecDeque<(Vec<f64>, Vec<f64>, f64)>) -> Vec<f64> {
    let mut q = g.to_vec();
    let mut alphas = vec![0.0; pairs.len()];
    for (i, (s, y, rho)) in pairs.iter().enumerate().rev() {
        let a = rho * dot(s, &q);
        alphas[i] = a;
        q.iter_mut().zip(y).for_each(|(qj, yj)| *qj -= a * yj);
    }
    let (s, y, _) = pairs.back().expect("two_loop needs at least one pair");
    let gamma = dot(s, y) / dot(y, y);
    q.iter_mut().for_each(|qj| *qj *= gamma);
    for (i, (s, y, rho)) in pairs.iter().enumerate() {
        let b = rho * dot(y, &q);
        let a = alphas[i];
        q.iter_mut().zip(s).for_each(|(qj, sj)| *qj += (a - b) * sj);
    }
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// f(x) = bᵀx − ½xᵀAx for symmetric positive definite A: maximiser A⁻¹b.
    fn quadratic(a: &[Vec<f64>], b: &[f64], x: &[f64], g: &mut [f64]) -> f64 {
        let n = b.len();
        let mut v = 0.0;
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| a[i][j] * x[j]).sum();
            g[i] = b[i] - ax;
            v += b[i] * x[i] - 0.5 * x[i] * ax;
        }
        v
    }

    /// A = [[3, 1], [1, 2]], b = (1, 1): A⁻¹ = (1/5)[[2, −1], [−1, 3]], so x* = (1/5, 2/5).
    #[test]
    fn quadratic_maximiser_by_hand() {
        let a = vec![vec![3.0, 1.0], vec![1.0, 2.0]];
        let b = [1.0, 1.0];
        for memory in [0, 1, 10] {
            let max = Lbfgs::default()
                .with_memory(memory)
                .with_gradient_tolerance(1e-11)
                .maximise(|x, g| Ok(quadratic(&a, &b, x, g)), vec![5.0, -3.0])
                .unwrap();
            assert!(max.termination.converged(), "memory {memory}: {max:?}");
            assert!((max.x[0] - 0.2).abs() < 1e-10 && (max.x[1] - 0.4).abs() < 1e-10);
            // f(x*) = ½ bᵀx* = ½ (0.2 + 0.4) = 0.3.
            assert!((max.value - 0.3).abs() < 1e-12);
            let expected = if memory == 0 {
                Method::GradientAscent
            } else {
                Method::Lbfgs
            };
            assert_eq!(max.method, expected);
        }
    }

    /// The negated Rosenbrock function has its unique maximiser at (1, 1) (a sum of squares
    /// that vanishes only there); the classic start (−1.2, 1) needs curvature information.
    #[test]
    fn rosenbrock_from_the_classic_start() {
        let max = Lbfgs::default()
            .with_gradient_tolerance(1e-9)
            .maximise(
                |x, g| {
                    let (a, b) = (1.0 - x[0], x[1] - x[0] * x[0]);
                    g[0] = 2.0 * a + 400.0 * b * x[0];
                    g[1] = -200.0 * b;
                    Ok(-(a * a + 100.0 * b * b))
                },
                vec![-1.2, 1.0],
            )
            .unwrap();
        assert!(max.termination.converged(), "{:?}", max.termination);
        assert!((max.x[0] - 1.0).abs() < 1e-7 && (max.x[1] - 1.0).abs() < 1e-7);
        assert!(max.iterations < 200, "{} iterations", max.iterations);
    }

    /// f(θ) = θ·p − log Σ exp θ has gradient p − softmax(θ): at the maximum softmax(θ) = p.
    #[test]
    fn log_sum_exp_dual_matches_the_target_distribution() {
        let p = [0.2, 0.3, 0.5];
        let max = Lbfgs::default()
            .with_gradient_tolerance(1e-12)
            .maximise(
                |t, g| {
                    let m = t.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                    let z: f64 = t.iter().map(|v| (v - m).exp()).sum();
                    let lse = m + z.ln();
                    for i in 0..3 {
                        g[i] = p[i] - (t[i] - lse).exp();
                    }
                    Ok((0..3).map(|i| t[i] * p[i]).sum::<f64>() - lse)
                },
                vec![0.0; 3],
            )
            .unwrap();
        let lse = max.x.iter().map(|v| v.exp()).sum::<f64>().ln();
        for (theta, target) in max.x.iter().zip(p) {
            assert!(((theta - lse).exp() - target).abs() < 1e-11);
        }
        // The maximum value is −H(p) (the negative entropy).
        let neg_entropy: f64 = p.iter().map(|q| q * q.ln()).sum();
        assert!((max.value - neg_entropy).abs() < 1e-12);
    }

    #[test]
    fn non_finite_values_and_bad_settings_are_errors() {
        let nan = Lbfgs::default().maximise(|_, _| Ok(f64::NAN), vec![0.0]);
        assert!(matches!(nan, Err(Error::NonFinite { .. })));
        let inf_grad = Lbfgs::default().maximise(
            |_, g| {
                g[0] = f64::INFINITY;
                Ok(0.0)
            },
            vec![0.0],
        );
        assert!(matches!(inf_grad, Err(Error::NonFinite { .. })));
        let start = Lbfgs::default().maximise(|_, _| Ok(0.0), vec![f64::NAN]);
        assert!(matches!(start, Err(Error::NonFinite { .. })));
        let bad = Lbfgs::default()
            .with_gradient_tolerance(-1.0)
            .maximise(|_, _| Ok(0.0), vec![0.0]);
        assert!(matches!(
            bad,
            Err(Error::Setting {
                name: "gradient_tolerance",
                ..
            })
        ));
        let zero = Lbfgs::default()
            .with_max_iterations(0)
            .maximise(|_, _| Ok(0.0), vec![0.0]);
        assert!(matches!(
            zero,
            Err(Error::Setting {
                name: "max_iterations",
                ..
            })
        ));
    }

    /// An unbounded linear objective never meets the gradient test: the iteration limit is
    /// reported, not convergence.
    #[test]
    fn iteration_limit_is_reported() {
        let max = Lbfgs::default()
            .with_max_iterations(7)
            .maximise(
                |x, g| {
                    g[0] = 1.0;
                    Ok(x[0])
                },
                vec![0.0],
            )
            .unwrap();
        assert_eq!(max.termination, OptimTermination::MaxIterations);
        assert_eq!(max.iterations, 7);
        assert!(max.x[0] > 0.0);
    }

    /// A flat objective with a spurious gradient cannot be increased: `NoProgress`.
    #[test]
    fn inconsistent_gradient_stops_without_progress() {
        let max = Lbfgs::default()
            .maximise(
                |_, g| {
                    g[0] = 1.0;
                    Ok(0.0)
                },
                vec![0.0],
            )
            .unwrap();
        assert_eq!(max.termination, OptimTermination::NoProgress);
        assert_eq!(max.iterations, 0);
    }

    proptest! {
        /// Random strongly concave quadratics (A = MᵀM + I, so λ_min(A) ≥ 1): the trace never
        /// decreases beyond rounding noise, and the returned point has ‖Ax − b‖₂ ≤ tolerance (recomputed here), hence
        /// ‖x − x*‖₂ ≤ tolerance/λ_min ≤ tolerance.
        #[test]
        fn concave_quadratics(n in 1usize..8, entries in proptest::collection::vec(-2.0f64..2.0, 80)) {
            let m: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| entries[i * n + j]).collect()).collect();
            let a: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|j| {
                (0..n).map(|k| m[k][i] * m[k][j]).sum::<f64>() + if i == j { 1.0 } else { 0.0 }
            }).collect()).collect();
            let b: Vec<f64> = (0..n).map(|i| entries[64 + i]).collect();
            let max = Lbfgs::default().with_gradient_tolerance(1e-9)
                .maximise(|x, g| Ok(quadratic(&a, &b, x, g)), vec![0.0; n]).unwrap();
            prop_assert!(max.termination.converged());
            prop_assert!(max.trace.windows(2).all(|w| w[1] >= w[0] - 16.0 * f64::EPSILON * w[0].abs()));
            let residual: f64 = (0..n).map(|i| {
                let ax: f64 = (0..n).map(|j| a[i][j] * max.x[j]).sum();
                (ax - b[i]).powi(2)
            }).sum::<f64>().sqrt();
            prop_assert!(residual <= 1e-9);
        }
    }
}
