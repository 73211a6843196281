//! Planning by linear programming (Manne 1960; d'Epenoux 1963; Puterman 1994 §6.9; docs/theory.md §1.7,
//! `proofs/lp_duality.md`).
//!
//! **Primal (values):** minimise `Σ_s ρ(s) V(s)` subject to
//! `V(s) ≥ r(s,a) + γ Σ_{s'} P(s'|s,a) V(s')` for every row `(s,a)`.
//!
//! **Dual (occupancies):** maximise `Σ_{s,a} x(s,a) r(s,a)` subject to `x ≥ 0` and the flow
//! equalities `Σ_a x(s',a) − γ Σ_{s,a} P(s'|s,a) x(s,a) = ρ(s')` for every `s'`.
//!
//! Strong duality: both optima equal `J* = ρᵀV*`; the dual optimum is the *unnormalised*
//! occupancy `x^{π*} = d^{π*}/(1−γ)` (it sums to `1/(1−γ)`); complementary slackness says
//! `x(s,a) > 0` only for greedy actions. If `ρ > 0` the primal optimum is `V*`. **If `ρ` has
//! zeros the primal optimum is not unique off the support of the optimal occupancy**: any
//! feasible `V ≥ V*` that equals `V*` on the reachable states is optimal, so the returned values
//! can be far from `V*` elsewhere. The certified bound then says so honestly; to get `V*`
//! everywhere solve a model with a positive `ρ` (e.g. [`Mdp::with_initial`] uniform). The model's
//! own `ρ` is always used.
//!
//! Backends (both pure Rust, named explicitly through good_lp's `.using(...)`):
//! - [`LpBackend::Clarabel`]: interior point; solves the primal and reads its constraint duals,
//!   which are `x`. Its raw status is checked: anything but `Solved` (good_lp reports success
//!   for `AlmostSolved` and even `DualInfeasible`) is an [`Error::Solver`]. Accuracy ≈ 1e-9
//!   relative.
//! - [`LpBackend::Microlp`]: simplex, no duals, so the dual LP is solved as a second problem.
//!   Accuracy ≈ 1e-12 relative, but slow beyond a few thousand rows.
//!
//! **Scale and polish** (`proofs/lp_duality.md` items 7–9): the solvers' tolerances are
//! absolute, so the LP is solved on rewards divided by [`reward_unit`] (the power of two
//! nearest `max|r|`; exact) and the values are multiplied back; then, with
//! [`polish`](LinearProgramming::polish) (default), the LP's greedy policy is evaluated exactly
//! and improved by policy iteration until stable, so the returned values have policy
//! iteration's accuracy at any reward scale (before: 15 % off at rewards ×1e-9, solver failures
//! at ×1e9). The reported policy breaks exact ties by the lowest action index
//! ([`lowest_index_policy`]).
//!
//! Whatever the backend, the reported bound never comes from the solver's tolerance: the
//! returned `V` goes through [`certify`] (MacQueen bounds of one Bellman sweep),
//! and the flow residual and the most negative entry of `x` are computed by us.
//! Cost: interior point ≈ 10–15 iterations, each a sparse KKT factorisation (fill-in grows fast
//! on random transition structure); simplex O(rows) pivots of O(S · rows) each in the worst
//! case. Measured (release, shared 2-core machine, γ ∈ {0.9, 0.99}), wall time and
//! `‖V − V*‖∞/(R_max/(1−γ))`: Garnet(100, 4, 5) clarabel 4 ms, 7e-11–8e-10; microlp 33 ms,
//! 3e-14–2e-13. Garnet(500, 4, 5) clarabel 0.14 s, 3e-11–9e-10; microlp 1.6–2.1 s,
//! 8e-14–1.3e-13. Garnet(1000, 4, 5) clarabel 1.5 s. With
//! [`clarabel_tolerance`](LinearProgramming::clarabel_tolerance) = 1e-10 clarabel needs one more
//! iteration (+10 % time) and is 100× more accurate.
//!
//! ```
//! use apprentice::mdp::{Mdp, Rewards};
//! use apprentice::plan::lp::{LinearProgramming, LpBackend};
//! // State 0: action 0 stays (reward 0), action 1 moves to the absorbing state 1 (reward 1).
//! let mdp = Mdp::builder(2, 2)
//!     .transition(0, 0, 0, 1.0).transition(0, 1, 1, 1.0)
//!     .transition(1, 0, 1, 1.0).transition(1, 1, 1, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0, 1.0])).discount(0.9).build()?;
//! for backend in [LpBackend::Clarabel, LpBackend::Microlp] {
//!     let out = LinearProgramming::default().with_backend(backend).solve(&mdp)?;
//!     assert_eq!(out.solution.policy[0], 1);
//!     assert!((out.solution.values[0] - 9.0).abs() <= out.solution.bound + 1e-12);
//!     let mass: f64 = out.occupancy.iter().sum();          // Σ x = 1/(1−γ) = 10
//!     assert!((mass - 10.0).abs() < 1e-6);
//!     assert!((out.primal_objective - out.dual_objective).abs() < 1e-6);
//! }
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::numeric::dot;
use std::time::{Duration, Instant};

