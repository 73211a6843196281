//! Occupancy measures by exact solves and forward dynamic programming (docs/theory.md §0, §1.7–1.8;
//! `proofs/occupancy_identities.md`).
//!
//! **Discounted** ([`OccupancyMeasure`]): the state occupancy solves the flow equation
//! `(I − γP_πᵀ) d_S = (1−γ) ρ`, i.e. `d_S = (1−γ)(I − γP_πᵀ)⁻¹ρ`, by
//! [`solve_discounted`] on
//! [`transpose`]`(P_π)`; then `d(s,a) = d_S(s) π(a|s)`. Both are
//! normalised (sum to 1); `x = d/(1−γ)` is the unnormalised occupancy. The residual of the solve
//! is reported, and since `‖(I − γP_πᵀ)⁻¹‖₁ = ‖(I − γP_π)⁻¹‖∞ ≤ 1/(1−γ)`, the proven error is
//! `‖d_S − d^π_S‖₁ ≤ ‖residual‖₁/(1−γ)` (plus a rounding allowance), reported as `l1_bound`; it
//! also bounds `‖d − d^π‖₁` over state-action pairs. Entries may be negative by at most that
//! much. Identities (docs/theory.md §1.8): flow `d(s') = (1−γ)ρ(s') + γ Σ_{s,a} P(s'|s,a) d(s,a)`; value
//! `J(π) = ⟨d, r⟩/(1−γ) = ρᵀV^π`; features `μ(π) = Σ_s x(s) φ(s)`, so `J = w·μ` when `r = w·φ`.
//! Cost: one sparse solve (LU O(fill-in), or Krylov O(nnz) per iteration).
//!
//! **Per-episode mixtures** ([`mixture_occupancy`]): drawing `π_i` with probability `λ_i` once at
//! `t = 0` gives `d = Σ_i λ_i d^{π_i}` and `μ = Σ_i λ_i μ(π_i)`; the **stationarisation**
//! ([`stationarise`]) `π̄(a|s) = Σ_i λ_i d_i(s,a) / Σ_i λ_i d_i(s)` (uniform where the
//! denominator is 0) is a Markov policy with exactly `d^{π̄} = Σ_i λ_i d_i` (Syed, Bowling &
//! Schapire 2008). A *per-step* mixture `Σ_i λ_i π_i(a|s)` is a different policy whose return is
//! in general **not** `Σ λ_i J(π_i)`.
//!
//! **Finite horizon** ([`finite_horizon_occupancy`]): `d^0 = ρ`, `d^t(s,a) = d^t(s) π_t(a|s)`,
//! `d^{t+1}(s') = Σ_{s,a} d^t(s,a) P(s'|s,a)`: each step is a probability distribution.
//! Cost: O(T · nnz).
//!
//! ```
//! use apprentice::mdp::{Mdp, Policy, Rewards};
//! use apprentice::measure::occupancy;
//! // Two states, one action each: 0 → 1, 1 → 1. From ρ = δ_0: d_S = (1−γ, γ).
//! let mdp = Mdp::builder(2, 1).transition(0, 0, 1, 1.0).transition(1, 0, 1, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0, 1.0])).discount(0.9)
//!     .initial(vec![1.0, 0.0]).build()?;
//! let d = occupancy(&mdp, &Policy::Deterministic(vec![0, 0]))?;
//! assert!((d.state[0] - 0.1).abs() < 1e-12 && (d.state[1] - 0.9).abs() < 1e-12);
//! assert!((d.value(mdp.rewards()) - 9.0).abs() < 1e-9);   // J = ⟨d, r⟩/(1−γ) = γ/(1−γ)
//! assert!(d.l1_bound < 1e-12);
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::error::{Error, ModelError, PolicyError, Result};
use crate::mdp::features::FeatureDomain;
use crate::mdp::policy::POLICY_SUM_TOLERANCE;
use crate::mdp::{FeatureMap, Mdp, NonStationaryPolicy, Policy};
use crate::plan::linear::{solve_discounted, transpose, LinearSolver};

