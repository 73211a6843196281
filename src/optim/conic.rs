//! The crate's one door to its linear and conic solvers (clarabel, and microlp through
//! good_lp): build the problem, solve it, and accept or refuse the answer by one policy.
//!
//! # Acceptance policy
//!
//! Clarabel ends with a status; good_lp reports success for both `Solved` and `AlmostSolved`
//! (clarabel's reduced tolerances), so the raw status is always read here. What is accepted
//! depends only on what the caller does with the answer, stated at each call as an
//! [`Acceptance`]:
//!
//! - [`Acceptance::Solved`] — the answer *is* the result (the LP planner's values and
//!   occupancy, the Ng–Russell reward, LPAL's value and weights): only `Solved` is accepted,
//!   because nothing downstream would notice a less accurate point.
//! - [`Acceptance::Verified`] — every number the caller reports is recomputed from the returned
//!   point independently of the solver's accuracy (Abbeel–Ng's max-margin certificates, the
//!   feasibility gap of an explicit policy's exact occupancy): `AlmostSolved` is accepted too,
//!   which such callers meet near degenerate optima (a point on the boundary of a hull).
//!
//! Every other status (infeasible, unbounded, iteration or time limit, numerical error,
//! insufficient progress) is an [`Error::Solver`] naming the status, the iterations and the
//! residuals. microlp (simplex) reports infeasible and unbounded problems as errors itself and
//! has no "almost" status.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolution, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use good_lp::solvers::clarabel::ClarabelProblem;
use good_lp::{
    clarabel, microlp, Constraint, DualValues, Expression, ProblemVariables, Solution as _,
    SolutionWithDual, SolverModel, Variable,
};

use crate::error::{Error, Num, Result};

/// Which LP solver runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LpBackend {
    /// Clarabel interior point (duals available; fast; ≈1e-9 accuracy).
    #[default]
    Clarabel,
    /// microlp simplex (no duals: the dual LP is solved separately; ≈1e-12 accuracy).
    Microlp,
}

impl LpBackend {
    /// Short lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            LpBackend::Clarabel => "clarabel",
            LpBackend::Microlp => "microlp",
        }
    }
}

impl std::str::FromStr for LpBackend {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "clarabel" => Ok(LpBackend::Clarabel),
            "microlp" => Ok(LpBackend::Microlp),
            _ => Err(Error::setting(
                "backend",
                format!("unknown LP backend {s:?} (expected \"clarabel\" or \"microlp\")"),
            )),
        }
    }
}

/// Which clarabel statuses a caller accepts (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Acceptance {
    /// The answer is used as the result: only `Solved`.
    Solved,
    /// The caller recomputes what it reports from the point: `Solved` or `AlmostSolved`.
    Verified,
}

impl Acceptance {
    fn accepts(self, status: SolverStatus) -> bool {
        match self {
            Acceptance::Solved => status == SolverStatus::Solved,
            Acceptance::Verified => {
                matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved)
            }
        }
    }
    fn describe(self) -> &'static str {
        match self {
            Acceptance::Solved => "only Solved is accepted",
            Acceptance::Verified => "only Solved and AlmostSolved are accepted",
        }
    }
}

/// The acceptance policy applied to a clarabel solution: its iterations, or an
/// [`Error::Solver`] of `method` naming the status.
pub(crate) fn check_solution(
    sol: &DefaultSolution<f64>,
    acceptance: Acceptance,
    method: &'static str,
    what: &str,
) -> Result<u32> {
    if !acceptance.accepts(sol.status) {
        return Err(Error::Solver {
            method,
            reason: format!(
                "{what}: solver status {:?} after {} iterations ({}; primal residual {:e}, dual residual {:e})",
                sol.status,
                sol.iterations,
                acceptance.describe(),
                sol.r_prim,
                sol.r_dual
            ),
        });
    }
    Ok(sol.iterations)
}

