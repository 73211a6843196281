//! The feasibility gap of state-action counts: how far they are from every occupancy measure
//! a policy of the model can produce (`proofs/feasibility_gap.md`).
//!
//! **Discounted** (`γ < 1`, no horizon): the occupancies of the model's policies from a start
//! distribution `μ₀` are exactly the `x(s,a) ≥ 0` with the flow constraints
//! `Σ_a x(s',a) = μ₀(s') + γ Σ_{s,a} P(s'|s,a) x(s,a)` for every `s'` (docs/theory.md §1.7, the LP dual
//! of planning), and the gap of counts `c` is the linear program
//!
//! ```text
//! gap(c) = min Σ_{(s,a)} (e⁺(s,a) + e⁻(s,a))
//!          s.t. x(s,a) − e⁺(s,a) + e⁻(s,a) = c(s,a),   x, e⁺, e⁻ ≥ 0,   flow constraints on x,
//! ```
//!
//! i.e. the least ℓ1 distance `min_π ‖x^π − c‖₁` (the slacks `e^±` are the positive and negative
//! parts of `x − c`).
//!
//! **Finite horizon** `T` (discount `γ ≤ 1`): per-step distributions `x_t(s,a) ≥ 0` with
//! `Σ_a x_0(s,a) = μ₀(s)` and `Σ_a x_{t+1}(s',a) = Σ_{s,a} P(s'|s,a) x_t(s,a)`, compared through
//! the discounted aggregate `Σ_{t<T} γ^t x_t(s,a)` (the quantity that the empirical counts of
//! MCE and MaxEnt estimate): `gap(c) = min ‖Σ_t γ^t x_t − c‖₁`.
//!
//! The gap is 0 exactly when `c` is the occupancy of some (possibly non-stationary, for a
//! horizon) policy, and in general it is the mass that no policy can place where the counts
//! put it; empirical counts of sampled demonstrations under stochastic dynamics usually have a
//! positive gap, which is why the unregularised MCE dual is unbounded for them
//! (`proofs/mce_irl.md`, item 5). For trajectories cut after `L` steps, the discounted counts
//! also miss the tail mass `γ^L/(1−γ)`, which is part of the gap.
//!
//! **Numerics.** The LP is solved by clarabel (interior point) after scaling to unit mass (the
//! counts, `μ₀` and the unknowns divided by `M = 1/(1−γ)`, or `Σ_{t<T} γ^t`), then undoing the
//! scale. The returned [`gap`](FeasibilityGap::gap) does not rest on the solver's tolerance: it is
//! `‖x^π − c‖₁` for an explicit policy `π` read off the LP's `x` (`π(a|s) ∝ x(s,a)`, uniform
//! where `Σ_a x(s,a) = 0`) whose occupancy is recomputed exactly (one sparse solve, or the
//! forward recursion), so it is an achieved distance: an upper bound on the true gap, within the
//! solver's accuracy (≈ 1e-8 of `M`) of the LP optimum [`lp_value`](FeasibilityGap::lp_value).
//! Cost: one LP with `3·rows` unknowns (`(T + 2)·rows` with a horizon) and `S + rows`
//! equality constraints (`T·S + rows`).
//!
//! ```
//! use apprentice::mdp::{Mdp, Rewards};
//! use apprentice::measure::feasibility::feasibility_gap;
//! // State 0: action 0 stays, action 1 moves to the absorbing state 1; γ = 1/2, start in 0.
//! // Counts that move to state 1 but never appear there are impossible: every policy that puts
//! // q on (0, 1) puts γq/(1−γ) = q on state 1, and the closest occupancy is (0, 1, 1).
//! let mdp = Mdp::builder(2, 2)
//!     .transition(0, 0, 0, 1.0).transition(0, 1, 1, 1.0)
//!     .transition(1, 0, 1, 1.0).transition(1, 1, 1, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0, 0.0])).discount(0.5).initial(vec![1.0, 0.0])
//!     .build()?;
//! let gap = feasibility_gap(&mdp, &[0.0, 1.0, 0.0, 0.0], None)?;
//! assert!((gap.gap - 1.0).abs() < 1e-6);
//! # Ok::<(), apprentice::Error>(())
//! ```

use good_lp::{clarabel, variable, Expression, ProblemVariables, Solution as _, SolverModel};

use crate::demos::{empirical_initial, Demonstrations};
use crate::error::{ensure_finite, Error, Result};
use crate::irl::reward_model::RewardModel;
use crate::mdp::{Mdp, NonStationaryPolicy, Policy};
use crate::measure::{finite_horizon_occupancy, OccupancyMeasure};