/// Settings of the discounted occupancy solve, checked by [`OccupancyMeasure::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct OccupancyMeasure {
    /// Linear solver (default: automatic choice).
    pub solver: LinearSolver,
    /// Target for the residual `‖(1−γ)ρ − (I − γP_πᵀ) d_S‖∞`, relative to `(1−γ)·max ρ`;
    /// default 1e-12.
    pub relative_residual: f64,
}

impl Default for OccupancyMeasure {
    fn default() -> Self {
        OccupancyMeasure {
            solver: LinearSolver::Auto,
            relative_residual: 1e-12,
        }
    }
}

/// A discounted occupancy measure with its evidence.
#[derive(Debug, Clone, PartialEq)]
pub struct Occupancy {
    /// The discount `γ` of the model.
    pub discount: f64,
    /// Normalised state occupancy `d_S` (sums to 1).
    pub state: Vec<f64>,
    /// Normalised state-action occupancy `d(s,a)` per row (sums to 1).
    pub state_action: Vec<f64>,
    /// `‖(1−γ)ρ − (I − γP_πᵀ) d_S‖∞` of the solve.
    pub residual: f64,
    /// Proven `‖state − d^π_S‖₁ ≤ l1_bound` (also bounds the state-action error in ℓ₁).
    pub l1_bound: f64,
    /// Engine used.
    pub solver: LinearSolver,
    /// Krylov iterations and polishing sweeps (0 for a clean LU solve).
    pub iterations: usize,
}

impl Occupancy {
    /// Unnormalised state occupancy `x_S = d_S/(1−γ)` (sums to `1/(1−γ)`).
    pub fn unnormalised_state(&self) -> Vec<f64> {
        let c = 1.0 / (1.0 - self.discount);
        self.state.iter().map(|d| d * c).collect()
    }
    /// Unnormalised state-action occupancy `x = d/(1−γ)`: the LP dual variable.
    pub fn unnormalised_state_action(&self) -> Vec<f64> {
        let c = 1.0 / (1.0 - self.discount);
        self.state_action.iter().map(|d| d * c).collect()
    }
    /// `J = ⟨d, r⟩/(1−γ)` for per-row rewards `r`.
    pub fn value(&self, rewards: &[f64]) -> f64 {
        assert_eq!(rewards.len(), self.state_action.len(), "one reward per row");
        let s: f64 = self
            .state_action
            .iter()
            .zip(rewards)
            .map(|(d, r)| d * r)
            .sum();
        s / (1.0 - self.discount)
    }
    /// Feature expectations `μ = Σ_s x(s) φ(s)` (state features) or `Σ_{s,a} x(s,a) φ(s,a)`
    /// (state-action features), unnormalised.
    pub fn feature_expectations(&self, features: &FeatureMap) -> Result<Vec<f64>> {
        let x = match features.domain() {
            FeatureDomain::States => self.unnormalised_state(),
            FeatureDomain::Rows => self.unnormalised_state_action(),
        };
        if features.len() != x.len() {
            return Err(ModelError::Length {
                field: "features (rows)",
                expected: x.len(),
                found: features.len(),
            }
            .into());
        }
        Ok(features.weighted_sum(&x))
    }
}

impl OccupancyMeasure {
    /// Sets the linear solver.
    pub fn with_solver(mut self, solver: LinearSolver) -> Self {
        self.solver = solver;
        self
    }
    /// Sets the target residual (relative to `(1−γ)·max ρ`).
    pub fn with_relative_residual(mut self, relative_residual: f64) -> Self {
        self.relative_residual = relative_residual;
        self
    }

    /// Checks the settings: a positive finite `relative_residual`. The error names the field.
    pub fn check(&self) -> Result<()> {
        crate::plan::check_tolerance("relative_residual", self.relative_residual)
    }

