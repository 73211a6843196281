//! Certificates of optimality.
//!
//! [`certify`] turns any value vector into proven bounds with one Bellman sweep (MacQueen 1966;
//! docs/theory.md §1.4, `proofs/macqueen_bounds.md`): with `Δ = T v − v`,
//! `T v + γ/(1−γ)·min Δ ≤ V^{π_v} ≤ V* ≤ T v + γ/(1−γ)·max Δ`, where `π_v` is greedy w.r.t. `v`.
//! Cost: one sweep, O(nnz).

use super::bellman;
use crate::error::{Error, Result};
use crate::mdp::Mdp;

/// Proven bounds around a value vector.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Bounds {
    /// `‖T v − v‖∞`.
    pub residual: f64,
    /// `L ≤ V*` per state.
    pub lower: Vec<f64>,
    /// `V* ≤ U` per state.
    pub upper: Vec<f64>,
    /// `‖v − V*‖∞ ≤ bound`.
    pub bound: f64,
    /// Greedy policy w.r.t. `v` (ties → lowest action).
    pub policy: Vec<u32>,
    /// `‖V* − V^policy‖∞ ≤ policy_loss_bound` (`= max(U − L)`).
    pub policy_loss_bound: f64,
}

/// Upper bound on the error of one computed backup `r + γ Σ_j p_j v_j` with at most
/// `terms` products and `max(‖v‖∞, ‖result‖∞) ≤ v_norm`: the standard bound for a sum of
/// `terms` products is `terms·ε_mach·Σ|p_j v_j|` (with margin: 4(terms+2)ε), plus the effect of
/// the stored rows summing to 1 only within [`Mdp::row_sum_defect`] (bounds are for the
/// row-normalised model): `γ·defect·v_norm`. See `proofs/macqueen_bounds.md`.
pub fn backup_error(mdp: &Mdp, terms: usize, v_norm: f64) -> f64 {
    let scale = mdp.reward_scale() + v_norm;
    4.0 * (terms as f64 + 2.0) * f64::EPSILON * scale
        + mdp.discount() * mdp.row_sum_defect() * v_norm
}

/// [`backup_error`] for the model's rows and values `v` and `tv` (the input and output of a
/// sweep).
pub fn rounding_slack(mdp: &Mdp, v: &[f64], tv: &[f64]) -> f64 {
    let norm = bellman::sup_norm(v).max(bellman::sup_norm(tv));
    backup_error(mdp, mdp.max_row_len(), norm)
}

/// `max_s max(U_s − v_s, v_s − L_s)` (0 at least): how far `v` can be from anything in the
/// bracket `[L, U]`.
fn bracket_distance(v: &[f64], lower: &[f64], upper: &[f64]) -> f64 {
    v.iter()
        .zip(lower.iter().zip(upper))
        .fold(0.0f64, |m, (x, (l, u))| m.max(u - x).max(x - l))
}

/// `max_s (U_s − L_s)` (0 at least).
fn widest_gap(upper: &[f64], lower: &[f64]) -> f64 {
    upper
        .iter()
        .zip(lower)
        .fold(0.0f64, |m, (u, l)| m.max(u - l))
}

/// One sweep at `v`, returning MacQueen bounds on `V*`, the bound on `‖v − V*‖∞` and the
/// greedy policy with its loss bound. Optional `prior` bounds (valid bounds known from earlier
/// iterations) are intersected with the new ones.
pub fn certify_with_prior(mdp: &Mdp, v: &[f64], prior: Option<(&[f64], &[f64])>) -> Result<Bounds> {
    super::require_discounted(mdp, "certify")?;
    let g = mdp.discount();
    let (policy, tv, st) = bellman::greedy(mdp, v);
    if !st.is_finite() {
        return Err(Error::NonFinite {
            context: "Bellman residual T v − v".into(),
        });
    }
    let slack = rounding_slack(mdp, v, &tv) / (1.0 - g);
    let c = g / (1.0 - g);
    let mut lower: Vec<f64> = tv.iter().map(|x| x + c * st.min_delta - slack).collect();
    let mut upper: Vec<f64> = tv.iter().map(|x| x + c * st.max_delta + slack).collect();
    let policy_loss_bound = widest_gap(&upper, &lower);
    if let Some((pl, pu)) = prior {
        for (l, p) in lower.iter_mut().zip(pl) {
            *l = l.max(*p);
        }
        for (u, p) in upper.iter_mut().zip(pu) {
            *u = u.min(*p);
        }
    }
    let bound = bracket_distance(v, &lower, &upper);
    Ok(Bounds {
        residual: st.sup_norm(),
        lower,
        upper,
        bound,
        policy,
        policy_loss_bound,
    })
}

/// [`certify_with_prior`] without prior bounds.
///
/// ```
/// use apprentice::mdp::{Mdp, Rewards};
/// use apprentice::plan::certify;
/// // One state, one action, reward 1, γ = 0.5: V* = 2.
/// let mdp = Mdp::builder(1, 1).transition(0, 0, 0, 1.0)
///     .rewards(Rewards::PerRow(vec![1.0])).discount(0.5).build()?;
/// let b = certify(&mdp, &[0.0])?;
/// assert!(b.lower[0] <= 2.0 && 2.0 <= b.upper[0]);
/// assert!(b.bound >= 2.0);
/// # Ok::<(), apprentice::Error>(())
/// ```
pub fn certify(mdp: &Mdp, v: &[f64]) -> Result<Bounds> {
    certify_with_prior(mdp, v, None)
}