/// The feasibility gap of counts, with the policy that achieves it.
#[derive(Debug, Clone, PartialEq)]
pub struct FeasibilityGap {
    /// `‖x^π − c‖₁` for the explicit policy [`policy`](Self::policy), recomputed exactly: an
    /// achieved distance (an upper bound on the gap, equal to it within the LP's accuracy).
    pub gap: f64,
    /// The LP optimum as the solver returned it (unscaled).
    pub lp_value: f64,
    /// `Σ c(s,a)`, the counts' total mass (for scale; `1/(1−γ)` for an infinite discounted
    /// occupancy).
    pub counts_mass: f64,
    /// `Some(T)` when the finite-horizon set was used.
    pub horizon: Option<usize>,
    /// The policy read off the LP: one table per step with a horizon, one without.
    pub policy: Vec<Policy>,
}

/// The feasibility gap of state-action `counts` (one per row) on `mdp` from the model's start
/// distribution: discounted when `horizon` is `None` (the model must then have `γ < 1`), else
/// over `T = horizon` steps with the model's `γ` (module docs).
///
/// Errors: counts of the wrong length, negative or non-finite; a horizon of 0; an
/// undiscounted model without a horizon; an LP too large for the memory budget; a solver
/// status other than `Solved` or `AlmostSolved`.
pub fn feasibility_gap(
    mdp: &Mdp,
    counts: &[f64],
    horizon: Option<usize>,
) -> Result<FeasibilityGap> {
    if counts.len() != mdp.n_rows() {
        return Err(Error::Shape {
            what: "state-action counts",
            expected: mdp.n_rows(),
            found: counts.len(),
        });
    }
    ensure_finite(counts, "state-action counts")?;
    if let Some(row) = counts.iter().position(|&c| c < 0.0) {
        return Err(Error::setting(
            "counts",
            format!("row {row} has the negative count {}", counts[row]),
        ));
    }
    let g = mdp.discount();
    let steps = match horizon {
        Some(0) => return Err(Error::setting("horizon", "must be at least 1")),
        Some(t) => t,
        None if g < 1.0 => 1,
        None => {
            return Err(Error::Unsupported(
                "the feasibility gap of an undiscounted model needs a horizon".into(),
            ))
        }
    };
    let rows = mdp.n_rows();
    let n = mdp.n_states();
    // Unknowns (x per step, e⁺, e⁻) and their constraint entries: ~200 bytes each in the
    // solver's KKT system, checked before anything is built.
    let unknowns = (steps as u64 + 2).saturating_mul(rows as u64);
    crate::budget::check_budget(
        &format!("the feasibility-gap LP ({steps} step(s) × {rows} state-action rows)"),
        unknowns.saturating_mul(256),
    )?;
    // Unit mass: M = 1/(1−γ) (discounted) or Σ_{t<T} γ^t.
    let (mass, weights): (f64, Vec<f64>) = match horizon {
        None => (1.0 / (1.0 - g), vec![1.0]),
        Some(t) => {
            let w: Vec<f64> = (0..t)
                .scan(1.0, |p, _| {
                    let x = *p;
                    *p *= g;
                    Some(x)
                })
                .collect();
            (w.iter().sum(), w)
        }
    };
    let mut vars = ProblemVariables::new();
    let x: Vec<Vec<_>> = (0..steps)
        .map(|_| vars.add_vector(variable().min(0.0), rows))
        .collect();
    let ep = vars.add_vector(variable().min(0.0), rows);
    let em = vars.add_vector(variable().min(0.0), rows);
    let mut objective = Expression::with_capacity(2 * rows);
    for r in 0..rows {
        objective.add_mul(1.0, ep[r]);
        objective.add_mul(1.0, em[r]);
    }
    let mut pb = vars.minimise(objective).using(clarabel);
    let rho = mdp.initial();
    // Flow, in units of probability mass.
    for t in 0..steps {
        let mut flow: Vec<Expression> = (0..n).map(|_| Expression::default()).collect();
        for s in 0..n {
            for row in mdp.rows_of(s) {
                flow[s].add_mul(1.0, x[t][row]);
                // Discounted: Σ_a d(s',a) − γ Σ P d = (1−γ) μ₀(s'), d = (1−γ) x. With a
                // horizon, step t + 1's flow receives step t's mass (added below).
                if horizon.is_none() {
                    let (ns, ps) = mdp.successors(row);
                    for (&j, &p) in ns.iter().zip(ps) {
                        flow[j as usize].add_mul(-g * p, x[t][row]);
                    }
                }
            }
        }
        if horizon.is_some() && t > 0 {
            for s in 0..n {
                for row in mdp.rows_of(s) {
                    let (ns, ps) = mdp.successors(row);
                    for (&j, &p) in ns.iter().zip(ps) {
                        flow[j as usize].add_mul(-p, x[t - 1][row]);
                    }
                }
            }
        }
        for (s, e) in flow.into_iter().enumerate() {
            let rhs = match (horizon, t) {
                (None, _) => (1.0 - g) * rho[s],
                (Some(_), 0) => rho[s],
                (Some(_), _) => 0.0,
            };
            pb.add_constraint(e.eq(rhs));
        }
    }
    // Σ_t (γ^t/M) x_t − e⁺ + e⁻ = c/M (discounted: x is already the normalised d).
    for r in 0..rows {
        let mut e = Expression::with_capacity(steps + 2);
        for (t, w) in weights.iter().enumerate() {
            let coefficient = if horizon.is_some() { w / mass } else { 1.0 };
            e.add_mul(coefficient, x[t][r]);
        }
        e.add_mul(-1.0, ep[r]);
        e.add_mul(1.0, em[r]);
        pb.add_constraint(e.eq(counts[r] / mass));
    }
    let sol = pb.solve().map_err(|e| Error::Solver {
        method: "feasibility gap (clarabel)",
        reason: e.to_string(),
    })?;
    // `AlmostSolved` (clarabel's reduced accuracy) is accepted: the reported gap does not rest
    // on the solver's accuracy (it is the distance of an explicit policy's exact occupancy),
    // and `lp_value` is reported beside it.
    crate::optim::conic::check_solution(
        sol.inner(),
        crate::optim::conic::Acceptance::Verified,
        "feasibility gap (clarabel)",
        "feasibility LP",
    )?;
    let lp_value = mass
        * (0..rows)
            .map(|r| sol.value(ep[r]) + sol.value(em[r]))
            .sum::<f64>();
    // The explicit policy π_t(a|s) ∝ max(x_t(s,a), 0), uniform where the mass is 0.
    let policy: Vec<Policy> = x
        .iter()
        .map(|xt| {
            let mut p = vec![0.0; rows];
            for s in 0..n {
                let r = mdp.rows_of(s);
                let total: f64 = r.clone().map(|row| sol.value(xt[row]).max(0.0)).sum();
                for row in r.clone() {
                    p[row] = if total > 0.0 {
                        sol.value(xt[row]).max(0.0) / total
                    } else {
                        1.0 / r.len() as f64
                    };
                }
            }
            Policy::Stochastic(p)
        })
        .collect();
    let achieved: Vec<f64> = match horizon {
        None => OccupancyMeasure::default()
            .compute(mdp, &policy[0])?
            .unnormalised_state_action(),
        Some(t) => {
            let fixed = mdp.with_horizon(Some(t))?;
            let occ = finite_horizon_occupancy(
                &fixed,
                &NonStationaryPolicy {
                    steps: policy.clone(),
                },
            )?;
            let mut out = vec![0.0; rows];
            for (w, d) in weights.iter().zip(&occ.state_actions) {
                for (o, x) in out.iter_mut().zip(d) {
                    *o += w * x;
                }
            }
            out
        }
    };
    let gap = achieved
        .iter()
        .zip(counts)
        .map(|(a, c)| (a - c).abs())
        .sum();
    ensure_finite(&[gap, lp_value], "feasibility gap")?;
    Ok(FeasibilityGap {
        gap,
        lp_value,
        counts_mass: counts.iter().sum(),
        horizon,
        policy,
    })
}

/// The feasibility gap of demonstrations: their empirical discounted state-action counts
/// (`Σ_t γ^t` per visit, averaged over trajectories, cut at the horizon — the counts MCE and
/// MaxEnt match) against the occupancies from their empirical start distribution (the one
/// those fits learn from), over `horizon` steps or discounted ([`feasibility_gap`]).
pub fn demonstrations_feasibility_gap(
    mdp: &Mdp,
    demos: &Demonstrations,
    horizon: Option<usize>,
) -> Result<FeasibilityGap> {
    let counts = RewardModel::StateActions.empirical(mdp, demos, horizon, mdp.discount())?;
    let learn = mdp.with_initial(empirical_initial(mdp, demos)?)?;
    feasibility_gap(&learn, &counts, horizon)
}