/// Clarabel's tolerances and iteration limit as a method's settings expose them.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct ClarabelControl {
    /// Gap and feasibility tolerances (`tol_gap_abs`, `tol_gap_rel`, `tol_feas`); default:
    /// clarabel's 1e-8 gap and good_lp's 1e-9 feasibility.
    pub(crate) tolerance: Option<f64>,
    /// Interior-point iteration limit (default clarabel's 200); hitting it is an error.
    pub(crate) max_iterations: Option<u32>,
}

impl ClarabelControl {
    /// Checks the settings (names `clarabel_tolerance`, `clarabel_max_iterations`).
    pub(crate) fn check(&self) -> Result<()> {
        if let Some(t) = self.tolerance {
            check_positive("clarabel_tolerance", t)?;
        }
        if self.max_iterations == Some(0) {
            return Err(Error::setting(
                "clarabel_max_iterations",
                "must be at least 1",
            ));
        }
        Ok(())
    }

    /// Applies the settings to a good_lp clarabel problem.
    pub(crate) fn apply(&self, pb: &mut ClarabelProblem) {
        let st = pb.settings();
        if let Some(m) = self.max_iterations {
            st.max_iter(m);
        }
        if let Some(t) = self.tolerance {
            st.tol_gap_abs(t).tol_gap_rel(t).tol_feas(t);
        }
    }
}

/// `x` must be positive and finite (the error names `name`).
pub(crate) fn check_positive(name: &'static str, x: f64) -> Result<()> {
    if !(x.is_finite() && x > 0.0) {
        return Err(Error::setting(
            name,
            format!("must be a positive finite number, got {}", Num(x)),
        ));
    }
    Ok(())
}

/// Whether the objective is maximised or minimised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Sense {
    Maximise,
    Minimise,
}

/// A linear program as good_lp builds it.
pub(crate) struct Lp {
    pub(crate) vars: ProblemVariables,
    pub(crate) sense: Sense,
    pub(crate) objective: Expression,
    pub(crate) constraints: Vec<Constraint>,
}

/// What [`solve_lp`] returns.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LpRun {
    /// The values of the requested variables, in order.
    pub(crate) values: Vec<f64>,
    /// With clarabel and duals requested: the dual of every constraint, in order.
    pub(crate) duals: Option<Vec<f64>>,
    /// The raw status (`"Solved"` for clarabel, `"Optimal"` for microlp).
    pub(crate) status: String,
    /// Interior-point iterations (0 for microlp, which does not report them).
    pub(crate) iterations: u32,
}

/// How an LP is solved: the backend, clarabel's settings, the acceptance policy and the method
/// named in errors.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LpSolver {
    pub(crate) backend: LpBackend,
    pub(crate) control: ClarabelControl,
    pub(crate) acceptance: Acceptance,
    pub(crate) method: &'static str,
}

/// Solves `lp` (returning the values of `wanted`, and with `duals` the constraints' duals when
/// the backend has them) under the acceptance policy; errors are [`Error::Solver`] of the
/// solver's method prefixed by `what`.
pub(crate) fn solve_lp(
    lp: Lp,
    wanted: &[Variable],
    duals: bool,
    solver: LpSolver,
    what: &str,
) -> Result<LpRun> {
    let LpSolver {
        backend,
        control,
        acceptance,
        method,
    } = solver;
    let fail = |e: good_lp::ResolutionError| Error::Solver {
        method,
        reason: format!("{what}: {e}"),
    };
    let Lp {
        vars,
        sense,
        objective,
        constraints,
    } = lp;
    match backend {
        LpBackend::Clarabel => {
            let mut pb = match sense {
                Sense::Maximise => vars.maximise(objective),
                Sense::Minimise => vars.minimise(objective),
            }
            .using(clarabel);
            control.apply(&mut pb);
            let refs: Vec<_> = constraints
                .into_iter()
                .map(|c| pb.add_constraint(c))
                .collect();
            let mut sol = pb.solve().map_err(fail)?;
            let iterations = check_solution(sol.inner(), acceptance, method, what)?;
            let values = wanted.iter().map(|&v| sol.value(v)).collect();
            let duals = duals.then(|| {
                let d = sol.compute_dual();
                refs.into_iter().map(|c| d.dual(c)).collect()
            });
            Ok(LpRun {
                values,
                duals,
                status: "Solved".into(),
                iterations,
            })
        }
        LpBackend::Microlp => {
            let mut pb = match sense {
                Sense::Maximise => vars.maximise(objective),
                Sense::Minimise => vars.minimise(objective),
            }
            .using(microlp);
            for c in constraints {
                pb.add_constraint(c);
            }
            let sol = pb.solve().map_err(fail)?;
            Ok(LpRun {
                values: wanted.iter().map(|&v| sol.value(v)).collect(),
                duals: None,
                status: "Optimal".into(),
                iterations: 0,
            })
        }
    }
}

