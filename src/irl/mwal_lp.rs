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
//! Backends, both through good_lp: [`LpBackend::Clarabel`] (interior point; the LP's answer is
//! the result, so its raw status must be `Solved` by the crate's acceptance policy,
//! `optim::conic`; the weights are the duals of the primal) and [`LpBackend::Microlp`] (simplex; no duals, so the dual LP is solved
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
//!     let out = Lpal::default().with_backend(backend).fit(&mdp, &mu_e)?;
//!     assert!((out.value - 1.0 / 3.0).abs() < 1e-7);
//!     assert!(out.lower_bound <= 1.0 / 3.0 + 1e-12 && 1.0 / 3.0 <= out.upper_bound + 1e-12);
//!     assert!(out.upper_bound - out.lower_bound < 1e-6);
//! }
//! # Ok::<(), apprentice::Error>(())
//! ```

use good_lp::{constraint, variable, Expression, ProblemVariables};

use super::apprenticeship::{checked_features, clean_simplex, given_or_estimated, measure};
use super::{ExpertData, LearnedReward, Termination};
use crate::error::{ensure_finite, Error, Result};
use crate::mdp::{FeatureMap, Mdp, Policy};
use crate::measure::policy_from_occupancy;
use crate::numeric::dot;
use crate::optim::conic::{solve_lp, Acceptance, Lp, LpRun, LpSolver, Sense};
use crate::plan::lp::flow_residual;
use crate::plan::{LpBackend, PolicyIteration};

/// Settings of the LPAL linear program: `Lpal::default().with_backend(b)`, then
/// [`Lpal::fit`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct Lpal {
    /// Solver backend.
    pub backend: LpBackend,
    /// Clarabel's gap and feasibility tolerances (default: clarabel's 1e-8 gap and good_lp's
    /// 1e-9 feasibility).
    pub clarabel_tolerance: Option<f64>,
    /// Clarabel's iteration limit (default clarabel's 200); hitting it is an error.
    pub clarabel_max_iterations: Option<u32>,
}

/// The LPAL answer with its certificates.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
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
    /// The reward `w·φ` at the game's optimal weights `w ∈ Δ_k` (the duals of the feature
    /// constraints; [`LearnedReward::weights`]).
    pub reward: LearnedReward,
    /// [`Termination::Solved`] (the LP returned an optimal solution; failures are errors).
    pub termination: Termination,
    /// Interior-point iterations of the primal (0 for microlp, which does not report them).
    pub iterations: usize,
    /// Certified `max_π w·μ(π) − w·μ_E ≥ v*` at the returned `w` (policy iteration's upper
    /// bound on `V*_w`).
    pub upper_bound: f64,
    /// `max_{s'} |Σ_a x(s',a) − γ Σ P x − ρ(s')|`, computed by us.
    pub flow_residual: f64,
    /// Backend used.
    pub backend: LpBackend,
}

super::apprenticeship::impl_irl_method!(Lpal, |_| "lpal");

impl Lpal {
    super::apprenticeship::lp_solver_settings!();

    fn method(&self) -> &'static str {
        match self.backend {
            LpBackend::Clarabel => "lpal (clarabel)",
            LpBackend::Microlp => "lpal (microlp)",
        }
    }

    /// The LP solver with `backend` (the answer is the result: [`Acceptance::Solved`]).
    fn solver(&self, backend: LpBackend) -> LpSolver {
        LpSolver {
            backend,
            control: self.clarabel(),
            acceptance: Acceptance::Solved,
            method: self.method(),
        }
    }

    /// Checks the settings (`clarabel_tolerance` positive and finite, `clarabel_max_iterations`
    /// at least 1, when given).
    pub fn check(&self) -> Result<()> {
        self.clarabel().check()
    }

    /// Solves the LP (and, for microlp, its dual) for the expert's feature expectations (given,
    /// exact from a policy, or estimated from demonstrations on the model with their empirical
    /// start distribution, [`ExpertData::feature_expectations`]), then certifies the bracket.
    pub fn fit<'a>(&self, mdp: &Mdp, expert: impl Into<ExpertData<'a>>) -> Result<LpalOutcome> {
        self.check()?;
        let given = given_or_estimated(mdp, expert.into(), "lpal")?;
        let (mdp, expert): (&Mdp, &[f64]) = (&given.model, &given.mu);
        let phi = checked_features(mdp, expert, "lpal")?;
        let method = self.method();
        let (
            PrimalAnswer {
                value,
                occupancy,
                duals,
            },
            iterations,
        ) = self.primal(mdp, phi, expert)?;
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
            reward: LearnedReward::linear(mdp, weights)?,
            termination: Termination::Solved,
            iterations,
            upper_bound,
            flow_residual,
            backend: self.backend,
        })
    }

    /// The primal LP: `v`, `x`, and the duals of the feature constraints when available.
    fn primal(&self, mdp: &Mdp, phi: &FeatureMap, expert: &[f64]) -> Result<(PrimalAnswer, usize)> {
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
        let mut constraints: Vec<_> = flows
            .into_iter()
            .zip(rho)
            .map(|(e, &r)| constraint!(e == r))
            .collect();
        constraints.extend(
            feats
                .into_iter()
                .zip(expert)
                .map(|(e, &me)| constraint!(e <= -me)),
        );
        let mut wanted = x.clone();
        wanted.push(v);
        let lp = Lp {
            vars,
            sense: Sense::Maximise,
            objective: v.into(),
            constraints,
        };
        let LpRun {
            mut values,
            duals,
            iterations,
            ..
        } = self.solve(lp, &wanted, true, "primal")?;
        let value = values.pop().expect("v is wanted");
        // Shadow prices of `v − μ_i(x) ≤ −μ_{E,i}` in a maximisation: ≥ 0, and their sum is v's
        // objective coefficient 1 (stationarity in v). They are the last k constraints.
        let duals = duals.map(|d| d[n..].to_vec());
        Ok((
            PrimalAnswer {
                value,
                occupancy: values,
                duals,
            },
            iterations as usize,
        ))
    }

    /// [`solve_lp`] with this backend.
    fn solve(
        &self,
        lp: Lp,
        wanted: &[good_lp::Variable],
        duals: bool,
        what: &str,
    ) -> Result<LpRun> {
        solve_lp(lp, wanted, duals, self.solver(self.backend), what)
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
        let mut simplex = Expression::with_capacity(k);
        for &wi in &w {
            simplex.add_mul(1.0, wi);
        }
        let mut constraints = vec![constraint!(simplex == 1.0)];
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
                constraints.push(constraint!(e >= 0.0));
            }
        }
        let lp = Lp {
            vars,
            sense: Sense::Minimise,
            objective: obj,
            constraints,
        };
        // Solved with microlp whatever the backend (clarabel reads the weights as duals of the
        // primal and never reaches here).
        let run = solve_lp(lp, &w, false, self.solver(LpBackend::Microlp), "dual")?;
        Ok(run.values)
    }
}

struct PrimalAnswer {
    value: f64,
    occupancy: Vec<f64>,
    duals: Option<Vec<f64>>,
}
