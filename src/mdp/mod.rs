//! The model: [`Mdp`], its [`builder`], [`policy`] types and [`features`]. No algorithms.
//!
//! Layout (docs/formats.md conventions): states `0..S`; state `s` has `A(s)` actions whose rows are
//! `offset(s) .. offset(s) + A(s)` of a sparse row-major transition matrix of shape
//! `(Σ_s A(s)) × S` with `u32` indices. Every row is a probability distribution over next states,
//! with strictly increasing column indices and no explicit zeros.

pub mod builder;
pub mod features;
pub mod policy;

pub use builder::{MdpBuilder, Rewards, ROW_SUM_TOLERANCE};
pub use features::FeatureMap;
pub use policy::{NonStationaryPolicy, Policy};

use faer::sparse::{SparseRowMat, SparseRowMatRef};
use std::ops::Range;
use std::sync::Arc;

use crate::error::{ModelError, Result};

/// Transition structure shared between models that differ only in rewards (IRL re-solves the
/// same dynamics under many rewards, so it is reference-counted, never copied).
#[derive(Debug)]
pub struct Dynamics {
    /// `offsets[s] = Σ_{s' < s} A(s')`, length `S + 1`.
    offsets: Vec<usize>,
    /// `Some(A)` when every state has `A` actions.
    uniform_actions: Option<usize>,
    /// Row-major `(rows × S)` transition matrix.
    transitions: SparseRowMat<u32, f64>,
    /// Most entries in one row.
    max_row_len: usize,
    /// `max_row |Σ_j P(j|row) − 1|` as computed, plus the rounding of that sum.
    row_sum_defect: f64,
}

/// A validated finite Markov decision process. An `Mdp` that exists is valid: algorithms never
/// re-check it.
#[derive(Debug, Clone)]
pub struct Mdp {
    dynamics: Arc<Dynamics>,
    rewards: Vec<f64>,
    discount: f64,
    horizon: Option<usize>,
    initial: Vec<f64>,
    features: Option<FeatureMap>,
}

impl Mdp {
    /// Starts a builder for a model with `n_states` states and `actions` actions in every state.
    pub fn builder(n_states: usize, actions: usize) -> MdpBuilder {
        MdpBuilder::new(n_states, vec![actions; n_states])
    }

    /// Starts a builder for a model with per-state action counts.
    pub fn builder_per_state(actions_per_state: Vec<usize>) -> MdpBuilder {
        let n = actions_per_state.len();
        MdpBuilder::new(n, actions_per_state)
    }

    pub(crate) fn from_parts(
        offsets: Vec<usize>,
        transitions: SparseRowMat<u32, f64>,
        rewards: Vec<f64>,
        discount: f64,
        horizon: Option<usize>,
        initial: Vec<f64>,
        features: Option<FeatureMap>,
    ) -> Mdp {
        let n = offsets.len() - 1;
        let first = offsets[1] - offsets[0];
        let uniform = (0..n).all(|s| offsets[s + 1] - offsets[s] == first);
        let (rp, vals) = (transitions.symbolic().row_ptr(), transitions.val());
        let mut max_row_len = 0usize;
        let mut defect = 0.0f64;
        for w in rp.windows(2) {
            let (a, b) = (w[0] as usize, w[1] as usize);
            max_row_len = max_row_len.max(b - a);
            defect = defect.max((vals[a..b].iter().sum::<f64>() - 1.0).abs());
        }
        let row_sum_defect = defect + max_row_len as f64 * f64::EPSILON;
        Mdp {
            dynamics: Arc::new(Dynamics {
                offsets,
                uniform_actions: uniform.then_some(first),
                transitions,
                max_row_len,
                row_sum_defect,
            }),
            rewards,
            discount,
            horizon,
            initial,
            features,
        }
    }