/// The lowest-index policy among the actions that are optimal up to what `v` can resolve:
/// with `‖v − V*‖∞ ≤ bound`, every action tied in `Q*` has a computed `Q(s,a) = r + γP v`
/// within `τ = 2(γ·bound + e)` of the computed maximum (`e` = [`backup_error`] of one backup),
/// so choosing the lowest action index with `Q(s,a) ≥ max_a Q(s,a) − τ` picks the lowest
/// index among exactly tied optimal actions whenever `v` is accurate, instead of letting the
/// rounding of `v` decide.
///
/// Returns the policy and the extra policy loss it may add to the greedy policy's
/// `max(U − L)` bound: with `T_π v ≥ T v − (τ + 2e)`, MacQueen's lower bound on `V^π` drops by
/// at most `(τ + 2e)/(1−γ)` (`proofs/macqueen_bounds.md`, "Near-greedy policies").
pub fn lowest_index_policy(mdp: &Mdp, v: &[f64], bound: f64) -> (Vec<u32>, f64) {
    let g = mdp.discount();
    let q = bellman::q_values(mdp, v);
    let norm = bellman::sup_norm(v).max(bellman::sup_norm(&q));
    let e = backup_error(mdp, mdp.max_row_len(), norm);
    let tau = 2.0 * (g * bound + e);
    let policy = (0..mdp.n_states())
        .map(|s| {
            let rows = mdp.rows_of(s);
            let qs = &q[rows];
            let best = qs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            qs.iter().position(|&x| x >= best - tau).unwrap_or(0) as u32
        })
        .collect();
    (policy, (tau + 2.0 * e) / (1.0 - g))
}

/// Proven bounds on a given policy's value and on its loss against the optimum.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PolicyBounds {
    /// `L_π ≤ V^π` per state.
    pub lower: Vec<f64>,
    /// `V^π ≤ U_π` per state.
    pub upper: Vec<f64>,
    /// `‖T_π v − v‖∞`.
    pub residual: f64,
    /// `‖v − V^π‖∞ ≤ value_bound`: how well `v` describes the policy's own value.
    pub value_bound: f64,
    /// `‖V* − V^π‖∞ ≤ loss_bound` (`= max_s (U*_s − L_π,s)` with `U*` from [`certify`]).
    pub loss_bound: f64,
}

/// The MacQueen bounds of [`certify`] for a *given* policy `π` at a value vector `v`: with
/// `Δ_π = T_π v − v`, `T_π v + γ/(1−γ)·min Δ_π ≤ V^π ≤ T_π v + γ/(1−γ)·max Δ_π` (the same proof
/// with the policy's operator, which is also monotone, a γ-contraction and shift-equivariant:
/// `proofs/macqueen_bounds.md`), widened by the rounding allowance; the loss bound against the
/// optimum uses `optimal`, the bounds [`certify`] returned at the same `v`. Cost: one sweep.
///
/// ```
/// use apprentice::mdp::{Mdp, Policy, Rewards};
/// use apprentice::plan::{certify, certify_policy};
/// // Two actions in one state: stay with reward 1 or 0, γ = 0.5: V* = 2, V^{action 1} = 0.
/// let mdp = Mdp::builder(1, 2).transition(0, 0, 0, 1.0).transition(0, 1, 0, 1.0)
///     .rewards(Rewards::PerRow(vec![1.0, 0.0])).discount(0.5).build()?;
/// let v = [2.0];
/// let best = certify(&mdp, &v)?;
/// let worse = certify_policy(&mdp, &v, &Policy::Deterministic(vec![1]), &best)?;
/// assert!(worse.lower[0] <= 0.0 && 0.0 <= worse.upper[0]);
/// assert!(worse.loss_bound >= 2.0);
/// # Ok::<(), apprentice::Error>(())
/// ```
pub fn certify_policy(
    mdp: &Mdp,
    v: &[f64],
    policy: &crate::mdp::Policy,
    optimal: &Bounds,
) -> Result<PolicyBounds> {
    super::require_discounted(mdp, "certify")?;
    policy.check(mdp)?;
    if v.len() != mdp.n_states() {
        return Err(Error::Shape {
            what: "values",
            expected: mdp.n_states(),
            found: v.len(),
        });
    }
    crate::error::ensure_finite(v, "values")?;
    let g = mdp.discount();
    let q = bellman::q_values(mdp, v);
    let probs = policy.row_probs(mdp);
    let tv: Vec<f64> = (0..mdp.n_states())
        .map(|s| {
            let rows = mdp.rows_of(s);
            rows.map(|r| probs[r] * q[r]).sum()
        })
        .collect();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (t, x) in tv.iter().zip(v) {
        lo = lo.min(t - x);
        hi = hi.max(t - x);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(Error::NonFinite {
            context: "policy Bellman residual T_π v − v".into(),
        });
    }
    // Each Q(s, a) carries one backup's rounding; the policy's average of at most A of them adds
    // at most A more roundings of the same size.
    let norm = bellman::sup_norm(v).max(bellman::sup_norm(&q));
    let slack = backup_error(mdp, mdp.max_row_len() + mdp.max_actions(), norm) / (1.0 - g);
    let c = g / (1.0 - g);
    let lower: Vec<f64> = tv.iter().map(|x| x + c * lo - slack).collect();
    let upper: Vec<f64> = tv.iter().map(|x| x + c * hi + slack).collect();
    let value_bound = bracket_distance(v, &lower, &upper);
    let loss_bound = widest_gap(&optimal.upper, &lower);
    Ok(PolicyBounds {
        lower,
        upper,
        residual: lo.abs().max(hi.abs()),
        value_bound,
        loss_bound,
    })
}
