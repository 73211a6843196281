//! Validating construction of an [`Mdp`] from triplets, per-row successor lists, dense arrays or
//! raw CSR arrays. `build` rejects every invalid model with a [`ModelError`] naming the first
//! offending state, action, row or entry.

use faer::sparse::{SparseRowMat, SymbolicSparseRowMat};

use super::{FeatureMap, Mdp};
use crate::error::ModelError;

/// Row sums must equal 1 within this tolerance (docs/formats.md).
pub const ROW_SUM_TOLERANCE: f64 = 1e-9;

/// Where the rewards come from. All forms are turned into expected rewards per row `r(s,a)`.
#[derive(Debug, Clone)]
pub enum Rewards {
    /// `r(s,a)`, one per row (state-major).
    PerRow(Vec<f64>),
    /// `r(s)`, copied to every action of the state.
    PerState(Vec<f64>),
    /// `r(s,a,s')` as `(state, action, next_state, reward)` entries (missing entries are 0);
    /// the expected reward is `Σ_{s'} P(s'|s,a) r(s,a,s')`.
    PerTransition(Vec<(usize, usize, usize, f64)>),
    /// `r(s,a,s')` dense, `rows × S` row-major.
    PerTransitionDense(Vec<f64>),
}

#[derive(Debug, Clone)]
enum TransitionInput {
    None,
    Triplets(Vec<(usize, usize, usize, f64)>),
    Rows(Vec<Vec<(usize, f64)>>),
    Dense(Vec<f64>),
    Csr {
        row_ptr: Vec<usize>,
        next: Vec<u64>,
        prob: Vec<f64>,
    },
    Csr32 {
        row_ptr: Vec<usize>,
        next: Vec<u32>,
        prob: Vec<f64>,
    },
}

/// Builder for [`Mdp`]; see the module docs. Methods may be chained in any order; nothing is
/// checked until [`MdpBuilder::build`].
///
/// ```
/// use apprentice::mdp::{Mdp, Rewards};
/// // Two states, two actions: "stay" and "switch"; reward 1 for being in state 1.
/// let mdp = Mdp::builder(2, 2)
///     .transition(0, 0, 0, 1.0).transition(0, 1, 1, 1.0)
///     .transition(1, 0, 1, 1.0).transition(1, 1, 0, 1.0)
///     .rewards(Rewards::PerState(vec![0.0, 1.0]))
///     .discount(0.9)
///     .build()?;
/// assert_eq!(mdp.n_rows(), 4);
/// # Ok::<(), apprentice::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct MdpBuilder {
    n_states: usize,
    actions: Vec<usize>,
    transitions: TransitionInput,
    rewards: Option<Rewards>,
    discount: Option<f64>,
    horizon: Option<usize>,
    initial: Option<Vec<f64>>,
    features: Option<FeatureMap>,
    renormalise: bool,
}

impl MdpBuilder {
    pub(crate) fn new(n_states: usize, actions: Vec<usize>) -> Self {
        MdpBuilder {
            n_states,
            actions,
            transitions: TransitionInput::None,
            rewards: None,
            discount: None,
            horizon: None,
            initial: None,
            features: None,
            renormalise: false,
        }
    }

    /// Adds probability `p` of moving from `s` to `next` under action `a`. Repeated entries
    /// for the same `(s, a, next)` are summed.
    pub fn transition(mut self, s: usize, a: usize, next: usize, p: f64) -> Self {
        if !matches!(self.transitions, TransitionInput::Triplets(_)) {
            self.transitions = TransitionInput::Triplets(Vec::new());
        }
        if let TransitionInput::Triplets(t) = &mut self.transitions {
            t.push((s, a, next, p));
        }
        self
    }

    /// Sets all transitions as `(state, action, next_state, probability)` triplets.
    pub fn transitions_triplets(mut self, triplets: Vec<(usize, usize, usize, f64)>) -> Self {
        self.transitions = TransitionInput::Triplets(triplets);
        self
    }

    /// Sets all transitions as one successor list `[(next_state, probability)]` per row.
    pub fn transitions_rows(mut self, rows: Vec<Vec<(usize, f64)>>) -> Self {
        self.transitions = TransitionInput::Rows(rows);
        self
    }

    /// Sets all transitions as a dense `rows × S` row-major array.
    pub fn transitions_dense(mut self, dense: Vec<f64>) -> Self {
        self.transitions = TransitionInput::Dense(dense);
        self
    }

