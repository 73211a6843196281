//! Ng & Russell (ICML 2000), "Algorithms for inverse reinforcement learning", §3: the rewards
//! for which a given policy is optimal, and the linear program that picks one of them
//! (docs/theory.md §4.1; proof in `proofs/ng_russell.md`). The trajectory-based variant of the same
//! paper (§5) is in [`ng_russell_trajectories`](super::ng_russell_trajectories).
//!
//! **Characterisation** ([`characterise`]). Let π be deterministic, `P_π(s) = P(·|s,π(s))`,
//! `N = (I − γP_π)⁻¹` and `V^π = N R_π`. For a state reward `R ∈ ℝⁿ` and `γ > 0`, π is optimal
//! iff every margin
//!
//! `m(s,a) = (P_π(s) − P_a(s)) · N R ≥ 0`  for all `s` and `a ≠ π(s)`
//!
//! (Theorem 3 of the paper, with the actions relabelled per state), because
//! `Q^π(s,π(s)) − Q^π(s,a) = γ m(s,a)`. For a state-action reward `R(s,a)` the margin is the
//! advantage itself, `m(s,a) = Q^π(s,π(s)) − Q^π(s,a)` with
//! `Q^π = R + γ P N R_π`, still linear in `R` (docs/theory.md §4.1, pitfalls). The check solves one
//! sparse system for `V^π` ([`PolicyEvaluation`], certified residual) and reports every margin,
//! the smallest one with its `(state, action)`, and a proven bound on the rounding and solve
//! error of the margins. Cost: one policy evaluation plus `O(nnz)`.
//!
//! **LP** ([`NgRussell::fit`]). With `t_s` and `u_i` auxiliary variables,
//!
//! ```text
//! maximise    Σ_s t_s − λ Σ_i u_i
//! subject to  m(s,a) ≥ t_s   for every s and a ≠ π(s)        (t_s ≤ each term of the min)
//!             t_s ≥ 0                                          (⇔ the characterisation m ≥ 0)
//!             u_i ≥ R_i,  u_i ≥ −R_i,  −R_max ≤ R_i ≤ R_max
//! ```
//!
//! which is the paper's `max Σ_s min_{a≠π(s)} m(s,a) − λ‖R‖₁` subject to `m ≥ 0`,
//! `|R_i| ≤ R_max` (the constraint rows `m(s,a) ≥ 0` of the paper are implied by
//! `m(s,a) ≥ t_s ≥ 0` and imply it back at the optimum, so they are folded into `t_s ≥ 0`; the
//! proof file shows the two LPs have the same optimal rewards). States with a single action
//! contribute no term. `R_i` ranges over states ([`RewardKind::State`], `n` variables) or over
//! state-action rows ([`RewardKind::StateAction`], `Σ_s A(s)` variables). Two equivalent
//! formulations ([`Formulation`]): the paper's, with the dense rows `(P_π(s) − P_a(s)) N` of a
//! dense `N` (one `O(n³)` LU), and one with value variables `V = N R_π` tied by the sparse
//! equalities `(I − γP_π) V = R_π`, whose constraint matrix stays sparse (for large models).
//!
//! **Penalty.** `λ ≥ 0`. `‖R(λ)‖₁` is non-increasing in λ; there is a threshold
//! `λ₀ = max {Σ_s min_a m(s,a) : m ≥ 0, ‖R‖₁ ≤ 1}` (computed by [`NgRussell::threshold`], an LP
//! of the same shape) with `R(λ) = 0` for `λ > λ₀` and `‖R(λ)‖∞ = R_max` for `λ < λ₀`, and the a
//! priori bound `λ₀ ≤ n/(1−γ)` (state rewards) or `λ₀ ≤ 1 + γn/(1−γ)` (state-action rewards).
//! The degenerate rewards `R = 0` and `R = c·1` have all margins exactly 0, so the LP certifies
//! *weak* optimality only.
//!
//! **Evidence.** The returned reward is clamped into the box, then everything is recomputed from
//! it, independently of the solver: the margins ([`Characterisation`]), the objective, and a
//! re-solve by [`PolicyIteration`] comparing `Q*` at the expert's actions with the best
//! ([`ResolveCheck`]). The LP's answer is the result, so clarabel's status must be `Solved`
//! (the crate's acceptance policy, `optim::conic`).
//!
//! **Cost.** Paper formulation: `O(n³)` for `N` (dense LU), then an LP with `n + |S₂|`
//! variables (+ `n` for λ > 0; `S₂` = states with a second action) and `Σ_s (A(s) − 1)` dense
//! rows of length `n`; the value formulation has `n` more variables and `n` equality rows but
//! only `O(nnz)` constraint entries. Then one policy evaluation (the check) and one policy
//! iteration (the re-solve). Measured on a 10×10 slip gridworld (100 states, 4 actions,
//! λ = 0.1, release, shared 2-core machine, LP build + solve, min–max of 5): paper formulation
//! clarabel 0.055–0.096 s, microlp 0.13–0.19 s (state rewards), 0.040–0.053 s and 0.51–0.56 s
//! (state-action rewards); value formulation clarabel 5–9 ms, microlp 55–75 ms (state),
//! 7–8 ms and 0.34–0.44 s (state-action). Solver accuracy (300 Garnets, relative to
//! `R_max/(1−γ)`): clarabel ≈ 4e-10 constraint violation, microlp ≈ 5e-15.
//!
//! ```
//! use apprentice::mdp::{Mdp, Policy, Rewards};
//! use apprentice::irl::ng_russell::{characterise, NgRussell, RewardKind};
//! use apprentice::plan::LpBackend;
//! // A 3-state chain: action 0 moves right (state 2 absorbs), action 1 moves back to state 0.
//! let mdp = Mdp::builder(3, 2)
//!     .transition(0, 0, 1, 1.0).transition(0, 1, 0, 1.0)
//!     .transition(1, 0, 2, 1.0).transition(1, 1, 0, 1.0)
//!     .transition(2, 0, 2, 1.0).transition(2, 1, 0, 1.0)
//!     .rewards(Rewards::PerState(vec![0.0, 0.0, 1.0])).discount(0.9).build()?;
//! let expert = Policy::Deterministic(vec![0, 0, 0]);       // "always move right"
//! // π is optimal for the reward 1 at state 2: every margin is ≥ 0.
//! let c = characterise(&mdp, &expert, RewardKind::State, &[0.0, 0.0, 1.0])?;
//! assert!(c.holds());
//! for backend in [LpBackend::Clarabel, LpBackend::Microlp] {
//!     let out = NgRussell::default().with_backend(backend).with_lambda(0.1).with_r_max(1.0)
//!         .fit(&mdp, &expert)?;
//!     assert!(out.resolve.optimal);                          // re-solved by policy iteration
//!     let r = out.reward.state_rewards().unwrap();
//!     assert!(r.iter().all(|r| r.abs() <= 1.0));
//!     assert!(r[2] > r[0]);                                  // the reward is at the end
//! }
//! # Ok::<(), apprentice::Error>(())
//! ```