    /// The discounted occupancy of a stationary (deterministic or stochastic) policy.
    pub fn compute(&self, mdp: &Mdp, policy: &Policy) -> Result<Occupancy> {
        self.check()?;
        crate::plan::require_discounted(mdp, "the discounted occupancy measure")?;
        policy.check(mdp)?;
        let g = mdp.discount();
        let p = policy.transition_matrix(mdp);
        let pt = transpose(&p);
        let b: Vec<f64> = mdp.initial().iter().map(|r| (1.0 - g) * r).collect();
        let bmax = b.iter().fold(0.0f64, |m, x| m.max(*x));
        let target = self.relative_residual * bmax;
        let (state, rep) = solve_discounted(&pt, g, &b, self.solver, target)?;
        crate::error::ensure_finite(&state, "occupancy measure")?;
        // ℓ₁ residual r = b − d + γ P_πᵀ d, computed from P_π's rows (a second code path).
        let mut res: Vec<f64> = b.iter().zip(&state).map(|(bi, di)| bi - di).collect();
        let (rp, ci, pv) = (p.symbolic().row_ptr(), p.symbolic().col_idx(), p.val());
        let mut col_count = vec![0usize; mdp.n_states()];
        for s in 0..mdp.n_states() {
            for k in rp[s] as usize..rp[s + 1] as usize {
                res[ci[k] as usize] += g * pv[k] * state[s];
                col_count[ci[k] as usize] += 1;
            }
        }
        let l1_res: f64 = res.iter().map(|x| x.abs()).sum();
        let cmax = col_count.iter().copied().max().unwrap_or(0) as f64;
        let d1: f64 = state.iter().map(|x| x.abs()).sum();
        let b1: f64 = b.iter().sum();
        let allowance = 2.0 * (cmax + 3.0) * f64::EPSILON * (b1 + 2.0 * d1);
        let l1_bound = (l1_res + allowance) / (1.0 - g);
        let mut state_action = vec![0.0; mdp.n_rows()];
        for (s, &ds) in state.iter().enumerate() {
            policy.for_each_action(mdp, s, |row, pr| state_action[row] = ds * pr);
        }
        Ok(Occupancy {
            discount: g,
            state,
            state_action,
            residual: rep.residual,
            l1_bound,
            solver: rep.solver,
            iterations: rep.iterations,
        })
    }
}

/// [`OccupancyMeasure::compute`] with default settings.
pub fn occupancy(mdp: &Mdp, policy: &Policy) -> Result<Occupancy> {
    OccupancyMeasure::default().compute(mdp, policy)
}

/// Feature expectations `μ(π) = Σ_s x^π(s) φ(s)` with the model's state features (an error if
/// the model has none).
pub fn feature_expectations(mdp: &Mdp, policy: &Policy) -> Result<Vec<f64>> {
    let phi = model_features(mdp)?;
    occupancy(mdp, policy)?.feature_expectations(phi)
}

fn model_features(mdp: &Mdp) -> Result<&FeatureMap> {
    mdp.features().ok_or_else(|| {
        Error::Unsupported(
            "feature expectations need state features, and the model has none (MdpBuilder::features)"
                .into(),
        )
    })
}

fn check_weights(n_policies: usize, weights: &[f64]) -> Result<()> {
    if n_policies == 0 {
        return Err(Error::setting(
            "policies",
            "a mixture needs at least one policy",
        ));
    }
    if weights.len() != n_policies {
        return Err(Error::setting(
            "weights",
            format!("has {} entries for {} policies", weights.len(), n_policies),
        ));
    }
    if let Some(i) = weights.iter().position(|w| !w.is_finite() || *w < 0.0) {
        return Err(Error::setting(
            "weights",
            format!(
                "entry {i} is {}, not a finite non-negative number",
                weights[i]
            ),
        ));
    }
    let sum: f64 = weights.iter().sum();
    if (sum - 1.0).abs() > POLICY_SUM_TOLERANCE {
        return Err(Error::setting("weights", format!("sum to {sum}, not 1")));
    }
    Ok(())
}