    /// Sets all transitions from raw CSR arrays (`row_ptr` of length rows + 1). Column indices
    /// need not be sorted; duplicates are summed.
    pub fn transitions_csr(mut self, row_ptr: Vec<usize>, next: Vec<u64>, prob: Vec<f64>) -> Self {
        self.transitions = TransitionInput::Csr {
            row_ptr,
            next,
            prob,
        };
        self
    }

    /// [`MdpBuilder::transitions_csr`] with `u32` next states: the arrays are validated and
    /// compacted in place and become the model's own (no copy), which keeps the peak memory of
    /// building a large model close to its final size.
    pub fn transitions_csr_u32(
        mut self,
        row_ptr: Vec<usize>,
        next: Vec<u32>,
        prob: Vec<f64>,
    ) -> Self {
        self.transitions = TransitionInput::Csr32 {
            row_ptr,
            next,
            prob,
        };
        self
    }

    /// Sets the rewards.
    pub fn rewards(mut self, rewards: Rewards) -> Self {
        self.rewards = Some(rewards);
        self
    }

    /// Sets the discount `γ` (required unless a horizon is set, when it defaults to 1).
    pub fn discount(mut self, discount: f64) -> Self {
        self.discount = Some(discount);
        self
    }

    /// Makes the model finite-horizon with `T` steps.
    pub fn horizon(mut self, horizon: Option<usize>) -> Self {
        self.horizon = horizon;
        self
    }

    /// Sets the initial distribution (default: uniform).
    pub fn initial(mut self, initial: Vec<f64>) -> Self {
        self.initial = Some(initial);
        self
    }

    /// Sets the state feature map.
    pub fn features(mut self, features: FeatureMap) -> Self {
        self.features = Some(features);
        self
    }

    /// Divide every row by its sum instead of rejecting rows that do not sum to 1 (rows must
    /// still be finite, non-negative and have a positive sum). Off by default: never silent.
    pub fn renormalise(mut self, yes: bool) -> Self {
        self.renormalise = yes;
        self
    }

    /// Validates everything and builds the model.
    pub fn build(self) -> Result<Mdp, ModelError> {
        let n = self.n_states;
        if n == 0 {
            return Err(ModelError::NoStates);
        }
        if n > u32::MAX as usize {
            return Err(ModelError::TooLarge {
                what: "states",
                value: n,
            });
        }
        if self.actions.len() != n {
            return Err(ModelError::Length {
                field: "actions_per_state",
                expected: n,
                found: self.actions.len(),
            });
        }
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0usize);
        for (s, &a) in self.actions.iter().enumerate() {
            if a == 0 {
                return Err(ModelError::NoActions { state: s });
            }
            let next = offsets[s]
                .checked_add(a)
                .filter(|&r| r <= u32::MAX as usize)
                .ok_or(ModelError::TooLarge {
                    what: "state-action rows",
                    value: offsets[s].saturating_add(a),
                })?;
            offsets.push(next);
        }
        let rows = offsets[n];
        let discount = match (self.discount, self.horizon) {
            (Some(g), h) => {
                check_discount(g, h)?;
                g
            }
            (None, Some(h)) => {
                check_discount(1.0, Some(h))?;
                1.0
            }
            (None, None) => return Err(ModelError::Missing { field: "discount" }),
        };
        let layout = Layout { offsets: &offsets };
        let (row_ptr, next, prob) = match self.transitions {
            TransitionInput::None => {
                return Err(ModelError::Missing {
                    field: "transitions",
                })
            }
            TransitionInput::Triplets(t) => {
                let (rp, nx, pr) = layout.csr_from_triplets(t)?;
                layout.normalise_csr(rp, nx, pr, n, self.renormalise)?
            }
            TransitionInput::Rows(r) => {
                let (rp, nx, pr) = layout.csr_from_rows(r)?;
                layout.normalise_csr(rp, nx, pr, n, self.renormalise)?
            }
            TransitionInput::Dense(d) => {
                let (rp, nx, pr) = layout.csr_from_dense(d, n)?;
                layout.normalise_csr(rp, nx, pr, n, self.renormalise)?
            }
            TransitionInput::Csr {
                row_ptr,
                next,
                prob,
            } => {
                check_csr_lengths(&row_ptr, next.len(), prob.len(), rows)?;
                layout.normalise_csr(row_ptr, next, prob, n, self.renormalise)?
            }
            TransitionInput::Csr32 {
                row_ptr,
                next,
                prob,
            } => {
                check_csr_lengths(&row_ptr, next.len(), prob.len(), rows)?;
                layout.normalise_csr(row_ptr, next, prob, n, self.renormalise)?
            }
        };
        let transitions = assemble(rows, n, row_ptr, next, prob)?;
        let mut mdp = Mdp::from_parts(
            offsets,
            transitions,
            Vec::new(),
            discount,
            self.horizon,
            vec![1.0 / n as f64; n],
            None,
        );
        let rewards = match self.rewards {
            None => return Err(ModelError::Missing { field: "rewards" }),
            Some(r) => expected_rewards(&mdp, r)?,
        };
        check_rewards(&mdp, &rewards)?;
        mdp.rewards = rewards;
        if let Some(init) = self.initial {
            check_initial(&init, n)?;
            mdp.initial = init;
        }
        if let Some(f) = self.features {
            f.check_states(n)?;
            mdp.features = Some(f);
        }
        Ok(mdp)
    }
}