use std::time::{Duration, Instant};

use faer::linalg::solvers::Solve;
use faer::sparse::SparseRowMat;
use faer::Mat;
use good_lp::{constraint, variable, Constraint, Expression, ProblemVariables, Variable};

use super::{ExpertData, LearnedReward, Termination};
use crate::error::{ensure_finite, Error, ModelError, PolicyError, Result};
use crate::mdp::{Mdp, Policy};
use crate::optim::conic::{
    check_positive, solve_lp, Acceptance, ClarabelControl, Lp, LpRun, LpSolver, Sense,
};
use crate::plan::{q_from_v, LpBackend, PolicyEvaluation, PolicyIteration};

/// What the reward is a function of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RewardKind {
    /// `R(s)`, one value per state (the paper's setting).
    #[default]
    State,
    /// `R(s, a)`, one value per state-action row (state-major, like the transition rows).
    StateAction,
}

impl RewardKind {
    /// Short name (`"state"` or `"state-action"`).
    pub fn name(self) -> &'static str {
        match self {
            RewardKind::State => "state",
            RewardKind::StateAction => "state-action",
        }
    }
    /// Number of reward entries on `mdp`.
    pub fn len(self, mdp: &Mdp) -> usize {
        match self {
            RewardKind::State => mdp.n_states(),
            RewardKind::StateAction => mdp.n_rows(),
        }
    }
}

impl std::str::FromStr for RewardKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "state" => Ok(RewardKind::State),
            "state-action" | "state_action" => Ok(RewardKind::StateAction),
            _ => Err(Error::setting(
                "reward",
                format!("unknown reward kind {s:?} (expected \"state\" or \"state-action\")"),
            )),
        }
    }
}

/// How the LP is written (both give the same optimal rewards; `proofs/ng_russell.md`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Formulation {
    /// [`Paper`](Formulation::Paper) up to [`DENSE_MAX_STATES`] states,
    /// [`Values`](Formulation::Values) beyond.
    #[default]
    Auto,
    /// The paper's: constraint rows `(P_π(s) − P_a(s)) (I − γP_π)⁻¹` formed densely.
    Paper,
    /// Value variables `V` with `(I − γP_π) V = R_π`; constraints `(P_π(s) − P_a(s))·V`, sparse.
    Values,
}

/// Largest model for which [`Formulation::Auto`] forms the dense paper rows.
pub const DENSE_MAX_STATES: usize = 100;

impl std::str::FromStr for Formulation {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "auto" => Ok(Formulation::Auto),
            "paper" => Ok(Formulation::Paper),
            "values" => Ok(Formulation::Values),
            _ => Err(Error::setting(
                "formulation",
                format!("unknown formulation {s:?} (expected \"auto\", \"paper\" or \"values\")"),
            )),
        }
    }
}

/// One margin `m(s, a)` with its pair.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Margin {
    /// State `s`.
    pub state: usize,
    /// Action `a ≠ π(s)`.
    pub action: usize,
    /// `m(s, a)`: negative means π is not optimal (beyond [`Characterisation::error_bound`]).
    pub value: f64,
}

/// The finite-state characterisation evaluated at one reward.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Characterisation {
    /// Reward kind, which fixes the meaning of the margins: `(P_π(s) − P_a(s))·V^π` for state
    /// rewards (the paper's, `= [Q^π(s,π(s)) − Q^π(s,a)]/γ`), `Q^π(s,π(s)) − Q^π(s,a)` for
    /// state-action rewards.
    pub kind: RewardKind,
    /// The expert's action per state.
    pub expert: Vec<u32>,
    /// `m(s, a)` per state-action row; the expert's own rows hold 0.
    pub margins: Vec<f64>,
    /// The smallest margin over all pairs `(s, a ≠ π(s))` (ties: lowest state, then action);
    /// `None` when no state has a second action.
    pub worst: Option<Margin>,
    /// Proven bound on `|computed margin − exact margin|`, from the policy evaluation's
    /// certified error and the rounding of the two dot products of each margin.
    pub error_bound: f64,
    /// `V^π` under the reward.
    pub values: Vec<f64>,
    /// Proven `‖values − V^π‖∞ ≤ value_bound`.
    pub value_bound: f64,
}

