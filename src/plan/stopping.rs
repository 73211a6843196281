//! The stopping decision of the iterative solvers, in one place: the certified bound reached
//! the tolerance, the observer asked to stop, the iteration limit was hit (reported, never
//! silent), or the bound stalled above the tolerance.
//!
//! **Stalls** (`StopControl::check_floor`, used by value iteration, Gauss–Seidel and modified
//! policy iteration): a stall is declared only when (a) the bound has not improved for
//! [`STALL_ITERATIONS`] iterations *and* (b) the residual statistic the bound is built from is
//! at or below the level that floating-point rounding alone can sustain, `F = κ·e/(1−γ)` with
//! `e` the rounding allowance of one backup (κ = 2 for the sup-norm of `Δ`, 4 for its span).
//! Above `F` the computed residual provably keeps contracting (`‖Δ̃_{k+1}‖ ≤ γ‖Δ̃_k‖ + κe`,
//! `proofs/value_iteration_error.md` §"Stalls"), so a bound that is merely non-monotone —
//! Gauss–Seidel's sup-norm change on slow chains — is never read as a floor. A stall is
//! reported as [`Termination::Stalled`] with the (valid, larger) bound, not as an error.
//!
//! The soft solver (`plan::soft`) has its own provable stall tests (an a-priori floor and an
//! exact cycle of iterates; `proofs/soft_value_iteration.md`).

use std::ops::ControlFlow;

use super::Termination;

/// Iterations without any decrease of the bound after which a solver reports a stall.
pub const STALL_ITERATIONS: usize = 200;

/// Tracks one solver run; call [`StopControl::check_floor`] once per iteration.
#[derive(Debug, Clone)]
pub(crate) struct StopControl {
    tolerance: f64,
    max_iterations: Option<usize>,
    best: f64,
    since_best: usize,
}

impl StopControl {
    pub(crate) fn new(tolerance: f64, max_iterations: Option<usize>) -> Self {
        StopControl {
            tolerance,
            max_iterations,
            best: f64::INFINITY,
            since_best: 0,
        }
    }

    /// After iteration `k` with certified `bound`, the residual statistic `residual` the bound
    /// was computed from, and `floor` — the largest residual rounding alone can sustain (see
    /// the module docs): why to stop, or `None` to go on. A stall needs both
    /// [`STALL_ITERATIONS`] iterations without a better bound and `residual ≤ floor`; it is
    /// reported as [`Termination::Stalled`].
    pub(crate) fn check_floor(
        &mut self,
        k: usize,
        bound: f64,
        residual: f64,
        floor: f64,
        flow: ControlFlow<()>,
    ) -> Option<Termination> {
        if bound <= self.tolerance {
            return Some(Termination::Converged);
        }
        if flow.is_break() {
            return Some(Termination::Stopped);
        }
        if self.max_iterations.is_some_and(|m| k >= m) {
            return Some(Termination::MaxIterations);
        }
        if bound < self.best {
            self.best = bound;
            self.since_best = 0;
        } else {
            self.since_best += 1;
            if self.since_best >= STALL_ITERATIONS && residual <= floor {
                return Some(Termination::Stalled);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each reason is reported in priority order: tolerance reached, observer stop, iteration
    /// limit (checked in this order whatever the residual).
    #[test]
    fn reasons_in_priority_order() {
        let go = ControlFlow::Continue(());
        let mut s = StopControl::new(1e-3, Some(5));
        assert_eq!(
            s.check_floor(5, 1e-4, 1.0, 1.0, ControlFlow::Break(())),
            Some(Termination::Converged)
        );
        assert_eq!(
            s.check_floor(5, 1.0, 1.0, 1.0, ControlFlow::Break(())),
            Some(Termination::Stopped)
        );
        assert_eq!(
            s.check_floor(5, 1.0, 1.0, 1.0, go),
            Some(Termination::MaxIterations)
        );
        assert_eq!(s.check_floor(4, 1.0, 1.0, 1.0, go), None);
    }

    /// With the floor rule, a bound that does not improve is a stall only once the residual is
    /// at or below the rounding floor; above it the solver goes on however long it stalls.
    #[test]
    fn stall_needs_the_residual_at_the_floor() {
        let go = ControlFlow::Continue(());
        let mut s = StopControl::new(1e-3, None);
        for k in 1..=10 * STALL_ITERATIONS {
            // residual 1.0 far above floor 1e-9: never a stall.
            assert_eq!(s.check_floor(k, 1.0, 1.0, 1e-9, go), None);
        }
        // Now at the floor: the count of non-improving iterations already exceeds the limit.
        assert_eq!(
            s.check_floor(10 * STALL_ITERATIONS + 1, 1.0, 1e-9, 1e-9, go),
            Some(Termination::Stalled)
        );
        // An improving bound resets the count even at the floor.
        let mut s = StopControl::new(1e-3, None);
        for k in 1..=STALL_ITERATIONS + 5 {
            let b = 1.0 / k as f64 + 0.01;
            assert_eq!(s.check_floor(k, b, 0.0, 1.0, go), None);
        }
        assert_eq!(
            s.check_floor(1, 1e-4, 1.0, 0.0, go),
            Some(Termination::Converged)
        );
    }
}
