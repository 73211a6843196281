//! The MWAL game as one linear program (Syed, Bowling & Schapire, ICML 2008, "LPAL"),
//! docs/theory.md §4.3, `proofs/mwal.md`.
//!
//! **Primal (occupancies).** Maximise `v` over `x ≥ 0` (one entry per state-action row) and a
//! free `v`, subject to the flow equalities of docs/theory.md §1.7,
//! `Σ_a x(s',a) − γ Σ_{s,a} P(s'|s,a) x(s,a) = ρ(s')` for every `s'`, and
//! `v ≤ Σ_{s,a} x(s,a) φ_i(s) − μ_{E,i}` for every feature `i`. The feasible `x` are exactly the
//! unnormalised occupancies of (mixed) policies, so the optimum is
//! `v* = max_ψ min_i (μ(ψ) − μ_E)_i`, the value of the MWAL game, and `π(a|s) = x(s,a)/x(s)` is a
//! stationary policy attaining it.
//!
//! **Dual (weights).** Minimise `ρᵀV − w·μ_E` over `w ∈ Δ_k` and free `V` subject to
//! `V(s) ≥ w·φ(s) + γ Σ_{s'} P(s'|s,a) V(s')` for every row: for fixed `w` the best `V` is
//! `V*_w`, so the dual is `min_w max_π w·(μ(π) − μ_E)`, and strong duality is the minimax
//! theorem of the game. The optimal `w` are the duals of the feature constraints.
//!
//! Backends, both through good_lp: [`LpBackend::Clarabel`] (interior point; its raw status
//! must be `Solved`, because good_lp reports success for `AlmostSolved`; the weights are the
//! duals of the primal) and [`LpBackend::Microlp`] (simplex; no duals, so the dual LP is solved
//! as a second problem).
//!
//! **Certified bracket, independent of the LP solver's accuracy:** the returned policy's exact
//! feature expectations give `lower_bound = min_i (μ(π) − μ_E)_i − ε_F ≤ v*`, and policy
//! iteration for `R = w·φ` at the returned weights gives
//! `upper_bound = ρᵀ(certified upper bound on V*_w) − w·μ_E ≥ v*`.
//!
//! ```
//! use apprentice::irl::mwal_lp::Lpal;
//! use apprentice::mdp::{FeatureMap, Mdp, Policy, Rewards};
//! use apprentice::measure::feature_expectations;
//! use apprentice::plan::LpBackend;
//! // The three-choice model of the `mwal` example: v* = 1/3, attained by "always state 3".
//! let phi = FeatureMap::from_state_vectors(&[
//!     vec![0.0, 0.0], vec![1.0, -1.0], vec![-1.0, 1.0], vec![0.5, 0.5],
//! ])?;
//! let mut b = Mdp::builder(4, 3);
//! for a in 0..3 {
//!     b = b.transition(0, a, a + 1, 1.0);
//!     for s in 1..4 { b = b.transition(s, a, s, 1.0); }
//! }
//! let mdp = b.rewards(Rewards::PerState(vec![0.0; 4])).discount(0.5)
//!     .initial(vec![1.0, 0.0, 0.0, 0.0]).features(phi).build()?;
//! let mu_e = feature_expectations(&mdp, &Policy::uniform(&mdp))?;
//! for backend in [LpBackend::Clarabel, LpBackend::Microlp] {
//!     let out = Lpal::new(backend).solve(&mdp, &mu_e)?;
//!     assert!((out.value - 1.0 / 3.0).abs() < 1e-7);
//!     assert!(out.lower_bound <= 1.0 / 3.0 + 1e-12 && 1.0 / 3.0 <= out.upper_bound + 1e-12);
//!     assert!(out.upper_bound - out.lower_bound < 1e-6);
//! }
//! # Ok::<(), apprentice::Error>(())
//! ```

use good_lp::solvers::clarabel::ClarabelSolution;
use good_lp::{
    clarabel, constraint, microlp, variable, DualValues, Expression, ProblemVariables,
    Solution as _, SolutionWithDual, SolverModel, Variable,
};

use super::apprenticeship::{checked_features, clean_simplex, measure};
use crate::error::{ensure_finite, Error, Result};
use crate::mdp::{FeatureMap, Mdp, Policy};
use crate::measure::policy_from_occupancy;
use crate::numeric::dot;
use crate::plan::lp::flow_residual;
use crate::plan::{LpBackend, PolicyIteration};

/// Settings of the LPAL linear program.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Lpal {
    /// Solver backend.
    pub backend: LpBackend,
    /// Clarabel's gap and feasibility tolerances (default: clarabel's 1e-8 gap and good_lp's
    /// 1e-9 feasibility).
    pub clarabel_tolerance: Option<f64>,
}