impl Characterisation {
    /// Whether π is optimal for the reward: no margin is below `−error_bound`.
    pub fn holds(&self) -> bool {
        self.holds_within(0.0)
    }
    /// Whether no margin is below `−(error_bound + tolerance)`.
    pub fn holds_within(&self, tolerance: f64) -> bool {
        self.worst
            .is_none_or(|w| w.value >= -(self.error_bound + tolerance))
    }
    /// Whether every margin exceeds `error_bound`, which proves π is the *unique* optimal
    /// policy (the strict form of the theorem).
    pub fn is_strict(&self) -> bool {
        self.worst.is_none_or(|w| w.value > self.error_bound)
    }
    /// `max(0, −min margin)`.
    pub fn violation(&self) -> f64 {
        self.worst.map_or(0.0, |w| (-w.value).max(0.0))
    }
    /// The LP's margin term `Σ_s min_{a≠π(s)} m(s, a)` (states with one action add 0).
    pub fn margin_term(&self, mdp: &Mdp) -> f64 {
        (0..mdp.n_states())
            .filter_map(|s| self.state_min(mdp, s))
            .sum()
    }
    /// `min_{a≠π(s)} m(s, a)`, or `None` if `s` has one action.
    pub fn state_min(&self, mdp: &Mdp, s: usize) -> Option<f64> {
        let e = self.expert[s] as usize;
        mdp.rows_of(s)
            .enumerate()
            .filter(|&(a, _)| a != e)
            .map(|(_, row)| self.margins[row])
            .reduce(f64::min)
    }
}

/// The expert's actions: a deterministic policy, or a stochastic one that puts probability 1
/// on one action in every state. Anything else is a typed error naming the state.
pub fn deterministic_expert(mdp: &Mdp, expert: &Policy) -> Result<Vec<u32>> {
    expert.check(mdp)?;
    match expert {
        Policy::Deterministic(a) => Ok(a.clone()),
        Policy::Stochastic(p) => (0..mdp.n_states())
            .map(|s| {
                let rows = mdp.rows_of(s);
                let support: Vec<usize> = rows.clone().filter(|&r| p[r] != 0.0).collect();
                match support.as_slice() {
                    [r] => Ok((r - rows.start) as u32),
                    _ => Err(PolicyError::BadDistribution {
                        state: s,
                        reason: format!(
                            "give positive probability to {} actions; Ng–Russell needs a deterministic expert",
                            support.len()
                        ),
                    }
                    .into()),
                }
            })
            .collect(),
    }
}

/// The expert policy seen in demonstrations, from observed `(state, action)` pairs: the
/// expert must be deterministic (one action per state) and cover every state, since the
/// characterisation constrains every state. Errors name the offending state.
pub fn expert_from_pairs(
    mdp: &Mdp,
    pairs: impl IntoIterator<Item = (usize, usize)>,
) -> Result<Vec<u32>> {
    let n = mdp.n_states();
    let mut seen: Vec<Option<u32>> = vec![None; n];
    for (s, a) in pairs {
        if s >= n {
            return Err(Error::setting(
                "expert",
                format!("demonstrated state {s} is out of range 0..{n}"),
            ));
        }
        if a >= mdp.n_actions(s) {
            return Err(PolicyError::ActionOutOfRange {
                state: s,
                action: a,
                n_actions: mdp.n_actions(s),
            }
            .into());
        }
        match seen[s] {
            None => seen[s] = Some(a as u32),
            Some(b) if b as usize == a => {}
            Some(b) => {
                return Err(PolicyError::BadDistribution {
                    state: s,
                    reason: format!(
                        "are not deterministic: the demonstrations take actions {b} and {a}"
                    ),
                }
                .into())
            }
        }
    }
    seen.iter()
        .enumerate()
        .map(|(s, a)| {
            a.ok_or_else(|| {
                PolicyError::BadDistribution {
                    state: s,
                    reason: "are unknown: the demonstrations never visit this state (Ng–Russell needs the expert's action everywhere)".into(),
                }
                .into()
            })
        })
        .collect()
}

fn check_model(mdp: &Mdp, kind: RewardKind) -> Result<()> {
    crate::plan::require_discounted(mdp, "Ng–Russell")?;
    if kind == RewardKind::State && mdp.discount() == 0.0 {
        return Err(Error::Unsupported(
            "the Ng–Russell characterisation for state rewards needs a discount above 0 (at γ = 0 every policy is optimal for a state reward, so the condition is not necessary)".into(),
        ));
    }
    Ok(())
}

fn check_reward(mdp: &Mdp, kind: RewardKind, reward: &[f64]) -> Result<()> {
    let expected = kind.len(mdp);
    if reward.len() != expected {
        return Err(ModelError::Length {
            field: "reward",
            expected,
            found: reward.len(),
        }
        .into());
    }
    ensure_finite(reward, "Ng–Russell reward")
}

/// The characterisation of Ng & Russell (2000, Theorem 3) at `reward`: all margins of the
/// deterministic `expert` (see the module docs for their definition per [`RewardKind`]).
/// `reward` has one entry per state or per state-action row.
pub fn characterise(
    mdp: &Mdp,
    expert: &Policy,
    kind: RewardKind,
    reward: &[f64],
) -> Result<Characterisation> {
    check_model(mdp, kind)?;
    let actions = deterministic_expert(mdp, expert)?;
    check_reward(mdp, kind, reward)?;
    characterise_actions(mdp, &actions, kind, reward)
}