struct Layout<'a> {
    offsets: &'a [usize],
}

type Csr = (Vec<usize>, Vec<u64>, Vec<f64>);

/// Index types accepted for next states: compaction works in place on either, and a `u32`
/// array becomes the model's own without a copy.
trait NextIndex: Copy + PartialEq + PartialOrd + Ord {
    fn as_u64(self) -> u64;
    fn into_u32(v: Vec<Self>) -> Vec<u32>;
}

impl NextIndex for u64 {
    fn as_u64(self) -> u64 {
        self
    }
    fn into_u32(v: Vec<u64>) -> Vec<u32> {
        // Every entry was checked to be below the number of states (≤ u32::MAX).
        v.into_iter().map(|c| c as u32).collect()
    }
}

impl NextIndex for u32 {
    fn as_u64(self) -> u64 {
        u64::from(self)
    }
    fn into_u32(v: Vec<u32>) -> Vec<u32> {
        v
    }
}

fn check_csr_lengths(
    row_ptr: &[usize],
    next: usize,
    prob: usize,
    rows: usize,
) -> Result<(), ModelError> {
    if row_ptr.len() != rows + 1 {
        return Err(ModelError::Length {
            field: "indptr",
            expected: rows + 1,
            found: row_ptr.len(),
        });
    }
    if next != prob {
        return Err(ModelError::Length {
            field: "data",
            expected: next,
            found: prob,
        });
    }
    Ok(())
}

/// Validated CSR arrays with u32 indices: `(row_ptr, next_states, probabilities)`.
type Csr32 = (Vec<u32>, Vec<u32>, Vec<f64>);