use good_lp::solvers::clarabel::ClarabelSolution;
use good_lp::{
    clarabel, constraint, microlp, variable, Constraint, DualValues, Expression, ProblemVariables,
    Solution as _, SolutionWithDual, SolverModel, Variable,
};

use super::certificate::{certify, lowest_index_policy};
use super::policy_iteration::PolicyIteration;
use super::{Solution, Termination};
use crate::error::{Error, Result};
use crate::mdp::Mdp;

pub use crate::optim::conic::LpBackend;
use crate::optim::conic::{check_solution, Acceptance, ClarabelControl};

impl LpBackend {
    fn method(self) -> &'static str {
        match self {
            LpBackend::Clarabel => "lp (clarabel)",
            LpBackend::Microlp => "lp (microlp)",
        }
    }
}

/// Settings of the LP planner: `LinearProgramming::default().with_backend(LpBackend::Microlp)`,
/// checked by [`LinearProgramming::check`] at the start of [`LinearProgramming::solve`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LinearProgramming {
    /// Solver backend.
    pub backend: LpBackend,
    /// With clarabel, solve the dual LP explicitly instead of reading the primal's duals
    /// (microlp always solves it explicitly).
    pub explicit_dual: bool,
    /// Clarabel's interior-point iteration limit (`None`, the default: clarabel's own, 200).
    /// Hitting it is an [`Error::Solver`], as is any status other than `Solved`.
    pub max_iterations: Option<u32>,
    /// Clarabel's gap and feasibility tolerances (`tol_gap_abs`, `tol_gap_rel`, `tol_feas`);
    /// default: clarabel's 1e-8 gap and good_lp's 1e-9 feasibility.
    pub clarabel_tolerance: Option<f64>,
    /// Polish the LP's values (default on): evaluate the LP's greedy policy exactly and run
    /// policy-iteration improvement steps from it until no strict improvement remains, so the
    /// returned values are `V^π` of a stable policy (the accuracy policy iteration reaches)
    /// rather than the solver's ≈1e-9-relative answer. Off: the solver's values, certified.
    pub polish: bool,
}

impl Default for LinearProgramming {
    fn default() -> Self {
        LinearProgramming {
            backend: LpBackend::default(),
            explicit_dual: false,
            max_iterations: None,
            clarabel_tolerance: None,
            polish: true,
        }
    }
}

/// The power of two nearest to `max |r|` (1 when every reward is 0): rewards divided by it lie
/// in `[−√2, √2]` and the division and the multiplication back are exact (no rounding), so the
/// LP sees a unit-size problem whatever the units of the rewards.
pub fn reward_unit(mdp: &Mdp) -> f64 {
    let m = mdp.reward_scale();
    if !(m > 0.0 && m.is_finite()) {
        return 1.0;
    }
    let e = m.log2().round().clamp(-1000.0, 1000.0) as i32;
    2f64.powi(e)
}