/// [`characterise`] for checked inputs.
fn characterise_actions(
    mdp: &Mdp,
    expert: &[u32],
    kind: RewardKind,
    reward: &[f64],
) -> Result<Characterisation> {
    let model = reward_model(mdp, kind, reward)?;
    let policy = Policy::Deterministic(expert.to_vec());
    let ev = PolicyEvaluation::default().solve(&model, &policy)?;
    let v = &ev.values;
    let g = mdp.discount();
    let vnorm = crate::plan::bellman::sup_norm(v);
    let b = mdp.max_row_len() as f64;
    // Each margin is a difference of two computed dot products of length ≤ b (plus two rewards
    // for state-action rewards); each dot product errs by ≤ (b+2)ε Σ|p_j v_j| (4× margin as in
    // `certificate::backup_error`), and the exact dot products move by ≤ ‖p − q‖₁ ‖V̂ − V^π‖∞
    // ≤ (2 + 2·defect)·value_bound.
    let diff = 2.0 + 2.0 * mdp.row_sum_defect();
    let (rscale, vfactor) = match kind {
        RewardKind::State => (0.0, 1.0),
        RewardKind::StateAction => (model.reward_scale(), g),
    };
    let rounding = 2.0 * 4.0 * (b + 2.0) * f64::EPSILON * (rscale + vfactor * vnorm);
    let error_bound = vfactor * diff * ev.bound + rounding;
    let mut margins = vec![0.0; mdp.n_rows()];
    let mut worst: Option<Margin> = None;
    for (s, &e) in expert.iter().enumerate() {
        let erow = mdp.row(s, e as usize);
        let base = match kind {
            RewardKind::State => mdp.expect(erow, v),
            RewardKind::StateAction => model.backup(erow, v),
        };
        for (a, row) in mdp.rows_of(s).enumerate() {
            if a == e as usize {
                continue;
            }
            let other = match kind {
                RewardKind::State => mdp.expect(row, v),
                RewardKind::StateAction => model.backup(row, v),
            };
            let m = base - other;
            margins[row] = m;
            if worst.is_none_or(|w| m < w.value) {
                worst = Some(Margin {
                    state: s,
                    action: a,
                    value: m,
                });
            }
        }
    }
    ensure_finite(&margins, "Ng–Russell margins")?;
    Ok(Characterisation {
        kind,
        expert: expert.to_vec(),
        margins,
        worst,
        error_bound,
        values: ev.values,
        value_bound: ev.bound,
    })
}

/// The model with `reward` as its rewards (state rewards copied to every action).
fn reward_model(mdp: &Mdp, kind: RewardKind, reward: &[f64]) -> Result<Mdp> {
    Ok(match kind {
        RewardKind::State => mdp.with_state_rewards(reward)?,
        RewardKind::StateAction => mdp.with_rewards(reward.to_vec())?,
    })
}

/// Settings of the Ng–Russell LP: `NgRussell::default().with_lambda(0.1)...`, then
/// [`NgRussell::fit`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct NgRussell {
    /// Penalty weight `λ ≥ 0` on `‖R‖₁` (default 0).
    pub lambda: f64,
    /// Box `|R_i| ≤ R_max`, `R_max > 0` (default 1).
    pub r_max: f64,
    /// State or state-action rewards (default state).
    pub reward: RewardKind,
    /// LP backend (default clarabel).
    pub backend: LpBackend,
    /// How the LP is written (default [`Formulation::Auto`]).
    pub formulation: Formulation,
    /// Clarabel's gap and feasibility tolerances (default: clarabel's 1e-8 gap, good_lp's 1e-9
    /// feasibility).
    pub clarabel_tolerance: Option<f64>,
    /// Clarabel's iteration limit (default clarabel's 200); hitting it is an error.
    pub clarabel_max_iterations: Option<u32>,
}

impl Default for NgRussell {
    fn default() -> Self {
        NgRussell {
            lambda: 0.0,
            r_max: 1.0,
            reward: RewardKind::State,
            backend: LpBackend::Clarabel,
            formulation: Formulation::Auto,
            clarabel_tolerance: None,
            clarabel_max_iterations: None,
        }
    }
}

/// The re-solve check: plan for the recovered reward and compare `Q*` at the expert's actions.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ResolveCheck {
    /// The policy [`PolicyIteration`] returns for the recovered reward (ties → lowest action;
    /// it may differ from the expert's where actions tie, as weak optimality allows).
    pub planner_policy: Vec<u32>,
    /// Certified `‖V̂* − V*‖∞` of the planner.
    pub planner_bound: f64,
    /// `max_s [max_a Q̂*(s,a) − Q̂*(s,π(s))]` with `Q̂* = R + γPV̂*`: 0 when π is optimal.
    pub q_gap: f64,
    /// The state attaining `q_gap`.
    pub worst_state: usize,
    /// What `q_gap` may be when π is optimal up to the LP's own constraint violation:
    /// `η_Q/(1−γ) + 2γ·planner_bound + 2·(rounding of a backup)`, where `η_Q` is the largest
    /// advantage of another action over π's (`γ·(violation + error_bound)` for state rewards).
    pub allowance: f64,
    /// `q_gap ≤ allowance`: the recovered reward makes π optimal.
    pub optimal: bool,
    /// Whether the planner's policy equals the expert's.
    pub same_policy: bool,
}

/// The LP's answer with its evidence.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct NgRussellOutcome {
    /// Recovered reward, per state ([`LearnedReward::state`]) or per state-action row
    /// ([`LearnedReward::state_action`]) as [`NgRussellOutcome::kind`] says, clamped into
    /// `[−R_max, R_max]`; [`NgRussellOutcome::reward_values`] gives its entries.
    pub reward: LearnedReward,
    /// The planner's optimal policy for the recovered reward
    /// ([`ResolveCheck::planner_policy`]; it may differ from the expert's where actions tie).
    pub policy: Policy,
    /// [`Termination::Solved`] (the LP returned an optimal solution; failures are errors).
    pub termination: Termination,
    /// Reward kind.
    pub kind: RewardKind,
    /// `margin_term − λ·l1_norm`, recomputed from `reward`.
    pub objective: f64,
    /// `Σ_s min_{a≠π(s)} m(s, a)` at `reward`.
    pub margin_term: f64,
    /// `‖reward‖₁`.
    pub l1_norm: f64,
    /// The objective the solver reported (`Σ t − λ Σ u` at its variables).
    pub solver_objective: f64,
    /// The margins at `reward` (the constraint check).
    pub characterisation: Characterisation,
    /// Planning check.
    pub resolve: ResolveCheck,
    /// Settings used (with the resolved formulation).
    pub settings: NgRussell,
    /// Raw solver status (`"Solved"` for clarabel, `"Optimal"` for microlp).
    pub status: String,
    /// Interior-point iterations (0 for microlp, which does not report them).
    pub iterations: usize,
    /// Number of LP variables and constraints (variable bounds not counted).
    pub lp_size: (usize, usize),
    /// Wall time of the LP: building and solving (checks excluded).
    pub lp_elapsed: Duration,
    /// Total wall time.
    pub elapsed: Duration,
}