impl Layout<'_> {
    fn rows(&self) -> usize {
        *self.offsets.last().unwrap()
    }
    fn state_action(&self, row: usize) -> (usize, usize) {
        let s = self.offsets.partition_point(|&o| o <= row) - 1;
        (s, row - self.offsets[s])
    }
    fn row_of(&self, s: usize, a: usize) -> Result<usize, ModelError> {
        let n = self.offsets.len() - 1;
        if s >= n || a >= self.offsets[s + 1] - self.offsets[s] {
            return Err(ModelError::NoSuchAction {
                state: s,
                action: a,
            });
        }
        Ok(self.offsets[s] + a)
    }

    fn csr_from_triplets(&self, t: Vec<(usize, usize, usize, f64)>) -> Result<Csr, ModelError> {
        let mut keyed = Vec::with_capacity(t.len());
        for (s, a, next, p) in t {
            keyed.push((self.row_of(s, a)?, next, p));
        }
        keyed.sort_by_key(|&(r, c, _)| (r, c));
        let rows = self.rows();
        let mut row_ptr = vec![0usize; rows + 1];
        let mut next = Vec::with_capacity(keyed.len());
        let mut prob = Vec::with_capacity(keyed.len());
        for &(r, c, p) in &keyed {
            row_ptr[r + 1] += 1;
            next.push(c as u64);
            prob.push(p);
        }
        for r in 0..rows {
            row_ptr[r + 1] += row_ptr[r];
        }
        Ok((row_ptr, next, prob))
    }

    fn csr_from_rows(&self, lists: Vec<Vec<(usize, f64)>>) -> Result<Csr, ModelError> {
        let rows = self.rows();
        if lists.len() != rows {
            return Err(ModelError::Length {
                field: "transitions",
                expected: rows,
                found: lists.len(),
            });
        }
        let nnz = lists.iter().map(Vec::len).sum();
        let mut row_ptr = Vec::with_capacity(rows + 1);
        row_ptr.push(0);
        let mut next = Vec::with_capacity(nnz);
        let mut prob = Vec::with_capacity(nnz);
        for l in lists {
            for (c, p) in l {
                next.push(c as u64);
                prob.push(p);
            }
            row_ptr.push(next.len());
        }
        Ok((row_ptr, next, prob))
    }

    fn csr_from_dense(&self, d: Vec<f64>, n: usize) -> Result<Csr, ModelError> {
        let rows = self.rows();
        if d.len() != rows * n {
            return Err(ModelError::Length {
                field: "transitions (dense rows × states)",
                expected: rows * n,
                found: d.len(),
            });
        }
        let mut row_ptr = Vec::with_capacity(rows + 1);
        row_ptr.push(0);
        let mut next = Vec::new();
        let mut prob = Vec::new();
        for r in 0..rows {
            for (c, &p) in d[r * n..(r + 1) * n].iter().enumerate() {
                if p != 0.0 {
                    next.push(c as u64);
                    prob.push(p);
                }
            }
            row_ptr.push(next.len());
        }
        Ok((row_ptr, next, prob))
    }

    /// Checks pointers, ranges and probabilities; sorts each row, sums duplicates, drops zeros,
    /// checks row sums (or renormalises). Works in place.
    fn normalise_csr<I: NextIndex>(
        &self,
        row_ptr: Vec<usize>,
        mut next: Vec<I>,
        mut prob: Vec<f64>,
        n: usize,
        renormalise: bool,
    ) -> Result<Csr32, ModelError> {
        let rows = self.rows();
        if row_ptr[0] != 0 || *row_ptr.last().unwrap() != next.len() {
            return Err(ModelError::Length {
                field: "indices (as claimed by indptr)",
                expected: *row_ptr.last().unwrap(),
                found: next.len(),
            });
        }
        if next.len() > u32::MAX as usize {
            return Err(ModelError::TooLarge {
                what: "transition entries",
                value: next.len(),
            });
        }
        let mut out_ptr = Vec::with_capacity(rows + 1);
        out_ptr.push(0u32);
        let mut w = 0usize; // write cursor (compaction in place)
        let mut pairs: Vec<(I, f64)> = Vec::new();
        for r in 0..rows {
            let (a, b) = (row_ptr[r], row_ptr[r + 1]);
            if b < a || b > next.len() {
                let (state, action) = self.state_action(r);
                return Err(ModelError::MissingRow {
                    row: r,
                    state,
                    action,
                });
            }
            let (state, action) = self.state_action(r);
            for k in a..b {
                if next[k].as_u64() >= n as u64 {
                    return Err(ModelError::NextStateOutOfRange {
                        row: r,
                        state,
                        action,
                        next: next[k].as_u64(),
                        n_states: n,
                    });
                }
                let p = prob[k];
                // Renormalising accepts any finite non-negative weight; otherwise p ∈ [0, 1].
                let allowed = if renormalise {
                    p >= 0.0
                } else {
                    (0.0..=1.0).contains(&p)
                };
                if !p.is_finite() || !allowed {
                    return Err(ModelError::BadProbability {
                        row: r,
                        state,
                        action,
                        next: next[k].as_u64() as usize,
                        value: p,
                    });
                }
            }
            let sorted = next[a..b].windows(2).all(|x| x[0] < x[1]);
            let start = w;
            if sorted {
                for k in a..b {
                    if prob[k] != 0.0 {
                        next[w] = next[k];
                        prob[w] = prob[k];
                        w += 1;
                    }
                }
            } else {
                pairs.clear();
                pairs.extend((a..b).map(|k| (next[k], prob[k])));
                pairs.sort_by_key(|x| x.0);
                for &(c, p) in &pairs {
                    if w > start && next[w - 1] == c {
                        prob[w - 1] += p;
                    } else if p != 0.0 {
                        next[w] = c;
                        prob[w] = p;
                        w += 1;
                    }
                }
            }
            let sum: f64 = prob[start..w].iter().sum();
            if renormalise && sum > 0.0 && sum.is_finite() {
                for p in &mut prob[start..w] {
                    *p /= sum;
                }
            } else if (sum - 1.0).abs() > ROW_SUM_TOLERANCE || !sum.is_finite() {
                if start == w {
                    return Err(ModelError::MissingRow {
                        row: r,
                        state,
                        action,
                    });
                }
                return Err(ModelError::RowSum {
                    row: r,
                    state,
                    action,
                    sum,
                    tolerance: ROW_SUM_TOLERANCE,
                });
            }
            for p in &prob[start..w] {
                if *p > 1.0 + ROW_SUM_TOLERANCE {
                    return Err(ModelError::BadProbability {
                        row: r,
                        state,
                        action,
                        next: next[start].as_u64() as usize,
                        value: *p,
                    });
                }
            }
            out_ptr.push(w as u32);
        }
        next.truncate(w);
        prob.truncate(w);
        let next32 = I::into_u32(next);
        prob.shrink_to_fit();
        Ok((out_ptr, next32, prob))
    }
}

