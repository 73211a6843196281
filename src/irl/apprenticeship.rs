//! Shared pieces of the apprenticeship-learning methods (Abbeel & Ng 2004; Syed & Schapire
//! 2008; Syed, Bowling & Schapire 2008): the expert's feature expectations checked against the
//! model's state feature map, exact planning for a linear reward `R = w·φ`, exact feature
//! expectations with a proven error, and the per-episode [`Mixture`] every method returns with
//! its stationarised Markov policy (docs/theory.md §1.8, `proofs/occupancy_identities.md`).
//!
//! Conventions (docs/theory.md §0): `μ(π) = Σ_s x^π(s) φ(s)` with the **unnormalised** occupancy
//! `x = d/(1−γ)`, so `J_w(π) = ρᵀV^π = w·μ(π)` for the state reward `R(s) = w·φ(s)`.

use crate::numeric::dot;
use std::borrow::Cow;
use std::ops::ControlFlow;

use super::{ExpertData, ExpertFeatures};
use crate::error::{ensure_finite, Error, ModelError, Result};
use crate::mdp::features::FeatureDomain;
use crate::mdp::{FeatureMap, Mdp, Policy};
use crate::measure::{occupancy, policy_from_occupancy};
use crate::plan::{PolicyIteration, ValueIteration};

/// `impl IrlMethod` for a settings type whose `fit(mdp, expert)` returns an outcome with
/// `reward`, `policy`, `termination` and `iterations`; `$name` maps the settings to the name.
macro_rules! impl_irl_method {
    ($ty:ty, $name:expr) => {
        impl $crate::irl::IrlMethod for $ty {
            fn name(&self) -> &'static str {
                let name: fn(&$ty) -> &'static str = $name;
                name(self)
            }
            fn fit_expert(
                &self,
                mdp: &$crate::mdp::Mdp,
                expert: $crate::irl::ExpertData<'_>,
            ) -> $crate::error::Result<$crate::irl::IrlFit> {
                let out = self.fit(mdp, expert)?;
                Ok($crate::irl::IrlFit {
                    method: $crate::irl::IrlMethod::name(self),
                    reward: out.reward,
                    policy: out.policy,
                    termination: out.termination,
                    iterations: out.iterations,
                })
            }
        }
    };
}
pub(crate) use impl_irl_method;

/// The LP-backend setters shared by the settings types with fields `backend`,
/// `clarabel_tolerance` and `clarabel_max_iterations`, and their `clarabel()` control.
macro_rules! lp_solver_settings {
    () => {
        /// Sets the LP backend.
        pub fn with_backend(mut self, backend: $crate::plan::LpBackend) -> Self {
            self.backend = backend;
            self
        }
        /// Sets clarabel's gap and feasibility tolerances.
        pub fn with_clarabel_tolerance(mut self, tolerance: f64) -> Self {
            self.clarabel_tolerance = Some(tolerance);
            self
        }
        /// Sets clarabel's iteration limit (hitting it is an error).
        pub fn with_clarabel_max_iterations(mut self, max_iterations: u32) -> Self {
            self.clarabel_max_iterations = Some(max_iterations);
            self
        }
        fn clarabel(&self) -> $crate::optim::conic::ClarabelControl {
            $crate::optim::conic::ClarabelControl {
                tolerance: self.clarabel_tolerance,
                max_iterations: self.clarabel_max_iterations,
            }
        }
    };
}
pub(crate) use lp_solver_settings;

/// An observer called after every round with that round's record; returning
/// `ControlFlow::Break(())` stops the method, whose outcome then says
/// [`Termination::Stopped`](crate::irl::Termination::Stopped) and is still a valid mixture.
pub type RoundObserver<'a, R> = &'a mut dyn FnMut(&R) -> ControlFlow<()>;

/// How each round's policy is computed for the reward `R = w·φ`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Planner {
    /// Howard's policy iteration ([`PolicyIteration`]): stops at a policy no strict improvement
    /// changes, i.e. an optimal policy up to rounding (its certified loss is ≈ 1e-12 relative).
    #[default]
    PolicyIteration,
    /// Value iteration ([`ValueIteration`]) to the certified tolerance `tolerance` on
    /// `‖V − V*‖∞`; the greedy policy's certified loss bound is reported per round and enters the
    /// guarantees (MWAL's `ε_P`).
    ValueIteration {
        /// Target for the certified `‖V − V*‖∞` (absolute, in value units of `w·φ`).
        tolerance: f64,
    },
}

/// A deterministic policy for `R = w·φ` and its certified value loss.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Planned {
    pub policy: Vec<u32>,
    /// Proven `‖V*_w − V^policy_w‖∞`, hence `max_π J_w(π) − J_w(policy) ≤ loss_bound`.
    pub loss_bound: f64,
}