/// The penalty threshold `λ₀`.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Threshold {
    /// `λ₀ = margin_term(R̄)/‖R̄‖₁` at the maximiser `R̄` of the normalised LP, recomputed
    /// from `R̄`.
    pub lambda0: f64,
    /// The solver's optimum of the normalised LP (equals `lambda0` up to solver accuracy).
    pub solver_objective: f64,
    /// The maximiser `R̄` (`‖R̄‖₁ ≤ 1`).
    pub reward: Vec<f64>,
    /// The a priori bound: `n/(1−γ)` (state) or `1 + γn/(1−γ)` (state-action).
    pub a_priori_bound: f64,
    /// Raw solver status.
    pub status: String,
}

impl NgRussellOutcome {
    /// The recovered reward's entries: one per state ([`RewardKind::State`]) or per
    /// state-action row ([`RewardKind::StateAction`]).
    pub fn reward_values(&self) -> &[f64] {
        match self.reward.form() {
            super::RewardForm::State(v) => v,
            _ => self.reward.row_rewards(),
        }
    }
}

super::apprenticeship::impl_irl_method!(NgRussell, |_| "ng-russell");

impl NgRussell {
    super::apprenticeship::lp_solver_settings!();
    /// Sets `λ`.
    pub fn with_lambda(mut self, lambda: f64) -> Self {
        self.lambda = lambda;
        self
    }
    /// Sets `R_max`.
    pub fn with_r_max(mut self, r_max: f64) -> Self {
        self.r_max = r_max;
        self
    }
    /// Sets the reward kind.
    pub fn with_reward(mut self, kind: RewardKind) -> Self {
        self.reward = kind;
        self
    }
    /// Sets the formulation.
    pub fn with_formulation(mut self, formulation: Formulation) -> Self {
        self.formulation = formulation;
        self
    }

    /// Checks the settings (`λ ≥ 0` finite, `R_max > 0` finite, clarabel's settings).
    pub fn check(&self) -> Result<()> {
        if !(self.lambda.is_finite() && self.lambda >= 0.0) {
            return Err(Error::setting(
                "lambda",
                format!("must be finite and non-negative, got {}", self.lambda),
            ));
        }
        check_positive("r_max", self.r_max)?;
        self.clarabel().check()
    }

    fn check_with(&self, mdp: &Mdp) -> Result<()> {
        self.check()?;
        check_model(mdp, self.reward)
    }

    fn run_lp(
        &self,
        vars: ProblemVariables,
        objective: Expression,
        constraints: Vec<Constraint>,
        wanted: &[Variable],
        what: &str,
    ) -> Result<LpRun> {
        run_irl_lp(
            vars,
            objective,
            constraints,
            wanted,
            self.backend,
            self.clarabel(),
            what,
        )
    }

    fn resolved_formulation(&self, mdp: &Mdp) -> Formulation {
        match self.formulation {
            Formulation::Auto if mdp.n_states() <= DENSE_MAX_STATES => Formulation::Paper,
            Formulation::Auto => Formulation::Values,
            f => f,
        }
    }