    /// Number of states `S`.
    pub fn n_states(&self) -> usize {
        self.dynamics.offsets.len() - 1
    }
    /// Number of state-action rows `Σ_s A(s)`.
    pub fn n_rows(&self) -> usize {
        *self.dynamics.offsets.last().unwrap()
    }
    /// Number of actions in state `s`.
    pub fn n_actions(&self, s: usize) -> usize {
        self.dynamics.offsets[s + 1] - self.dynamics.offsets[s]
    }
    /// `Some(A)` when every state has the same number of actions.
    pub fn uniform_actions(&self) -> Option<usize> {
        self.dynamics.uniform_actions
    }
    /// The largest number of actions of any state.
    pub fn max_actions(&self) -> usize {
        self.dynamics.uniform_actions.unwrap_or_else(|| {
            (0..self.n_states())
                .map(|s| self.n_actions(s))
                .max()
                .unwrap_or(0)
        })
    }
    /// Row offsets, length `S + 1`.
    pub fn offsets(&self) -> &[usize] {
        &self.dynamics.offsets
    }
    /// Row index of `(s, a)`.
    pub fn row(&self, s: usize, a: usize) -> usize {
        debug_assert!(a < self.n_actions(s));
        self.dynamics.offsets[s] + a
    }
    /// The rows of state `s`.
    pub fn rows_of(&self, s: usize) -> Range<usize> {
        self.dynamics.offsets[s]..self.dynamics.offsets[s + 1]
    }
    /// The state a row belongs to (binary search; O(log S)).
    pub fn state_of_row(&self, row: usize) -> usize {
        match self.dynamics.offsets.binary_search(&row) {
            Ok(mut s) => {
                // Skip states with zero actions cannot happen (validated), so s is the owner.
                while self.dynamics.offsets[s + 1] == row {
                    s += 1;
                }
                s
            }
            Err(s) => s - 1,
        }
    }
    /// The sparse row-major transition matrix `(rows × S)`.
    pub fn transitions(&self) -> SparseRowMatRef<'_, u32, f64> {
        self.dynamics.transitions.as_ref()
    }
    /// CSR arrays of the transition matrix: `(row_ptr, next_states, probabilities)`.
    pub fn csr(&self) -> (&[u32], &[u32], &[f64]) {
        let p = &self.dynamics.transitions;
        (p.symbolic().row_ptr(), p.symbolic().col_idx(), p.val())
    }
    /// Successors of a row as `(next_states, probabilities)`.
    pub fn successors(&self, row: usize) -> (&[u32], &[f64]) {
        let (rp, ci, v) = self.csr();
        let (a, b) = (rp[row] as usize, rp[row + 1] as usize);
        (&ci[a..b], &v[a..b])
    }
    /// Number of stored transition entries.
    pub fn nnz(&self) -> usize {
        self.dynamics.transitions.val().len()
    }
    /// Most successors of any row.
    pub fn max_row_len(&self) -> usize {
        self.dynamics.max_row_len
    }
    /// `max_row |Σ_j P(j|row) − 1|` of the stored probabilities (rows are accepted within
    /// [`ROW_SUM_TOLERANCE`]), plus the rounding of computing that sum. Error bounds treat the
    /// model as its row-normalised version and add this defect to their allowance.
    pub fn row_sum_defect(&self) -> f64 {
        self.dynamics.row_sum_defect
    }
    /// Expected reward `r(s, a)` per row.
    pub fn rewards(&self) -> &[f64] {
        &self.rewards
    }
    /// `max |r(s,a)|`, the reward scale `R_max` used in relative tolerances.
    pub fn reward_scale(&self) -> f64 {
        self.rewards.iter().fold(0.0f64, |m, r| m.max(r.abs()))
    }
    /// Discount `γ` (may be 1 for finite-horizon models).
    pub fn discount(&self) -> f64 {
        self.discount
    }
    /// Finite horizon `T`, if the model has one.
    pub fn horizon(&self) -> Option<usize> {
        self.horizon
    }
    /// Initial distribution `ρ`.
    pub fn initial(&self) -> &[f64] {
        &self.initial
    }
    /// State feature map, if any.
    pub fn features(&self) -> Option<&FeatureMap> {
        self.features.as_ref()
    }

    /// The same dynamics with other per-row rewards (validated; the dynamics are shared).
    pub fn with_rewards(&self, rewards: Vec<f64>) -> Result<Mdp, ModelError> {
        builder::check_rewards(self, &rewards)?;
        Ok(Mdp {
            rewards,
            ..self.clone()
        })
    }

    /// The same dynamics with a reward per state, copied to every action of that state.
    pub fn with_state_rewards(&self, state_rewards: &[f64]) -> Result<Mdp, ModelError> {
        if state_rewards.len() != self.n_states() {
            return Err(ModelError::Length {
                field: "state_rewards",
                expected: self.n_states(),
                found: state_rewards.len(),
            });
        }
        let rewards = self.expand_state_values(state_rewards);
        self.with_rewards(rewards)
    }

    /// Copies one value per state to every row of that state.
    pub fn expand_state_values(&self, per_state: &[f64]) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.n_rows());
        for (s, &x) in per_state.iter().enumerate() {
            out.extend(std::iter::repeat_n(x, self.n_actions(s)));
        }
        out
    }

    /// The same model with another discount.
    pub fn with_discount(&self, discount: f64) -> Result<Mdp, ModelError> {
        builder::check_discount(discount, self.horizon)?;
        Ok(Mdp {
            discount,
            ..self.clone()
        })
    }

    /// The same model with another horizon (`None` makes it infinite-horizon discounted).
    pub fn with_horizon(&self, horizon: Option<usize>) -> Result<Mdp, ModelError> {
        builder::check_discount(self.discount, horizon)?;
        Ok(Mdp {
            horizon,
            ..self.clone()
        })
    }

    /// The same model with another initial distribution.
    pub fn with_initial(&self, initial: Vec<f64>) -> Result<Mdp, ModelError> {
        builder::check_initial(&initial, self.n_states())?;
        Ok(Mdp {
            initial,
            ..self.clone()
        })
    }

    /// The same model with a state feature map (or none).
    pub fn with_features(&self, features: Option<FeatureMap>) -> Result<Mdp, ModelError> {
        if let Some(f) = &features {
            f.check_states(self.n_states())?;
        }
        Ok(Mdp {
            features,
            ..self.clone()
        })
    }

    /// `r(s,a) + γ Σ_{s'} P(s'|s,a) v(s')` for one row.
    #[inline]
    pub fn backup(&self, row: usize, v: &[f64]) -> f64 {
        self.rewards[row] + self.discount * self.expect(row, v)
    }

    /// `Σ_{s'} P(s'|s,a) v(s')` for one row.
    #[inline]
    pub fn expect(&self, row: usize, v: &[f64]) -> f64 {
        let (ns, ps) = self.successors(row);
        dot_gather(ns, ps, v)
    }
}

pub use crate::numeric::dot_gather;