/// The LP answer with its evidence.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct LpOutcome {
    /// Values from the primal LP, certified by [`certify`]; method `"lp"`,
    /// iterations = interior-point iterations of the primal (0 for microlp, which does not
    /// report them), termination [`Termination::Direct`].
    pub solution: Solution,
    /// Unnormalised occupancy `x(s,a)` per row (sums to ≈ `1/(1−γ)`), from the dual.
    pub occupancy: Vec<f64>,
    /// `Σ_s ρ(s) V(s)` at the returned values.
    pub primal_objective: f64,
    /// `Σ_{s,a} x(s,a) r(s,a)` at the returned occupancy.
    pub dual_objective: f64,
    /// `max_{s'} |Σ_a x(s',a) − γ Σ_{s,a} P(s'|s,a) x(s,a) − ρ(s')|`, computed by us.
    pub flow_residual: f64,
    /// `min_{s,a} x(s,a)` (dual feasibility needs ≥ 0; interior points give ≈ −1e-10 at worst).
    pub min_occupancy: f64,
    /// Backend used.
    pub backend: LpBackend,
    /// Raw solver status of the primal (e.g. `"Solved"`, `"Optimal"`).
    pub status: String,
    /// The power of two the rewards were divided by before the solve ([`reward_unit`]); the
    /// values were multiplied back by it.
    pub reward_unit: f64,
    /// Policy-iteration improvement steps of the polish (`None` when not polished; `Some(0)`
    /// when the LP's greedy policy was already stable).
    pub polish_steps: Option<usize>,
    /// Wall time of the solver calls (model building included).
    pub elapsed: Duration,
}

impl LinearProgramming {
    /// Sets the solver backend.
    pub fn with_backend(mut self, backend: LpBackend) -> Self {
        self.backend = backend;
        self
    }
    /// With clarabel, solves the dual LP explicitly (or not).
    pub fn with_explicit_dual(mut self, explicit: bool) -> Self {
        self.explicit_dual = explicit;
        self
    }
    /// Sets clarabel's interior-point iteration limit.
    pub fn with_max_iterations(mut self, n: u32) -> Self {
        self.max_iterations = Some(n);
        self
    }
    /// Sets clarabel's gap and feasibility tolerances.
    pub fn with_clarabel_tolerance(mut self, tolerance: f64) -> Self {
        self.clarabel_tolerance = Some(tolerance);
        self
    }
    /// Polishes the LP's values (or not).
    pub fn with_polish(mut self, polish: bool) -> Self {
        self.polish = polish;
        self
    }

    /// Checks the settings: a positive finite `clarabel_tolerance` (when given),
    /// `max_iterations` at least 1. The error names the field.
    pub fn check(&self) -> Result<()> {
        if let Some(t) = self.clarabel_tolerance {
            super::check_tolerance("clarabel_tolerance", t)?;
        }
        crate::error::check_limit("max_iterations", self.max_iterations.map(|m| m as usize))
    }

    fn clarabel_settings(&self) -> ClarabelControl {
        ClarabelControl {
            max_iterations: self.max_iterations,
            tolerance: self.clarabel_tolerance,
        }
    }