/// The LPAL answer with its certificates.
#[derive(Debug, Clone, PartialEq)]
pub struct LpalOutcome {
    /// `v*` as the LP's optimal objective.
    pub value: f64,
    /// Unnormalised occupancy `x(s,a)` per row (sums to ≈ `1/(1−γ)`).
    pub occupancy: Vec<f64>,
    /// The stationary policy `x(s,a)/x(s)` (uniform where `x(s) = 0`).
    pub policy: Policy,
    /// `μ(policy)`, exact (an occupancy solve, not the LP's `x`).
    pub feature_expectations: Vec<f64>,
    /// Certified `min_i (μ(policy) − μ_E)_i − ε_F ≤ v*`.
    pub lower_bound: f64,
    /// The game's optimal weights `w ∈ Δ_k` (the duals of the feature constraints).
    pub weights: Vec<f64>,
    /// Certified `max_π w·μ(π) − w·μ_E ≥ v*` at the returned `w` (policy iteration's upper
    /// bound on `V*_w`).
    pub upper_bound: f64,
    /// `max_{s'} |Σ_a x(s',a) − γ Σ P x − ρ(s')|`, computed by us.
    pub flow_residual: f64,
    /// Backend used.
    pub backend: LpBackend,
}

impl Lpal {
    /// LPAL with the given backend.
    pub fn new(backend: LpBackend) -> Self {
        Lpal {
            backend,
            clarabel_tolerance: None,
        }
    }