impl Planner {
    /// Checks the planner's settings (`tolerance` must be positive and finite).
    pub fn check(&self) -> Result<()> {
        if let Planner::ValueIteration { tolerance } = *self {
            crate::optim::conic::check_positive("planner_tolerance", tolerance)?;
        }
        Ok(())
    }

    /// A policy (optimal up to the certified loss) for the state reward `w·φ`.
    pub(crate) fn plan(&self, mdp: &Mdp, phi: &FeatureMap, w: &[f64]) -> Result<Planned> {
        ensure_finite(w, "reward weights")?;
        let model = mdp.with_state_rewards(&phi.linear(w))?;
        let sol = match *self {
            Planner::PolicyIteration => PolicyIteration::default().solve(&model)?,
            Planner::ValueIteration { tolerance } => ValueIteration {
                tolerance,
                ..ValueIteration::default()
            }
            .solve(&model)?,
        };
        if !sol.policy_loss_bound.is_finite() {
            return Err(Error::NonFinite {
                context: "policy loss bound of a round's planner".into(),
            });
        }
        Ok(Planned {
            policy: sol.policy,
            loss_bound: sol.policy_loss_bound,
        })
    }
}

/// Checks that the model has state features and that `expert` (the expert's feature
/// expectations μ_E) has one finite entry per feature; returns the feature map.
pub(crate) fn checked_features<'a>(
    mdp: &'a Mdp,
    expert: &[f64],
    method: &str,
) -> Result<&'a FeatureMap> {
    crate::plan::require_discounted(mdp, "apprenticeship learning")?;
    let phi = mdp.features().ok_or_else(|| {
        Error::Unsupported(format!(
            "{method} needs state features φ, and the model has none (MdpBuilder::features)"
        ))
    })?;
    if phi.domain() != FeatureDomain::States {
        return Err(ModelError::BadFeatures {
            reason: format!("{method} needs state features φ(s), not state-action features"),
        }
        .into());
    }
    if phi.len() != mdp.n_states() {
        return Err(ModelError::Length {
            field: "features (rows)",
            expected: mdp.n_states(),
            found: phi.len(),
        }
        .into());
    }
    if expert.len() != phi.dim() {
        return Err(Error::setting(
            "expert_features",
            format!(
                "has {} entries, the model's feature map has {} features",
                expert.len(),
                phi.dim()
            ),
        ));
    }
    if let Some(i) = expert.iter().position(|x| !x.is_finite()) {
        return Err(Error::setting(
            "expert_features",
            format!("entry {i} is {}, not a finite number", expert[i]),
        ));
    }
    Ok(phi)
}

/// The expert's feature expectations and the model to learn on: given ones as they are (the
/// method checks them against the model with its own named errors), otherwise
/// [`ExpertData::feature_expectations`] (exact from a policy; estimated from demonstrations, on
/// the model with their empirical start distribution).
pub(crate) fn given_or_estimated<'m>(
    mdp: &'m Mdp,
    expert: ExpertData<'_>,
    method: &str,
) -> Result<ExpertFeatures<'m>> {
    match expert {
        ExpertData::FeatureExpectations(mu) => Ok(ExpertFeatures {
            mu: mu.to_vec(),
            model: Cow::Borrowed(mdp),
        }),
        other => other.feature_expectations(mdp, method),
    }
}

/// Exact feature expectations of one policy with the evidence needed by the guarantees.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Measured {
    /// `μ(π) = Σ_s x(s) φ(s)` as computed.
    pub features: Vec<f64>,
    /// Proven `‖features − μ(π)‖∞ ≤ error` (occupancy solve error plus summation rounding).
    pub error: f64,
    /// Normalised state-action occupancy `d(s,a)` per row (for the stationarisation).
    pub state_action: Vec<f64>,
}