    /// Solves the primal and the dual LP (on rewards divided by [`reward_unit`]), then polishes
    /// the values (see [`LinearProgramming::polish`]) and certifies them. The reported policy is
    /// [`lowest_index_policy`] of the certified values.
    pub fn solve(&self, mdp: &Mdp) -> Result<LpOutcome> {
        self.check()?;
        super::require_discounted(mdp, "linear programming")?;
        let start = Instant::now();
        let method = self.backend.method();
        let unit = reward_unit(mdp);
        let scaled;
        let m = if unit == 1.0 {
            mdp
        } else {
            scaled = mdp
                .with_rewards(mdp.rewards().iter().map(|r| r / unit).collect())
                .map_err(Error::from)?;
            &scaled
        };
        let (values, duals, iterations, status) = match self.backend {
            LpBackend::Clarabel => {
                let (v, x, it) = primal_clarabel(m, self.clarabel_settings())?;
                (
                    v,
                    (!self.explicit_dual).then_some(x),
                    it,
                    "Solved".to_string(),
                )
            }
            LpBackend::Microlp => (primal_microlp(m)?, None, 0, "Optimal".to_string()),
        };
        let occupancy = match duals {
            Some(x) => x,
            None => dual_lp(m, self.backend, self.clarabel_settings())?,
        };
        crate::error::ensure_finite(&values, &format!("{method}: primal values"))?;
        crate::error::ensure_finite(&occupancy, &format!("{method}: occupancy"))?;
        let mut values: Vec<f64> = values.into_iter().map(|v| v * unit).collect();
        let polish_steps = if self.polish {
            let (initial, _, _) = super::bellman::greedy(mdp, &values);
            let pi = PolicyIteration {
                initial_policy: Some(initial),
                ..Default::default()
            };
            let polished = pi.solve(mdp)?;
            let before = certify(mdp, &values)?.bound;
            if polished.bound <= before {
                values = polished.values;
            }
            Some(polished.iterations)
        } else {
            None
        };
        let elapsed = start.elapsed();
        let primal_objective = dot(mdp.initial(), &values);
        let dual_objective = dot(&occupancy, mdp.rewards());
        let flow_residual = flow_residual(mdp, &occupancy);
        let min_occupancy = occupancy.iter().copied().fold(f64::INFINITY, f64::min);
        let mut bounds = certify(mdp, &values)?;
        let (policy, extra) = lowest_index_policy(mdp, &values, bounds.bound);
        if policy != bounds.policy {
            bounds.policy = policy;
            bounds.policy_loss_bound += extra;
        }
        let solution =
            Solution::from_certificate("lp", values, iterations, Termination::Direct, bounds);
        Ok(LpOutcome {
            solution,
            occupancy,
            primal_objective,
            dual_objective,
            flow_residual,
            min_occupancy,
            backend: self.backend,
            status,
            reward_unit: unit,
            polish_steps,
            elapsed,
        })
    }
}

/// `max_{s'} |Σ_a x(s',a) − γ Σ_{s,a} P(s'|s,a) x(s,a) − ρ(s')|` for any `x` per row.
pub fn flow_residual(mdp: &Mdp, x: &[f64]) -> f64 {
    assert_eq!(x.len(), mdp.n_rows(), "x must have one entry per row");
    let g = mdp.discount();
    let mut inflow = mdp.initial().to_vec();
    for s in 0..mdp.n_states() {
        for row in mdp.rows_of(s) {
            inflow[s] -= x[row];
            let (ns, ps) = mdp.successors(row);
            for (&j, &p) in ns.iter().zip(ps) {
                inflow[j as usize] += g * p * x[row];
            }
        }
    }
    super::bellman::sup_norm(&inflow)
}

/// The primal constraint of row `(s,a)`: `V(s) − γ Σ P V ≥ r(s,a)`.
fn bellman_constraint(mdp: &Mdp, s: usize, row: usize, v: &[Variable]) -> Constraint {
    let g = mdp.discount();
    let (ns, ps) = mdp.successors(row);
    let mut e = Expression::with_capacity(ns.len() + 1);
    e.add_mul(1.0, v[s]);
    for (&j, &p) in ns.iter().zip(ps) {
        e.add_mul(-g * p, v[j as usize]);
    }
    constraint!(e >= mdp.rewards()[row])
}

fn primal_problem(mdp: &Mdp) -> (ProblemVariables, Vec<Variable>, Expression) {
    let mut vars = ProblemVariables::new();
    let v = vars.add_vector(variable(), mdp.n_states());
    let mut obj = Expression::with_capacity(mdp.n_states());
    for (s, &w) in mdp.initial().iter().enumerate() {
        if w != 0.0 {
            obj.add_mul(w, v[s]);
        }
    }
    (vars, v, obj)
}

fn check_clarabel_status(sol: &ClarabelSolution, what: &str) -> Result<u32> {
    check_solution(sol.inner(), Acceptance::Solved, "lp (clarabel)", what)
}

fn resolution_error(method: &'static str, what: &str, e: good_lp::ResolutionError) -> Error {
    Error::Solver {
        method,
        reason: format!("{what}: {e}"),
    }
}