    /// Solves the LP for the expert's deterministic policy and checks the answer.
    ///
    /// Accepts [`ExpertData::Policy`] only: the characterisation needs the expert's action in
    /// every state. Demonstrations and feature expectations are refused with
    /// [`Error::Unsupported`]; the trajectory variant of the same paper,
    /// [`NgRussellTrajectories`](super::ng_russell_trajectories::NgRussellTrajectories), learns
    /// from them (and `apprentice irl ng-russell --demos` runs it).
    pub fn fit<'a>(
        &self,
        mdp: &Mdp,
        expert: impl Into<ExpertData<'a>>,
    ) -> Result<NgRussellOutcome> {
        let start = Instant::now();
        self.check_with(mdp)?;
        let expert = expert.into();
        let expert = match expert {
            ExpertData::Policy(p) => p,
            other => {
                return Err(other.unsupported(
                    "ng-russell",
                    "a policy (the trajectory variant NgRussellTrajectories learns from demonstrations or feature expectations)",
                ))
            }
        };
        let actions = deterministic_expert(mdp, expert)?;
        let formulation = self.resolved_formulation(mdp);
        let lp_start = Instant::now();
        let mut lp = MarginLp::new(mdp, &actions, self.reward, formulation)?;
        let (r, t) = (lp.reward.clone(), lp.t.clone());
        let mut objective: Expression = t.iter().map(|&(_, v)| v).sum();
        // The box |R_i| ≤ R_max as variable bounds.
        lp.bound_rewards(self.r_max);
        if self.lambda > 0.0 {
            let u = lp.vars.add_vector(variable().min(0.0), r.len());
            for (&ri, &ui) in r.iter().zip(&u) {
                lp.constraints.push(constraint!(ui - ri >= 0.0));
                lp.constraints.push(constraint!(ui + ri >= 0.0));
                objective.add_mul(-self.lambda, ui);
            }
        }
        let size = (lp.vars.len(), lp.constraints.len());
        let mut wanted = r.clone();
        wanted.extend(t.iter().map(|&(_, v)| v));
        let run = self.run_lp(lp.vars, objective, lp.constraints, &wanted, "ng-russell")?;
        let lp_elapsed = lp_start.elapsed();
        let (rv, tv) = run.values.split_at(r.len());
        ensure_finite(rv, "Ng–Russell LP reward")?;
        let solver_objective =
            tv.iter().sum::<f64>() - self.lambda * rv.iter().map(|x| x.abs()).sum::<f64>();
        let reward: Vec<f64> = rv
            .iter()
            .map(|x| x.clamp(-self.r_max, self.r_max))
            .collect();
        let characterisation = characterise_actions(mdp, &actions, self.reward, &reward)?;
        let margin_term = characterisation.margin_term(mdp);
        let l1_norm: f64 = reward.iter().map(|x| x.abs()).sum();
        let resolve = resolve_check(mdp, &characterisation, &reward)?;
        let learned = match self.reward {
            RewardKind::State => LearnedReward::state(mdp, reward)?,
            RewardKind::StateAction => LearnedReward::state_action(mdp, reward)?,
        };
        Ok(NgRussellOutcome {
            policy: Policy::Deterministic(resolve.planner_policy.clone()),
            termination: Termination::Solved,
            kind: self.reward,
            objective: margin_term - self.lambda * l1_norm,
            margin_term,
            l1_norm,
            solver_objective,
            characterisation,
            resolve,
            settings: NgRussell {
                formulation,
                ..*self
            },
            status: run.status,
            iterations: run.iterations as usize,
            lp_size: size,
            lp_elapsed,
            reward: learned,
            elapsed: start.elapsed(),
        })
    }

    /// The penalty threshold `λ₀` for `expert` (λ and `R_max` are not used): the optimum of
    /// `max Σ_s t_s` subject to `m(s,a) ≥ t_s ≥ 0` and `‖R‖₁ ≤ 1` (`proofs/ng_russell.md`).
    pub fn threshold(&self, mdp: &Mdp, expert: &Policy) -> Result<Threshold> {
        self.check_with(mdp)?;
        let actions = deterministic_expert(mdp, expert)?;
        let formulation = self.resolved_formulation(mdp);
        let mut lp = MarginLp::new(mdp, &actions, self.reward, formulation)?;
        let (r, t) = (lp.reward.clone(), lp.t.clone());
        let objective: Expression = t.iter().map(|&(_, v)| v).sum();
        let u = lp.vars.add_vector(variable().min(0.0), r.len());
        let mut total = Expression::with_capacity(u.len());
        for (&ri, &ui) in r.iter().zip(&u) {
            lp.constraints.push(constraint!(ui - ri >= 0.0));
            lp.constraints.push(constraint!(ui + ri >= 0.0));
            total.add_mul(1.0, ui);
        }
        lp.constraints.push(constraint!(total <= 1.0));
        let mut wanted = r.clone();
        wanted.extend(t.iter().map(|&(_, v)| v));
        let run = self.run_lp(
            lp.vars,
            objective,
            lp.constraints,
            &wanted,
            "ng-russell threshold",
        )?;
        let (rv, tv) = run.values.split_at(r.len());
        ensure_finite(rv, "Ng–Russell threshold reward")?;
        let reward = rv.to_vec();
        let l1: f64 = reward.iter().map(|x| x.abs()).sum();
        let lambda0 = if l1 > 0.0 {
            let c = characterise_actions(mdp, &actions, self.reward, &reward)?;
            c.margin_term(mdp) / l1
        } else {
            0.0
        };
        let n = mdp.n_states() as f64;
        let g = mdp.discount();
        let a_priori_bound = match self.reward {
            RewardKind::State => n / (1.0 - g),
            RewardKind::StateAction => 1.0 + g * n / (1.0 - g),
        };
        Ok(Threshold {
            lambda0,
            solver_objective: tv.iter().sum(),
            reward,
            a_priori_bound,
            status: run.status,
        })
    }
}

/// Maximises an IRL LP with the named backend through [`solve_lp`] (the answer is the result:
/// [`Acceptance::Solved`]); shared with the trajectory variant.
pub(crate) fn run_irl_lp(
    vars: ProblemVariables,
    objective: Expression,
    constraints: Vec<Constraint>,
    wanted: &[Variable],
    backend: LpBackend,
    control: ClarabelControl,
    what: &str,
) -> Result<LpRun> {
    let method = match backend {
        LpBackend::Clarabel => "irl lp (clarabel)",
        LpBackend::Microlp => "irl lp (microlp)",
    };
    let lp = Lp {
        vars,
        sense: Sense::Maximise,
        objective,
        constraints,
    };
    let solver = LpSolver {
        backend,
        control,
        acceptance: Acceptance::Solved,
        method,
    };
    solve_lp(lp, wanted, false, solver, what)
}

/// Plans for `reward` and compares `Q*` at the expert's actions with the best (see
/// [`ResolveCheck::allowance`] for the tolerance and `proofs/ng_russell.md` for its proof).
fn resolve_check(mdp: &Mdp, c: &Characterisation, reward: &[f64]) -> Result<ResolveCheck> {
    let model = reward_model(mdp, c.kind, reward)?;
    let sol = PolicyIteration::default().solve(&model)?;
    let q = q_from_v(&model, &sol.values);
    ensure_finite(&q, "Ng–Russell re-solve Q values")?;
    let g = mdp.discount();
    let mut q_gap = f64::NEG_INFINITY;
    let mut worst_state = 0;
    for (s, &e) in c.expert.iter().enumerate() {
        let rows = mdp.rows_of(s);
        let best = q[rows.clone()]
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let gap = best - q[rows.start + e as usize];
        if gap > q_gap {
            q_gap = gap;
            worst_state = s;
        }
    }
    let eta = c.violation() + c.error_bound;
    let eta_q = match c.kind {
        RewardKind::State => g * eta,
        RewardKind::StateAction => eta,
    };
    let vnorm = crate::plan::bellman::sup_norm(&sol.values);
    let rounding = crate::plan::certificate::backup_error(&model, model.max_row_len(), vnorm);
    let allowance = eta_q / (1.0 - g) + 2.0 * g * sol.bound + 2.0 * rounding;
    Ok(ResolveCheck {
        same_policy: sol.policy == c.expert,
        planner_policy: sol.policy,
        planner_bound: sol.bound,
        q_gap,
        worst_state,
        allowance,
        optimal: q_gap <= allowance,
    })
}