/// Occupancy of the per-episode mixture that draws `policies[i]` with probability `weights[i]`
/// at `t = 0`: `d = Σ_i λ_i d^{π_i}`. The residual and the ℓ₁ bound are the λ-weighted sums of
/// the components' (valid by the triangle inequality).
pub fn mixture_occupancy(mdp: &Mdp, policies: &[Policy], weights: &[f64]) -> Result<Occupancy> {
    check_weights(policies.len(), weights)?;
    let mut out = Occupancy {
        discount: mdp.discount(),
        state: vec![0.0; mdp.n_states()],
        state_action: vec![0.0; mdp.n_rows()],
        residual: 0.0,
        l1_bound: 0.0,
        solver: LinearSolver::Auto,
        iterations: 0,
    };
    for (i, (p, &w)) in policies.iter().zip(weights).enumerate() {
        let d = occupancy(mdp, p)?;
        for (o, x) in out.state.iter_mut().zip(&d.state) {
            *o += w * x;
        }
        for (o, x) in out.state_action.iter_mut().zip(&d.state_action) {
            *o += w * x;
        }
        out.residual += w * d.residual;
        out.l1_bound += w * d.l1_bound;
        out.iterations += d.iterations;
        if i == 0 {
            out.solver = d.solver;
        }
    }
    Ok(out)
}

/// Feature expectations of a per-episode mixture, `Σ_i λ_i μ(π_i)`, with the model's features.
pub fn mixture_feature_expectations(
    mdp: &Mdp,
    policies: &[Policy],
    weights: &[f64],
) -> Result<Vec<f64>> {
    let phi = model_features(mdp)?;
    mixture_occupancy(mdp, policies, weights)?.feature_expectations(phi)
}

/// The stationary policy `π(a|s) = x(s,a)/Σ_b x(s,b)` of any (normalised or not) state-action
/// occupancy `x`; uniform where `Σ_b x(s,b) = 0`. Entries may be negative by rounding only
/// (at most `1e-9 · Σ|x|`; they are treated as 0); larger negative entries are an error.
pub fn policy_from_occupancy(mdp: &Mdp, x: &[f64]) -> Result<Policy> {
    if x.len() != mdp.n_rows() {
        return Err(PolicyError::Length {
            what: "state-action occupancies",
            expected: mdp.n_rows(),
            found: x.len(),
        }
        .into());
    }
    crate::error::ensure_finite(x, "state-action occupancy")?;
    let mass: f64 = x.iter().map(|v| v.abs()).sum();
    if let Some(i) = x.iter().position(|v| *v < -1e-9 * mass.max(1.0)) {
        return Err(Error::setting(
            "occupancy",
            format!("entry {i} is {}, an occupancy must be non-negative", x[i]),
        ));
    }
    let mut probs = vec![0.0; mdp.n_rows()];
    for s in 0..mdp.n_states() {
        let rows = mdp.rows_of(s);
        let total: f64 = x[rows.clone()].iter().map(|v| v.max(0.0)).sum();
        if total > 0.0 {
            for row in rows {
                probs[row] = x[row].max(0.0) / total;
            }
        } else {
            let u = 1.0 / rows.len() as f64;
            for row in rows {
                probs[row] = u;
            }
        }
    }
    Ok(Policy::stochastic(mdp, probs)?)
}