/// Primal with clarabel: values, duals (= x) and iterations.
fn primal_clarabel(mdp: &Mdp, cs: ClarabelControl) -> Result<(Vec<f64>, Vec<f64>, usize)> {
    let (vars, v, obj) = primal_problem(mdp);
    let mut pb = vars.minimise(obj).using(clarabel);
    cs.apply(&mut pb);
    let mut refs = Vec::with_capacity(mdp.n_rows());
    for s in 0..mdp.n_states() {
        for row in mdp.rows_of(s) {
            refs.push(pb.add_constraint(bellman_constraint(mdp, s, row, &v)));
        }
    }
    let mut sol = pb
        .solve()
        .map_err(|e| resolution_error("lp (clarabel)", "primal", e))?;
    let iterations = check_clarabel_status(&sol, "primal")? as usize;
    let values: Vec<f64> = v.iter().map(|&x| sol.value(x)).collect();
    let duals = sol.compute_dual();
    // Shadow price of `V(s) − γPV ≥ r(s,a)` in a minimisation: ∂(optimum)/∂r(s,a) = x(s,a).
    let x: Vec<f64> = refs.into_iter().map(|c| duals.dual(c)).collect();
    Ok((values, x, iterations))
}

fn primal_microlp(mdp: &Mdp) -> Result<Vec<f64>> {
    let (vars, v, obj) = primal_problem(mdp);
    let mut pb = vars.minimise(obj).using(microlp);
    for s in 0..mdp.n_states() {
        for row in mdp.rows_of(s) {
            pb.add_constraint(bellman_constraint(mdp, s, row, &v));
        }
    }
    let sol = pb
        .solve()
        .map_err(|e| resolution_error("lp (microlp)", "primal", e))?;
    Ok(v.iter().map(|&x| sol.value(x)).collect())
}

