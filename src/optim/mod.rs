//! Smooth unconstrained optimisation for the likelihood-based IRL methods (MaxEnt, MCE, MLIRL).
//!
//! [`Lbfgs`] maximises a differentiable objective `f: ℝⁿ → ℝ` given a closure that returns
//! `f(x)` and writes `∇f(x)`. It is the limited-memory BFGS method (Nocedal 1980; Liu &
//! Nocedal 1989) with a strong-Wolfe line search; when the quasi-Newton direction fails (not an
//! ascent direction, or the line search finds no acceptable step, which can happen on the
//! non-concave MLIRL likelihood) it resets its memory and falls back to a steepest-ascent step
//! with Armijo backtracking. It stops on the Euclidean norm of the gradient and reports that
//! norm, the iteration and evaluation counts and why it stopped. A NaN or infinity from the
//! objective is an error, never convergence. See `proofs/lbfgs.md`.
//!
//! We write our own rather than depend on `argmin`: the method is ~300 lines, the IRL objectives
//! need only this one optimiser, and keeping it here lets errors and diagnostics use the crate's
//! types directly.

pub(crate) mod conic;
pub mod lbfgs;
mod line_search;

pub use lbfgs::{Lbfgs, Maximum, Method, OptimTermination};
