//! Exact policy evaluation: solve `(I − γP_π) V = r_π` (docs/theory.md §0), and `Q^π` from `V^π`.
//!
//! The solve is a faer sparse LU on small or local models and BiCGSTAB otherwise
//! ([`LinearSolver::Auto`]); either way the true residual `δ = ‖T_π V − V‖∞` is computed at the
//! returned `V` and driven below `1e-12·R_max`, and the bound `‖V − V^π‖∞ ≤ δ/(1−γ)` (plus a
//! rounding allowance) is always reported (`proofs/policy_evaluation.md`).
//! Cost: LU O(fill-in); Krylov O(nnz(P_π)) per iteration, typically 20–60 iterations.
//!
//! ```
//! use apprentice::mdp::{Mdp, Policy, Rewards};
//! use apprentice::plan::evaluate_policy;
//! // Two absorbing states with rewards 1 and 0, γ = 0.9: V = (10, 0).
//! let mdp = Mdp::builder(2, 1).transition(0, 0, 0, 1.0).transition(1, 0, 1, 1.0)
//!     .rewards(Rewards::PerState(vec![1.0, 0.0])).discount(0.9).build()?;
//! let ev = evaluate_policy(&mdp, &Policy::Deterministic(vec![0, 0]))?;
//! assert!((ev.values[0] - 10.0).abs() <= ev.bound + 1e-12);
//! assert!(ev.bound < 1e-9);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::certificate::backup_error;
use super::linear::{solve_discounted, LinearSolver};
use crate::error::Result;
use crate::mdp::{Mdp, Policy};
use crate::numeric::sup_norm;

/// Settings of policy evaluation: `PolicyEvaluation::default().with_solver(LinearSolver::Lu)`,
/// checked by [`PolicyEvaluation::check`] at the start of [`PolicyEvaluation::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct PolicyEvaluation {
    /// Linear solver (default: automatic choice).
    pub solver: LinearSolver,
    /// Target for the residual `‖T_π V − V‖∞`, relative to `max(R_max, 1)`; default 1e-12.
    pub relative_residual: f64,
}

impl Default for PolicyEvaluation {
    fn default() -> Self {
        PolicyEvaluation {
            solver: LinearSolver::Auto,
            relative_residual: 1e-12,
        }
    }
}

/// `V^π` with its evidence.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Evaluation {
    /// The computed `V ≈ V^π`.
    pub values: Vec<f64>,
    /// Proven `‖values − V^π‖∞ ≤ bound`.
    pub bound: f64,
    /// `‖T_π V − V‖∞` at the returned values.
    pub residual: f64,
    /// Engine used.
    pub solver: LinearSolver,
    /// Krylov iterations and polishing sweeps (0 for a clean LU solve).
    pub iterations: usize,
}

impl PolicyEvaluation {
    /// Sets the linear solver.
    pub fn with_solver(mut self, solver: LinearSolver) -> Self {
        self.solver = solver;
        self
    }
    /// Sets the target residual, relative to `max(R_max, 1)`.
    pub fn with_relative_residual(mut self, relative_residual: f64) -> Self {
        self.relative_residual = relative_residual;
        self
    }

    /// Checks the settings: a positive finite `relative_residual`. The error names the field.
    pub fn check(&self) -> Result<()> {
        super::check_tolerance("relative_residual", self.relative_residual)
    }

    /// Evaluates `policy` on the discounted model.
    pub fn solve(&self, mdp: &Mdp, policy: &Policy) -> Result<Evaluation> {
        self.check()?;
        super::require_discounted(mdp, "policy evaluation")?;
        policy.check(mdp)?;
        let g = mdp.discount();
        let p = policy.transition_matrix(mdp);
        let r = policy.reward_vector(mdp);
        let target = self.relative_residual * mdp.reward_scale().max(1.0);
        let (values, rep) = solve_discounted(&p, g, &r, self.solver, target)?;
        // Rows of P_π mix up to A(s) model rows: count their products, plus A(s) reward terms.
        let terms = p
            .symbolic()
            .row_ptr()
            .windows(2)
            .map(|w| (w[1] - w[0]) as usize)
            .max()
            .unwrap_or(0)
            + mdp.max_actions();
        let bound = (rep.residual + backup_error(mdp, terms, sup_norm(&values))) / (1.0 - g);
        Ok(Evaluation {
            values,
            bound,
            residual: rep.residual,
            solver: rep.solver,
            iterations: rep.iterations,
        })
    }
}

/// [`PolicyEvaluation::solve`] with default settings.
pub fn evaluate_policy(mdp: &Mdp, policy: &Policy) -> Result<Evaluation> {
    PolicyEvaluation::default().solve(mdp, policy)
}

/// `Q(s,a) = r(s,a) + γ Σ_{s'} P(s'|s,a) V(s')` for every row.
pub fn q_from_v(mdp: &Mdp, v: &[f64]) -> Vec<f64> {
    super::bellman::q_values(mdp, v)
}