/// The stationarisation `π̄(a|s) = Σ_i λ_i d_i(s,a) / Σ_i λ_i d_i(s)` of a per-episode mixture
/// (uniform where the denominator is 0): a Markov policy with `d^{π̄} = Σ_i λ_i d^{π_i}`.
///
/// ```
/// use apprentice::envs::Garnet;
/// use apprentice::mdp::Policy;
/// use apprentice::measure::{mixture_occupancy, occupancy, stationarise};
/// let mdp = Garnet::new(6, 2, 3).seed(1).build()?;
/// let pols = [Policy::Deterministic(vec![0; 6]), Policy::Deterministic(vec![1; 6])];
/// let pbar = stationarise(&mdp, &pols, &[0.3, 0.7])?;
/// let mix = mixture_occupancy(&mdp, &pols, &[0.3, 0.7])?;
/// let d = occupancy(&mdp, &pbar)?;
/// for (a, b) in d.state_action.iter().zip(&mix.state_action) {
///     assert!((a - b).abs() < 1e-12);
/// }
/// # Ok::<(), apprentice::Error>(())
/// ```
pub fn stationarise(mdp: &Mdp, policies: &[Policy], weights: &[f64]) -> Result<Policy> {
    let mix = mixture_occupancy(mdp, policies, weights)?;
    policy_from_occupancy(mdp, &mix.state_action)
}

/// Per-step state and state-action distributions over a finite horizon.
#[derive(Debug, Clone, PartialEq)]
pub struct FiniteHorizonOccupancy {
    /// The horizon `T`.
    pub horizon: usize,
    /// `d^t(s)` for `t = 0..T` (each sums to 1).
    pub states: Vec<Vec<f64>>,
    /// `d^t(s,a) = d^t(s) π_t(a|s)` per row for `t = 0..T`.
    pub state_actions: Vec<Vec<f64>>,
}

impl FiniteHorizonOccupancy {
    /// The average state distribution `d_π = (1/T) Σ_t d^t` (Ross et al.'s `d_π`).
    pub fn average_state(&self) -> Vec<f64> {
        let mut out = vec![0.0; self.states.first().map_or(0, Vec::len)];
        let c = 1.0 / self.horizon as f64;
        for d in &self.states {
            for (o, x) in out.iter_mut().zip(d) {
                *o += c * x;
            }
        }
        out
    }
    /// `J = Σ_t γ^t ⟨d^t, r⟩` for per-row rewards `r` and discount `γ` (1 for undiscounted).
    pub fn value(&self, rewards: &[f64], discount: f64) -> f64 {
        let mut w = 1.0;
        let mut j = 0.0;
        for d in &self.state_actions {
            j += w * d.iter().zip(rewards).map(|(a, b)| a * b).sum::<f64>();
            w *= discount;
        }
        j
    }
    /// `μ = Σ_t γ^t Σ_s d^t(s) φ(s)` (state features) or the state-action analogue.
    pub fn feature_expectations(&self, features: &FeatureMap, discount: f64) -> Result<Vec<f64>> {
        let mut out = vec![0.0; features.dim()];
        let mut w = 1.0;
        for t in 0..self.horizon {
            let d = match features.domain() {
                FeatureDomain::States => &self.states[t],
                FeatureDomain::Rows => &self.state_actions[t],
            };
            if features.len() != d.len() {
                return Err(ModelError::Length {
                    field: "features (rows)",
                    expected: d.len(),
                    found: features.len(),
                }
                .into());
            }
            for (o, m) in out.iter_mut().zip(features.weighted_sum(d)) {
                *o += w * m;
            }
            w *= discount;
        }
        Ok(out)
    }
}