/// The LP's variables and margin constraints, shared by [`NgRussell::fit`] and
/// [`NgRussell::threshold`].
struct MarginLp {
    vars: ProblemVariables,
    /// Reward variables (per state or per row).
    reward: Vec<Variable>,
    /// `(state, t_s)` for every state with a second action.
    t: Vec<(usize, Variable)>,
    constraints: Vec<Constraint>,
}

impl MarginLp {
    fn new(mdp: &Mdp, expert: &[u32], kind: RewardKind, formulation: Formulation) -> Result<Self> {
        let n = mdp.n_states();
        let g = mdp.discount();
        let mut vars = ProblemVariables::new();
        let reward = vars.add_vector(variable(), kind.len(mdp));
        // The reward entry that V^π accumulates at state j: R(j) or R(j, π(j)).
        let r_pi = |j: usize| match kind {
            RewardKind::State => reward[j],
            RewardKind::StateAction => reward[mdp.row(j, expert[j] as usize)],
        };
        let p_pi = Policy::Deterministic(expert.to_vec()).transition_matrix(mdp);
        let mut constraints = Vec::new();
        // `lin(d)` is the linear form of `d·V^π` for a sparse difference `d` of rows.
        let values: Option<Vec<Variable>> = match formulation {
            Formulation::Values => {
                let v = vars.add_vector(variable(), n);
                let (rp, ci, pv) = (
                    p_pi.symbolic().row_ptr(),
                    p_pi.symbolic().col_idx(),
                    p_pi.val(),
                );
                for s in 0..n {
                    let mut e = Expression::with_capacity(rp[s + 1] as usize - rp[s] as usize + 2);
                    e.add_mul(1.0, v[s]);
                    for k in rp[s] as usize..rp[s + 1] as usize {
                        e.add_mul(-g * pv[k], v[ci[k] as usize]);
                    }
                    e.add_mul(-1.0, r_pi(s));
                    constraints.push(constraint!(e == 0.0));
                }
                Some(v)
            }
            _ => None,
        };
        let dense = match formulation {
            Formulation::Values => None,
            _ => Some(dense_resolvent_transposed(&p_pi, g)?),
        };
        let mut t = Vec::new();
        let mut coeff = vec![0.0; n];
        for (s, &e) in expert.iter().enumerate() {
            if mdp.n_actions(s) < 2 {
                continue;
            }
            let ts = vars.add(variable().min(0.0));
            t.push((s, ts));
            let erow = mdp.row(s, e as usize);
            for (a, row) in mdp.rows_of(s).enumerate() {
                if a == e as usize {
                    continue;
                }
                let d = row_difference(mdp, erow, row);
                let scale = match kind {
                    RewardKind::State => 1.0,
                    RewardKind::StateAction => g,
                };
                let mut expr;
                match (&values, &dense) {
                    (Some(v), _) => {
                        expr = Expression::with_capacity(d.len() + 3);
                        for &(k, dk) in &d {
                            expr.add_mul(scale * dk, v[k]);
                        }
                    }
                    (None, Some(nt)) => {
                        // coeff = dᵀN = Σ_k d_k N(k, ·); column k of Nᵀ is row k of N.
                        coeff.iter_mut().for_each(|c| *c = 0.0);
                        for &(k, dk) in &d {
                            let col = nt.col(k);
                            for (j, c) in coeff.iter_mut().enumerate() {
                                *c += dk * col[j];
                            }
                        }
                        expr = Expression::with_capacity(n + 2);
                        for (j, &c) in coeff.iter().enumerate() {
                            if c != 0.0 {
                                expr.add_mul(scale * c, r_pi(j));
                            }
                        }
                    }
                    (None, None) => unreachable!("one formulation is always built"),
                }
                if kind == RewardKind::StateAction {
                    expr.add_mul(1.0, reward[erow]);
                    expr.add_mul(-1.0, reward[row]);
                }
                expr.add_mul(-1.0, ts);
                constraints.push(constraint!(expr >= 0.0));
            }
        }
        Ok(MarginLp {
            vars,
            reward,
            t,
            constraints,
        })
    }

    /// Adds `−R_max ≤ R_i ≤ R_max` as constraints (good_lp turns variable bounds into rows
    /// for clarabel anyway).
    fn bound_rewards(&mut self, r_max: f64) {
        for &ri in &self.reward {
            self.constraints.push(constraint!(ri <= r_max));
            self.constraints.push(constraint!(ri >= -r_max));
        }
    }
}

/// `P(·|erow) − P(·|row)` as sorted `(next state, value)` pairs (exact zeros dropped).
fn row_difference(mdp: &Mdp, erow: usize, row: usize) -> Vec<(usize, f64)> {
    let (n1, p1) = mdp.successors(erow);
    let (n2, p2) = mdp.successors(row);
    let mut out = Vec::with_capacity(n1.len() + n2.len());
    let (mut i, mut j) = (0, 0);
    while i < n1.len() || j < n2.len() {
        let (k, v) = if j == n2.len() || (i < n1.len() && n1[i] < n2[j]) {
            i += 1;
            (n1[i - 1], p1[i - 1])
        } else if i == n1.len() || n2[j] < n1[i] {
            j += 1;
            (n2[j - 1], -p2[j - 1])
        } else {
            i += 1;
            j += 1;
            (n1[i - 1], p1[i - 1] - p2[j - 1])
        };
        if v != 0.0 {
            out.push((k as usize, v));
        }
    }
    out
}