/// `μ(π)` by one exact occupancy solve. The occupancy's proven `‖d̂_S − d_S‖₁ ≤ l1_bound` gives
/// `|μ̂_i − μ_i| ≤ l1_bound·max|φ_i|/(1−γ)`, plus the rounding of the sum over states.
///
/// On a model with a horizon `T` (e.g. the macro-cell gridworld: 20-step episodes, γ = 0.99)
/// the feature expectations are the truncated ones, `μ_T(π) = Σ_{t<T} γ^t E[φ(s_t)]`, by forward
/// DP — the quantity that `T`-step demonstrations estimate without bias — and `state_action` is
/// the normalised discounted visitation `Σ_t γ^t d_t(s,a)`. (The stationarisation identity is a
/// discounted infinite-horizon fact; over a finite horizon the per-episode mixture, not its
/// stationarised policy, has `μ_T = Σλᵢμ_T(πᵢ)`.)
pub(crate) fn measure(mdp: &Mdp, phi: &FeatureMap, policy: &Policy) -> Result<Measured> {
    let g = mdp.discount();
    let fmax = phi.data().iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if let Some(horizon) = mdp.horizon() {
        let steps = crate::mdp::NonStationaryPolicy::repeat(policy.clone(), horizon);
        let occ = crate::measure::finite_horizon_occupancy(mdp, &steps)?;
        let features = occ.feature_expectations(phi, g)?;
        ensure_finite(&features, "feature expectations")?;
        let mut state_action = vec![0.0; mdp.n_rows()];
        let (mut w, mut mass) = (1.0, 0.0);
        for d in &occ.state_actions {
            for (x, p) in state_action.iter_mut().zip(d) {
                *x += w * p;
            }
            mass += w;
            w *= g;
        }
        for x in &mut state_action {
            *x /= mass;
        }
        // Forward DP: each step's distribution has rounding ≤ (b + 2)ε per entry, summed over
        // T steps and n states, weighted by Σγ^t ≤ mass.
        let b = mdp.max_row_len() as f64;
        let error = horizon as f64 * (mdp.n_states() as f64 + b + 4.0) * f64::EPSILON * fmax * mass;
        return Ok(Measured {
            features,
            error,
            state_action,
        });
    }
    let occ = occupancy(mdp, policy)?;
    let features = occ.feature_expectations(phi)?;
    ensure_finite(&features, "feature expectations")?;
    let mass: f64 = occ.state.iter().map(|d| d.abs()).sum::<f64>() / (1.0 - g);
    let rounding = (mdp.n_states() as f64 + 4.0) * f64::EPSILON * fmax * mass;
    let error = occ.l1_bound * fmax / (1.0 - g) + rounding;
    Ok(Measured {
        features,
        error,
        state_action: occ.state_action,
    })
}

/// A per-episode mixture of policies: draw `policies[i]` with probability `weights[i]` once at
/// `t = 0`, then follow it. Its feature expectations are `Σ_i λ_i μ(π_i)` and its stationarised
/// Markov policy `π̄(a|s) = Σ_i λ_i d_i(s,a) / Σ_i λ_i d_i(s)` (uniform where no component
/// visits `s`) has exactly the same occupancy, hence the same `μ` and the same value for every
/// reward (docs/theory.md §1.8; Syed, Bowling & Schapire 2008).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Mixture {
    /// The component policies `π_0, π_1, …` (deterministic).
    pub policies: Vec<Policy>,
    /// Mixture weights `λ` (non-negative, summing to 1).
    pub weights: Vec<f64>,
    /// `μ(π_i)` of each component, computed exactly.
    pub component_features: Vec<Vec<f64>>,
    /// `μ = Σ_i λ_i μ(π_i)`.
    pub feature_expectations: Vec<f64>,
    /// The stationarised Markov policy (stochastic).
    pub stationary: Policy,
}

impl Mixture {
    /// Builds the mixture from components measured exactly. `weights` must be a probability
    /// vector up to rounding; negative rounding noise (≥ −1e-9) is set to 0 and the weights are
    /// renormalised.
    /// `mixed_occupancy` is `Σ_i λ_i d_i(s,a)` per row (normalised or not).
    pub(crate) fn new(
        mdp: &Mdp,
        policies: Vec<Policy>,
        component_features: Vec<Vec<f64>>,
        mixed_occupancy: &[f64],
        weights: Vec<f64>,
        method: &'static str,
    ) -> Result<Mixture> {
        let weights = clean_simplex(weights, method, "mixture weights")?;
        let k = component_features.first().map_or(0, Vec::len);
        let mut mu = vec![0.0; k];
        for (l, m) in weights.iter().zip(&component_features) {
            for (o, x) in mu.iter_mut().zip(m) {
                *o += l * x;
            }
        }
        let stationary = policy_from_occupancy(mdp, mixed_occupancy)?;
        Ok(Mixture {
            policies,
            weights,
            component_features,
            feature_expectations: mu,
            stationary,
        })
    }
}

/// Clips rounding noise (entries in `[−1e-6, 0)`, as interior-point solvers return) to 0 and
/// renormalises to sum 1; anything that is not a probability vector up to 1e-6 is a
/// [`Error::Solver`] of `method`.
pub(crate) fn clean_simplex(mut w: Vec<f64>, method: &'static str, what: &str) -> Result<Vec<f64>> {
    ensure_finite(&w, what)?;
    if let Some(i) = w.iter().position(|x| *x < -1e-6) {
        return Err(Error::Solver {
            method,
            reason: format!("{what}: entry {i} is {} < 0", w[i]),
        });
    }
    for x in &mut w {
        *x = x.max(0.0);
    }
    let sum: f64 = w.iter().sum();
    if !(sum > 0.0 && (sum - 1.0).abs() <= 1e-6) {
        return Err(Error::Solver {
            method,
            reason: format!("{what}: sum to {sum}, not 1"),
        });
    }
    for x in &mut w {
        *x /= sum;
    }
    Ok(w)
}

pub(crate) fn norm2(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

pub(crate) fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    a.iter().zip(b).map(|(x, y)| x - y).collect()
}