/// Per-step distributions of a non-stationary policy by forward DP from `ρ`. The horizon is the
/// number of policy steps, which must equal the model's horizon when the model has one.
pub fn finite_horizon_occupancy(
    mdp: &Mdp,
    policy: &NonStationaryPolicy,
) -> Result<FiniteHorizonOccupancy> {
    let horizon = policy.check_own_horizon(mdp)?;
    let n = mdp.n_states();
    let mut states = Vec::with_capacity(horizon);
    let mut state_actions = Vec::with_capacity(horizon);
    let mut d = mdp.initial().to_vec();
    for (t, pi) in policy.steps.iter().enumerate() {
        let mut da = vec![0.0; mdp.n_rows()];
        let mut next = vec![0.0; n];
        for (s, &ds) in d.iter().enumerate() {
            if ds == 0.0 {
                continue;
            }
            pi.for_each_action(mdp, s, |row, pr| {
                let w = ds * pr;
                da[row] = w;
                let (ns, ps) = mdp.successors(row);
                for (&j, &p) in ns.iter().zip(ps) {
                    next[j as usize] += w * p;
                }
            });
        }
        crate::error::ensure_finite(&next, &format!("finite-horizon occupancy, step {t}"))?;
        states.push(std::mem::replace(&mut d, next));
        state_actions.push(da);
    }
    Ok(FiniteHorizonOccupancy {
        horizon,
        states,
        state_actions,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::Garnet;

    #[test]
    fn errors_are_typed() {
        let m = Garnet::new(4, 2, 2).seed(1).build().unwrap();
        let p = Policy::uniform(&m);
        assert!(matches!(
            feature_expectations(&m, &p),
            Err(Error::Unsupported(_))
        ));
        assert!(matches!(
            occupancy(&m, &Policy::Deterministic(vec![0; 3])),
            Err(Error::Policy(PolicyError::Length { .. }))
        ));
        let bad = OccupancyMeasure {
            relative_residual: -1.0,
            ..Default::default()
        };
        assert!(matches!(
            bad.compute(&m, &p),
            Err(Error::Setting {
                name: "relative_residual",
                ..
            })
        ));
        for w in [
            vec![0.5],
            vec![0.7, 0.7],
            vec![f64::NAN, 1.0],
            vec![-0.5, 1.5],
        ] {
            assert!(matches!(
                mixture_occupancy(&m, &[p.clone(), p.clone()], &w),
                Err(Error::Setting {
                    name: "weights",
                    ..
                })
            ));
        }
        assert!(matches!(
            mixture_occupancy(&m, &[], &[]),
            Err(Error::Setting {
                name: "policies",
                ..
            })
        ));
        assert!(policy_from_occupancy(&m, &[0.0; 3]).is_err());
        let mut x = vec![0.1; m.n_rows()];
        x[0] = f64::INFINITY;
        assert!(matches!(
            policy_from_occupancy(&m, &x),
            Err(Error::NonFinite { .. })
        ));
        x[0] = -0.1;
        assert!(matches!(
            policy_from_occupancy(&m, &x),
            Err(Error::Setting {
                name: "occupancy",
                ..
            })
        ));
        let fh = m.with_horizon(Some(2)).unwrap();
        assert!(finite_horizon_occupancy(&fh, &NonStationaryPolicy::repeat(p.clone(), 3)).is_err());
        assert!(finite_horizon_occupancy(&fh, &NonStationaryPolicy { steps: vec![] }).is_err());
    }

    #[test]
    fn uniform_where_unvisited() {
        // ρ = δ_0, state 0 absorbing: state 1 is never visited.
        let m = Mdp::builder(2, 2)
            .transitions_rows(vec![
                vec![(0, 1.0)],
                vec![(0, 1.0)],
                vec![(1, 1.0)],
                vec![(0, 1.0)],
            ])
            .rewards(crate::mdp::Rewards::PerRow(vec![0.0; 4]))
            .discount(0.9)
            .initial(vec![1.0, 0.0])
            .build()
            .unwrap();
        let pi = stationarise(
            &m,
            &[
                Policy::Deterministic(vec![0, 0]),
                Policy::Deterministic(vec![1, 1]),
            ],
            &[0.25, 0.75],
        )
        .unwrap();
        assert_eq!(pi.action_probs(&m, 0), vec![0.25, 0.75]);
        assert_eq!(pi.action_probs(&m, 1), vec![0.5, 0.5]);
    }
}