    fn method(&self) -> &'static str {
        match self.backend {
            LpBackend::Clarabel => "lpal (clarabel)",
            LpBackend::Microlp => "lpal (microlp)",
        }
    }

    /// Checks the settings and the inputs.
    pub fn check(&self, mdp: &Mdp, expert: &[f64]) -> Result<()> {
        if let Some(t) = self.clarabel_tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(Error::setting(
                    "clarabel_tolerance",
                    format!("must be a positive finite number, got {t}"),
                ));
            }
        }
        checked_features(mdp, expert, "lpal")?;
        Ok(())
    }

    /// Solves the LP (and, for microlp, its dual), then certifies the bracket.
    pub fn solve(&self, mdp: &Mdp, expert: &[f64]) -> Result<LpalOutcome> {
        self.check(mdp, expert)?;
        let phi = checked_features(mdp, expert, "lpal")?;
        let method = self.method();
        let PrimalAnswer {
            value,
            occupancy,
            duals,
        } = self.primal(mdp, phi, expert)?;
        ensure_finite(&occupancy, &format!("{method}: occupancy"))?;
        if !value.is_finite() {
            return Err(Error::NonFinite {
                context: format!("{method}: objective {value}"),
            });
        }
        let weights = match duals {
            Some(w) => w,
            None => self.dual(mdp, phi, expert)?,
        };
        let weights = clean_simplex(weights, method, "game weights")?;
        let flow_residual = flow_residual(mdp, &occupancy);
        let policy = policy_from_occupancy(mdp, &occupancy)?;
        let measured = measure(mdp, phi, &policy)?;
        let lower_bound = measured
            .features
            .iter()
            .zip(expert)
            .map(|(a, b)| a - b)
            .fold(f64::INFINITY, f64::min)
            - measured.error;
        let model = mdp.with_state_rewards(&phi.linear(&weights))?;
        let sol = PolicyIteration::default().solve(&model)?;
        let upper_bound = dot(mdp.initial(), &sol.upper) - dot(&weights, expert);
        Ok(LpalOutcome {
            value,
            occupancy,
            policy,
            feature_expectations: measured.features,
            lower_bound,
            weights,
            upper_bound,
            flow_residual,
            backend: self.backend,
        })
    }

    /// The primal LP: `v`, `x`, and the duals of the feature constraints when available.
    fn primal(&self, mdp: &Mdp, phi: &FeatureMap, expert: &[f64]) -> Result<PrimalAnswer> {
        let n = mdp.n_states();
        let k = phi.dim();
        let g = mdp.discount();
        let mut vars = ProblemVariables::new();
        let x = vars.add_vector(variable().min(0.0), mdp.n_rows());
        let v = vars.add(variable());
        let mut flows: Vec<Expression> = (0..n).map(|_| Expression::with_capacity(8)).collect();
        let mut feats: Vec<Expression> = (0..k)
            .map(|_| {
                let mut e = Expression::with_capacity(mdp.n_rows() + 1);
                e.add_mul(1.0, v);
                e
            })
            .collect();
        for s in 0..n {
            let f = phi.row(s);
            for row in mdp.rows_of(s) {
                flows[s].add_mul(1.0, x[row]);
                let (ns, ps) = mdp.successors(row);
                for (&j, &p) in ns.iter().zip(ps) {
                    flows[j as usize].add_mul(-g * p, x[row]);
                }
                for (e, &fi) in feats.iter_mut().zip(f) {
                    if fi != 0.0 {
                        e.add_mul(-fi, x[row]);
                    }
                }
            }
        }
        let rho = mdp.initial();
        let method = self.method();
        let read_x = |value: &dyn Fn(Variable) -> f64| -> Vec<f64> {
            x.iter().map(|&xi| value(xi)).collect()
        };
        match self.backend {
            LpBackend::Clarabel => {
                let mut pb = vars.maximise(v).using(clarabel);
                if let Some(t) = self.clarabel_tolerance {
                    pb.settings().tol_gap_abs(t).tol_gap_rel(t).tol_feas(t);
                }
                for (e, &r) in flows.into_iter().zip(rho) {
                    pb.add_constraint(constraint!(e == r));
                }
                let refs: Vec<_> = feats
                    .into_iter()
                    .zip(expert)
                    .map(|(e, &me)| pb.add_constraint(constraint!(e <= -me)))
                    .collect();
                let mut sol = pb.solve().map_err(|e| Error::Solver {
                    method,
                    reason: format!("primal: {e}"),
                })?;
                check_clarabel(&sol, method, "primal")?;
                let value = sol.value(v);
                let xs = read_x(&|var| sol.value(var));
                let duals = sol.compute_dual();
                // Shadow prices of `v − μ_i(x) ≤ −μ_{E,i}` in a maximisation: ≥ 0, and their sum
                // is v's objective coefficient 1 (stationarity in v).
                let w: Vec<f64> = refs.into_iter().map(|c| duals.dual(c)).collect();
                Ok(PrimalAnswer {
                    value,
                    occupancy: xs,
                    duals: Some(w),
                })
            }
            LpBackend::Microlp => {
                let mut pb = vars.maximise(v).using(microlp);
                for (e, &r) in flows.into_iter().zip(rho) {
                    pb.add_constraint(constraint!(e == r));
                }
                for (e, &me) in feats.into_iter().zip(expert) {
                    pb.add_constraint(constraint!(e <= -me));
                }
                let sol = pb.solve().map_err(|e| Error::Solver {
                    method,
                    reason: format!("primal: {e}"),
                })?;
                let value = sol.value(v);
                let xs = read_x(&|var| sol.value(var));
                Ok(PrimalAnswer {
                    value,
                    occupancy: xs,
                    duals: None,
                })
            }
        }
    }

    /// The dual LP `min ρᵀV − w·μ_E` over `w ∈ Δ_k`, free `V`, with
    /// `V(s) − γ Σ P V − w·φ(s) ≥ 0` per row: returns `w`.
    fn dual(&self, mdp: &Mdp, phi: &FeatureMap, expert: &[f64]) -> Result<Vec<f64>> {
        let n = mdp.n_states();
        let k = phi.dim();
        let g = mdp.discount();
        let mut vars = ProblemVariables::new();
        let w = vars.add_vector(variable().min(0.0), k);
        let vv = vars.add_vector(variable(), n);
        let mut obj = Expression::with_capacity(n + k);
        for (s, &r) in mdp.initial().iter().enumerate() {
            if r != 0.0 {
                obj.add_mul(r, vv[s]);
            }
        }
        for (i, &me) in expert.iter().enumerate() {
            obj.add_mul(-me, w[i]);
        }
        let method = self.method();
        let mut pb = vars.minimise(obj).using(microlp);
        let mut simplex = Expression::with_capacity(k);
        for &wi in &w {
            simplex.add_mul(1.0, wi);
        }
        pb.add_constraint(constraint!(simplex == 1.0));
        for s in 0..n {
            let f = phi.row(s);
            for row in mdp.rows_of(s) {
                let mut e = Expression::with_capacity(8 + k);
                e.add_mul(1.0, vv[s]);
                let (ns, ps) = mdp.successors(row);
                for (&j, &p) in ns.iter().zip(ps) {
                    e.add_mul(-g * p, vv[j as usize]);
                }
                for (i, &fi) in f.iter().enumerate() {
                    if fi != 0.0 {
                        e.add_mul(-fi, w[i]);
                    }
                }
                pb.add_constraint(constraint!(e >= 0.0));
            }
        }
        let sol = pb.solve().map_err(|e| Error::Solver {
            method,
            reason: format!("dual: {e}"),
        })?;
        Ok(w.iter().map(|&wi| sol.value(wi)).collect())
    }
}

struct PrimalAnswer {
    value: f64,
    occupancy: Vec<f64>,
    duals: Option<Vec<f64>>,
}

fn check_clarabel(sol: &ClarabelSolution, method: &'static str, what: &str) -> Result<()> {
    let raw = sol.inner();
    if raw.status != ::clarabel::solver::SolverStatus::Solved {
        return Err(Error::Solver {
            method,
            reason: format!(
                "{what}: solver status {:?} after {} iterations (only Solved is accepted; primal residual {:e}, dual residual {:e})",
                raw.status, raw.iterations, raw.r_prim, raw.r_dual
            ),
        });
    }
    Ok(())
}