/// `Nᵀ = ((I − γP_π)⁻¹)ᵀ` by a dense LU of `I − γP_π` (column `k` of the result is row `k` of
/// `N`). `O(n³)`; the paper formulation needs every entry of the rows `d N` anyway.
fn dense_resolvent_transposed(p_pi: &SparseRowMat<u32, f64>, g: f64) -> Result<Mat<f64>> {
    let n = p_pi.nrows();
    // Aᵀ = I − γP_πᵀ; solving Aᵀ X = I gives X = (A⁻¹)ᵀ = Nᵀ.
    let mut at = Mat::<f64>::identity(n, n);
    let (rp, ci, pv) = (
        p_pi.symbolic().row_ptr(),
        p_pi.symbolic().col_idx(),
        p_pi.val(),
    );
    for i in 0..n {
        for k in rp[i] as usize..rp[i + 1] as usize {
            at[(ci[k] as usize, i)] -= g * pv[k];
        }
    }
    let lu = at.partial_piv_lu();
    let x = lu.solve(Mat::<f64>::identity(n, n));
    for j in 0..n {
        for i in 0..n {
            if !x[(i, j)].is_finite() {
                return Err(Error::NonFinite {
                    context: format!("Ng–Russell: (I − γP_π)⁻¹ entry ({j}, {i})"),
                });
            }
        }
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::Rewards;

    /// Two states; action 0 stays, action 1 switches. Reward 1 in state 1.
    fn two_state(g: f64) -> Mdp {
        Mdp::builder(2, 2)
            .transition(0, 0, 0, 1.0)
            .transition(0, 1, 1, 1.0)
            .transition(1, 0, 1, 1.0)
            .transition(1, 1, 0, 1.0)
            .rewards(Rewards::PerState(vec![0.0, 1.0]))
            .discount(g)
            .build()
            .unwrap()
    }

    #[test]
    fn margins_match_hand_computation() {
        // π = (switch, stay): V = N R with R = (0, 1): V(1) = 1/(1−γ), V(0) = γ/(1−γ).
        // m(0, stay) = V(1) − V(0) = 1; m(1, switch) = V(1) − V(0) = 1.
        let m = two_state(0.5);
        let pi = Policy::Deterministic(vec![1, 0]);
        let c = characterise(&m, &pi, RewardKind::State, &[0.0, 1.0]).unwrap();
        assert!((c.margins[0] - 1.0).abs() < 1e-14);
        assert!((c.margins[3] - 1.0).abs() < 1e-14);
        assert_eq!(c.margins[1], 0.0);
        assert!(c.holds() && c.is_strict());
        // State-action margins are advantages: γ times the state ones.
        let sa = m.expand_state_values(&[0.0, 1.0]);
        let c = characterise(&m, &pi, RewardKind::StateAction, &sa).unwrap();
        assert!((c.margins[0] - 0.5).abs() < 1e-14);
        // The opposite policy violates it.
        let bad = Policy::Deterministic(vec![0, 1]);
        let c = characterise(&m, &bad, RewardKind::State, &[0.0, 1.0]).unwrap();
        assert!(!c.holds());
    }

    #[test]
    fn row_difference_merges_sorted_rows() {
        let m = Mdp::builder(3, 2)
            .transitions_rows(vec![
                vec![(0, 0.5), (2, 0.5)],
                vec![(1, 0.5), (2, 0.5)],
                vec![(0, 1.0)],
                vec![(0, 1.0)],
                vec![(2, 1.0)],
                vec![(2, 1.0)],
            ])
            .rewards(Rewards::PerState(vec![0.0; 3]))
            .discount(0.9)
            .build()
            .unwrap();
        assert_eq!(row_difference(&m, 0, 1), vec![(0, 0.5), (1, -0.5)]);
        assert!(row_difference(&m, 2, 3).is_empty());
    }

    #[test]
    fn expert_from_pairs_errors_name_the_state() {
        let m = two_state(0.9);
        assert_eq!(
            expert_from_pairs(&m, [(0, 1), (1, 0), (0, 1)]).unwrap(),
            vec![1, 0]
        );
        assert!(matches!(
            expert_from_pairs(&m, [(0, 1)]),
            Err(Error::Policy(PolicyError::BadDistribution { state: 1, .. }))
        ));
        assert!(matches!(
            expert_from_pairs(&m, [(0, 1), (0, 0), (1, 0)]),
            Err(Error::Policy(PolicyError::BadDistribution { state: 0, .. }))
        ));
        assert!(matches!(
            expert_from_pairs(&m, [(0, 2)]),
            Err(Error::Policy(PolicyError::ActionOutOfRange {
                state: 0,
                ..
            }))
        ));
        assert!(matches!(
            expert_from_pairs(&m, [(5, 0)]),
            Err(Error::Setting { name: "expert", .. })
        ));
    }

    #[test]
    fn one_hot_stochastic_expert_is_deterministic() {
        let m = two_state(0.9);
        let p = Policy::Stochastic(vec![0.0, 1.0, 1.0, 0.0]);
        assert_eq!(deterministic_expert(&m, &p).unwrap(), vec![1, 0]);
        let q = Policy::Stochastic(vec![0.5, 0.5, 1.0, 0.0]);
        assert!(matches!(
            deterministic_expert(&m, &q),
            Err(Error::Policy(PolicyError::BadDistribution { state: 0, .. }))
        ));
    }
}