/// A conic program in clarabel's form `min ½xᵀPx + qᵀx` subject to `Ax + s = b`, `s ∈ K`.
pub(crate) struct Conic<'a> {
    pub(crate) p: &'a CscMatrix<f64>,
    pub(crate) q: &'a [f64],
    pub(crate) a: &'a CscMatrix<f64>,
    pub(crate) b: &'a [f64],
    pub(crate) cones: &'a [SupportedConeT<f64>],
}

/// Solves a conic program with clarabel at gap and feasibility tolerance `tol`, under the
/// acceptance policy: the primal `x`, the dual `z` (both checked finite) and the iterations.
pub(crate) fn solve_conic(
    problem: Conic<'_>,
    tol: f64,
    acceptance: Acceptance,
    method: &'static str,
    what: &str,
) -> Result<(Vec<f64>, Vec<f64>, u32)> {
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(tol)
        .tol_gap_rel(tol)
        .tol_feas(tol)
        .build()
        .map_err(|e| Error::Solver {
            method,
            reason: format!("clarabel settings: {e}"),
        })?;
    let mut solver = DefaultSolver::new(
        problem.p,
        problem.q,
        problem.a,
        problem.b,
        problem.cones,
        settings,
    )
    .map_err(|e| Error::Solver {
        method,
        reason: format!("{what}: {e}"),
    })?;
    solver.solve();
    let sol = &solver.solution;
    let iterations = check_solution(sol, acceptance, method, what)?;
    crate::error::ensure_finite(&sol.x, what)?;
    crate::error::ensure_finite(&sol.z, what)?;
    Ok((sol.x.clone(), sol.z.clone(), iterations))
}

#[cfg(test)]
mod tests {
    use super::*;
    use good_lp::{constraint, variable};

    fn solver(backend: LpBackend, acceptance: Acceptance, method: &'static str) -> LpSolver {
        LpSolver {
            backend,
            control: ClarabelControl::default(),
            acceptance,
            method,
        }
    }

    /// `max x + y` subject to `x + 2y ≤ 4`, `3x + y ≤ 6`, `x, y ≥ 0`. By hand: the optimum is
    /// at the vertex where both constraints bind, `x = 8/5`, `y = 6/5`, objective `14/5`
    /// (the other vertices `(0, 2)` and `(2, 0)` give 2).
    fn vertex_lp() -> (Lp, Vec<Variable>) {
        let mut vars = ProblemVariables::new();
        let x = vars.add(variable().min(0.0));
        let y = vars.add(variable().min(0.0));
        let lp = Lp {
            vars,
            sense: Sense::Maximise,
            objective: x + y,
            constraints: vec![
                constraint!(x + 2.0 * y <= 4.0),
                constraint!(3.0 * x + y <= 6.0),
            ],
        };
        (lp, vec![x, y])
    }