/// The dual LP solved explicitly: returns `x` per row.
fn dual_lp(mdp: &Mdp, backend: LpBackend, cs: ClarabelControl) -> Result<Vec<f64>> {
    let n = mdp.n_states();
    let g = mdp.discount();
    let mut vars = ProblemVariables::new();
    let x = vars.add_vector(variable().min(0.0), mdp.n_rows());
    let mut obj = Expression::with_capacity(mdp.n_rows());
    for (row, &r) in mdp.rewards().iter().enumerate() {
        if r != 0.0 {
            obj.add_mul(r, x[row]);
        }
    }
    // Flow expression per state: Σ_a x(s',a) − γ Σ_{s,a} P(s'|s,a) x(s,a).
    let mut flows: Vec<Expression> = (0..n).map(|_| Expression::with_capacity(8)).collect();
    for s in 0..n {
        for row in mdp.rows_of(s) {
            flows[s].add_mul(1.0, x[row]);
            let (ns, ps) = mdp.successors(row);
            for (&j, &p) in ns.iter().zip(ps) {
                flows[j as usize].add_mul(-g * p, x[row]);
            }
        }
    }
    let rho = mdp.initial();
    let constraints = flows
        .into_iter()
        .zip(rho)
        .map(|(e, &r)| constraint!(e == r));
    let values = match backend {
        LpBackend::Clarabel => {
            let mut pb = vars.maximise(obj).using(clarabel);
            cs.apply(&mut pb);
            for c in constraints {
                pb.add_constraint(c);
            }
            let sol = pb
                .solve()
                .map_err(|e| resolution_error("lp (clarabel)", "dual", e))?;
            check_clarabel_status(&sol, "dual")?;
            x.iter().map(|&v| sol.value(v)).collect()
        }
        LpBackend::Microlp => {
            let mut pb = vars.maximise(obj).using(microlp);
            for c in constraints {
                pb.add_constraint(c);
            }
            let sol = pb
                .solve()
                .map_err(|e| resolution_error("lp (microlp)", "dual", e))?;
            x.iter().map(|&v| sol.value(v)).collect()
        }
    };
    Ok(values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::Garnet;

    #[test]
    fn needs_a_discount_below_one() {
        let m = Garnet::new(4, 2, 2)
            .build()
            .unwrap()
            .with_horizon(Some(3))
            .unwrap()
            .with_discount(1.0)
            .unwrap();
        assert!(matches!(
            LinearProgramming::default().solve(&m),
            Err(Error::Unsupported(_))
        ));
    }

    #[test]
    fn clarabel_iteration_limit_is_an_error_never_a_silent_answer() {
        let m = Garnet::new(30, 3, 3)
            .discount(0.99)
            .seed(9)
            .build()
            .unwrap();
        let zero = LinearProgramming {
            max_iterations: Some(0),
            ..Default::default()
        };
        assert!(matches!(
            zero.solve(&m),
            Err(Error::Setting {
                name: "max_iterations",
                ..
            })
        ));
        let mut statuses = Vec::new();
        for it in 1..=12 {
            let lp = LinearProgramming {
                max_iterations: Some(it),
                ..Default::default()
            };
            match lp.solve(&m) {
                Ok(out) => {
                    assert_eq!(out.status, "Solved");
                    statuses.push("ok".to_string());
                }
                Err(Error::Solver { method, reason }) => {
                    assert_eq!(method, "lp (clarabel)");
                    statuses.push(reason);
                }
                Err(e) => panic!("unexpected error {e:?}"),
            }
        }
        assert!(
            statuses[0] != "ok",
            "one interior-point iteration cannot solve the LP"
        );
        // good_lp returns Ok for AlmostSolved; the raw status check turns it into an error
        // (on this deterministic instance clarabel reports it at limits 8–10).
        assert!(
            statuses.iter().any(|s| s.contains("AlmostSolved")),
            "{statuses:#?}"
        );
        assert_eq!(statuses.last().unwrap(), "ok");
    }

    #[test]
    fn backend_names_parse() {
        assert_eq!(
            "Clarabel".parse::<LpBackend>().unwrap(),
            LpBackend::Clarabel
        );
        assert_eq!("microlp".parse::<LpBackend>().unwrap(), LpBackend::Microlp);
        assert!(matches!(
            "cbc".parse::<LpBackend>(),
            Err(Error::Setting {
                name: "backend",
                ..
            })
        ));
    }

    #[test]
    fn clarabel_duals_equal_explicit_dual() {
        let m = Garnet::new(12, 3, 3).discount(0.9).seed(3).build().unwrap();
        let a = LinearProgramming::default().solve(&m).unwrap();
        let b = LinearProgramming {
            backend: LpBackend::Clarabel,
            explicit_dual: true,
            ..Default::default()
        }
        .solve(&m)
        .unwrap();
        for (x, y) in a.occupancy.iter().zip(&b.occupancy) {
            assert!((x - y).abs() < 1e-6, "{x} vs {y}");
        }
        assert!(a.flow_residual < 1e-7 && b.flow_residual < 1e-7);
        assert_eq!(a.solution.method, "lp");
        assert_eq!(a.solution.termination, Termination::Direct);
        assert!(a.solution.iterations > 0);
    }

    #[test]
    fn zero_initial_mass_off_support_is_reported_honestly() {
        // ρ = δ_0 on a chain 0 → 1 (absorbing, reward 1) with an unreachable state 2.
        use crate::mdp::Rewards;
        let m = crate::Mdp::builder(3, 1)
            .transition(0, 0, 1, 1.0)
            .transition(1, 0, 1, 1.0)
            .transition(2, 0, 2, 1.0)
            .rewards(Rewards::PerState(vec![0.0, 1.0, 0.5]))
            .discount(0.5)
            .initial(vec![1.0, 0.0, 0.0])
            .build()
            .unwrap();
        for backend in [LpBackend::Clarabel, LpBackend::Microlp] {
            let out = LinearProgramming::default()
                .with_backend(backend)
                .solve(&m)
                .unwrap();
            // J* = γ/(1−γ) = 1 from state 0.
            assert!((out.primal_objective - 1.0).abs() < 1e-7);
            assert!((out.dual_objective - 1.0).abs() < 1e-7);
            // Whatever V(2) the solver returned, the bound covers |V(2) − V*(2)| (V*(2) = 1).
            let v = &out.solution.values;
            assert!((v[2] - 1.0).abs() <= out.solution.bound + 1e-12);
            assert!(v[2] >= 1.0 - 1e-7, "primal feasibility forces V ≥ V*");
        }
    }
}