fn assemble(
    rows: usize,
    n: usize,
    row_ptr: Vec<u32>,
    next: Vec<u32>,
    prob: Vec<f64>,
) -> Result<SparseRowMat<u32, f64>, ModelError> {
    if rows > u32::MAX as usize {
        return Err(ModelError::TooLarge {
            what: "state-action rows",
            value: rows,
        });
    }
    // Indices are in range and strictly increasing within rows (checked above), so
    // `new_checked` cannot panic.
    let sym = SymbolicSparseRowMat::new_checked(rows, n, row_ptr, None, next);
    Ok(SparseRowMat::new(sym, prob))
}

fn expected_rewards(mdp: &Mdp, r: Rewards) -> Result<Vec<f64>, ModelError> {
    let rows = mdp.n_rows();
    let n = mdp.n_states();
    match r {
        Rewards::PerRow(v) => {
            if v.len() != rows {
                return Err(ModelError::Length {
                    field: "rewards",
                    expected: rows,
                    found: v.len(),
                });
            }
            Ok(v)
        }
        Rewards::PerState(v) => {
            if v.len() != n {
                return Err(ModelError::Length {
                    field: "state_rewards",
                    expected: n,
                    found: v.len(),
                });
            }
            Ok(mdp.expand_state_values(&v))
        }
        Rewards::PerTransition(entries) => {
            let mut out = vec![0.0; rows];
            for (s, a, next, reward) in entries {
                if s >= n || a >= mdp.n_actions(s) {
                    return Err(ModelError::NoSuchAction {
                        state: s,
                        action: a,
                    });
                }
                let row = mdp.row(s, a);
                if next >= n {
                    return Err(ModelError::NextStateOutOfRange {
                        row,
                        state: s,
                        action: a,
                        next: next as u64,
                        n_states: n,
                    });
                }
                if !reward.is_finite() {
                    return Err(ModelError::BadReward {
                        row,
                        state: s,
                        action: a,
                        value: reward,
                    });
                }
                let (ns, ps) = mdp.successors(row);
                if let Ok(k) = ns.binary_search(&(next as u32)) {
                    out[row] += ps[k] * reward;
                }
            }
            Ok(out)
        }
        Rewards::PerTransitionDense(d) => {
            if d.len() != rows * n {
                return Err(ModelError::Length {
                    field: "transition rewards (dense rows × states)",
                    expected: rows * n,
                    found: d.len(),
                });
            }
            let mut out = vec![0.0; rows];
            for (row, o) in out.iter_mut().enumerate() {
                let (ns, ps) = mdp.successors(row);
                for (&c, &p) in ns.iter().zip(ps) {
                    let reward = d[row * n + c as usize];
                    if !reward.is_finite() {
                        let s = mdp.state_of_row(row);
                        return Err(ModelError::BadReward {
                            row,
                            state: s,
                            action: row - mdp.offsets()[s],
                            value: reward,
                        });
                    }
                    *o += p * reward;
                }
            }
            Ok(out)
        }
    }
}

pub(crate) fn check_rewards(mdp: &Mdp, rewards: &[f64]) -> Result<(), ModelError> {
    if rewards.len() != mdp.n_rows() {
        return Err(ModelError::Length {
            field: "rewards",
            expected: mdp.n_rows(),
            found: rewards.len(),
        });
    }
    if let Some(row) = rewards.iter().position(|r| !r.is_finite()) {
        let s = mdp.state_of_row(row);
        return Err(ModelError::BadReward {
            row,
            state: s,
            action: row - mdp.offsets()[s],
            value: rewards[row],
        });
    }
    Ok(())
}