    #[test]
    fn feasible_lp_returns_the_optimum_derived_by_hand() {
        for backend in [LpBackend::Clarabel, LpBackend::Microlp] {
            let (lp, v) = vertex_lp();
            let run = solve_lp(
                lp,
                &v,
                true,
                solver(backend, Acceptance::Solved, "test"),
                "vertex",
            )
            .unwrap();
            assert!((run.values[0] - 1.6).abs() < 1e-7, "{run:?}");
            assert!((run.values[1] - 1.2).abs() < 1e-7, "{run:?}");
            match backend {
                LpBackend::Clarabel => {
                    assert_eq!(run.status, "Solved");
                    // Both constraints bind; the duals (2/5, 1/5) solve yᵀA = (1, 1).
                    let d = run.duals.unwrap();
                    assert!((d[0].abs() - 0.4).abs() < 1e-6, "{d:?}");
                    assert!((d[1].abs() - 0.2).abs() < 1e-6, "{d:?}");
                }
                LpBackend::Microlp => {
                    assert_eq!(run.status, "Optimal");
                    assert!(run.duals.is_none());
                }
            }
        }
    }

    /// `max x` subject to `x ≥ 1` and `x ≤ 0`, which cannot both hold.
    fn infeasible_lp() -> (Lp, Variable) {
        let mut vars = ProblemVariables::new();
        let x = vars.add(variable());
        let lp = Lp {
            vars,
            sense: Sense::Maximise,
            objective: x.into(),
            constraints: vec![constraint!(x >= 1.0), constraint!(x <= 0.0)],
        };
        (lp, x)
    }

    /// `x ≥ 1` and `x ≤ 0` cannot both hold: clarabel reports `PrimalInfeasible`, which the
    /// policy refuses under both acceptances, naming the status; microlp refuses it itself.
    #[test]
    fn infeasible_lp_is_an_error_naming_the_status() {
        for acceptance in [Acceptance::Solved, Acceptance::Verified] {
            let (lp, x) = infeasible_lp();
            let err = solve_lp(
                lp,
                &[x],
                false,
                solver(LpBackend::Clarabel, acceptance, "test (clarabel)"),
                "infeasible",
            )
            .unwrap_err();
            match err {
                Error::Solver { method, reason } => {
                    assert_eq!(method, "test (clarabel)");
                    assert!(reason.starts_with("infeasible: "), "{reason}");
                    assert!(reason.contains("Infeasible"), "{reason}");
                }
                other => panic!("expected a solver error, got {other:?}"),
            }
        }
        let (lp, x) = infeasible_lp();
        assert!(matches!(
            solve_lp(
                lp,
                &[x],
                false,
                solver(LpBackend::Microlp, Acceptance::Solved, "test (microlp)"),
                "infeasible",
            ),
            Err(Error::Solver { .. })
        ));
    }

    /// The policy itself: `AlmostSolved` passes only `Verified`; `Solved` passes both; a
    /// limit status passes neither.
    #[test]
    fn acceptance_policy_by_status() {
        use SolverStatus as S;
        assert!(Acceptance::Solved.accepts(S::Solved));
        assert!(!Acceptance::Solved.accepts(S::AlmostSolved));
        assert!(Acceptance::Verified.accepts(S::AlmostSolved));
        for s in [S::MaxIterations, S::PrimalInfeasible, S::NumericalError] {
            assert!(!Acceptance::Solved.accepts(s) && !Acceptance::Verified.accepts(s));
        }
    }

    #[test]
    fn control_checks_name_the_setting() {
        let bad = ClarabelControl {
            tolerance: Some(0.0),
            max_iterations: None,
        };
        assert!(matches!(
            bad.check(),
            Err(Error::Setting {
                name: "clarabel_tolerance",
                ..
            })
        ));
        let zero = ClarabelControl {
            tolerance: None,
            max_iterations: Some(0),
        };
        assert!(matches!(
            zero.check(),
            Err(Error::Setting {
                name: "clarabel_max_iterations",
                ..
            })
        ));
    }
}