pub(crate) fn check_discount(g: f64, horizon: Option<usize>) -> Result<(), ModelError> {
    if let Some(h) = horizon {
        if h == 0 {
            return Err(ModelError::BadHorizon { value: h });
        }
        if !(g.is_finite() && (0.0..=1.0).contains(&g)) {
            return Err(ModelError::BadDiscount { value: g });
        }
    } else if !(g.is_finite() && (0.0..1.0).contains(&g)) {
        return Err(ModelError::BadDiscount { value: g });
    }
    Ok(())
}

pub(crate) fn check_initial(init: &[f64], n: usize) -> Result<(), ModelError> {
    if init.len() != n {
        return Err(ModelError::Length {
            field: "initial",
            expected: n,
            found: init.len(),
        });
    }
    if let Some(s) = init.iter().position(|p| !p.is_finite() || *p < 0.0) {
        return Err(ModelError::BadInitial {
            reason: format!(
                "entry for state {s} is {}, not a finite non-negative number",
                init[s]
            ),
        });
    }
    let sum: f64 = init.iter().sum();
    if (sum - 1.0).abs() > ROW_SUM_TOLERANCE {
        return Err(ModelError::BadInitial {
            reason: format!("sums to {sum}, not 1"),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Row counts beyond the u32 index range are a typed error, not a wrapped offset.
    #[test]
    fn huge_action_counts_are_rejected() {
        let err = MdpBuilder::new(2, vec![usize::MAX, 3])
            .discount(0.9)
            .build()
            .unwrap_err();
        assert!(matches!(err, ModelError::TooLarge { .. }), "{err}");
    }

    /// The first offending entry is named: a row summing to 0.9 at state 1, action 0.
    #[test]
    fn row_sum_error_names_state_and_action() {
        let err = Mdp::builder(2, 1)
            .transition(0, 0, 0, 1.0)
            .transition(1, 0, 0, 0.9)
            .rewards(Rewards::PerRow(vec![0.0, 0.0]))
            .discount(0.9)
            .build()
            .unwrap_err();
        assert_eq!(
            err,
            ModelError::RowSum {
                row: 1,
                state: 1,
                action: 0,
                sum: 0.9,
                tolerance: ROW_SUM_TOLERANCE
            }
        );
    }

    /// NaN, negative and out-of-range entries are named; duplicates are summed.
    #[test]
    fn bad_entries_are_named_and_duplicates_summed() {
        let base = || {
            Mdp::builder(2, 1)
                .rewards(Rewards::PerRow(vec![0.0, 0.0]))
                .discount(0.5)
        };
        let nan = base()
            .transition(0, 0, 1, f64::NAN)
            .transition(1, 0, 1, 1.0)
            .build();
        assert!(matches!(
            nan,
            Err(ModelError::BadProbability { row: 0, .. })
        ));
        let neg = base()
            .transition(0, 0, 1, -0.5)
            .transition(0, 0, 0, 1.5)
            .transition(1, 0, 1, 1.0)
            .build();
        assert!(matches!(
            neg,
            Err(ModelError::BadProbability { row: 0, .. })
        ));
        let oor = base()
            .transition(0, 0, 7, 1.0)
            .transition(1, 0, 1, 1.0)
            .build();
        assert!(matches!(
            oor,
            Err(ModelError::NextStateOutOfRange { next: 7, .. })
        ));
        let dup = base()
            .transition(0, 0, 1, 0.5)
            .transition(0, 0, 1, 0.5)
            .transition(1, 0, 1, 1.0)
            .build()
            .unwrap();
        assert_eq!(dup.successors(0), (&[1u32][..], &[1.0][..]));
        let missing = base().transition(0, 0, 1, 1.0).build();
        assert!(matches!(
            missing,
            Err(ModelError::MissingRow { row: 1, .. })
        ));
        let gamma = base()
            .discount(1.0)
            .transition(0, 0, 1, 1.0)
            .transition(1, 0, 1, 1.0)
            .build();
        assert!(matches!(gamma, Err(ModelError::BadDiscount { .. })));
    }
}
