//! The Bellman optimality operator `T` as an allocation-free, index-based sweep over the CSR
//! arrays, parallel over blocks of states with rayon for large models. Each state's result is
//! computed by the same sequence of operations whatever the thread count, and the only
//! reductions are min/max (exact), so results are identical for any number of threads.

use rayon::prelude::*;

use crate::mdp::Mdp;
use crate::numeric::dot_gather;

/// States per parallel task; below `PARALLEL_MIN_STATES` the sweep runs on one thread.
const BLOCK: usize = 4096;
/// Smallest model swept in parallel (smaller sweeps are dominated by scheduling overhead).
pub const PARALLEL_MIN_STATES: usize = 32_768;

/// Summary of `Δ = T v − v` after one sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepStats {
    /// `min_s Δ(s)`.
    pub min_delta: f64,
    /// `max_s Δ(s)`.
    pub max_delta: f64,
}

impl SweepStats {
    const EMPTY: SweepStats = SweepStats {
        min_delta: f64::INFINITY,
        max_delta: f64::NEG_INFINITY,
    };
    fn merge(self, o: SweepStats) -> SweepStats {
        SweepStats {
            min_delta: self.min_delta.min(o.min_delta),
            max_delta: self.max_delta.max(o.max_delta),
        }
    }
    /// `‖T v − v‖∞`.
    pub fn sup_norm(&self) -> f64 {
        self.max_delta.abs().max(self.min_delta.abs())
    }
    /// `sp(T v − v)`.
    pub fn span(&self) -> f64 {
        self.max_delta - self.min_delta
    }
    /// True when the statistics are finite (a NaN or infinity anywhere makes them non-finite).
    pub fn is_finite(&self) -> bool {
        self.min_delta.is_finite() && self.max_delta.is_finite()
    }
}

/// The CSR arrays, rewards and discount of a model, hoisted out of the hot loops (the sweep
/// reads them through plain slices; with a uniform action count the rows of state `s` are
/// `s·A .. (s+1)·A`, so the offsets array is not read at all).
#[derive(Clone, Copy)]
struct Kernel<'a> {
    row_ptr: &'a [u32],
    next: &'a [u32],
    prob: &'a [f64],
    reward: &'a [f64],
    offsets: &'a [usize],
    uniform: Option<usize>,
    discount: f64,
}

impl<'a> Kernel<'a> {
    fn new(mdp: &'a Mdp) -> Self {
        let (row_ptr, next, prob) = mdp.csr();
        Kernel {
            row_ptr,
            next,
            prob,
            reward: mdp.rewards(),
            offsets: mdp.offsets(),
            uniform: mdp.uniform_actions(),
            discount: mdp.discount(),
        }
    }

    #[inline(always)]
    fn rows(&self, s: usize) -> (usize, usize) {
        match self.uniform {
            Some(a) => (s * a, (s + 1) * a),
            None => (self.offsets[s], self.offsets[s + 1]),
        }
    }

    #[inline(always)]
    fn backup(&self, row: usize, v: &[f64]) -> f64 {
        let (a, b) = (self.row_ptr[row] as usize, self.row_ptr[row + 1] as usize);
        self.reward[row] + self.discount * dot_gather(&self.next[a..b], &self.prob[a..b], v)
    }

    /// `(max_a Q(s,a), lowest maximising a)`; a NaN backup poisons the value.
    #[inline(always)]
    fn best(&self, s: usize, v: &[f64]) -> (f64, u32) {
        let (lo, hi) = self.rows(s);
        let mut best = f64::NEG_INFINITY;
        let mut arg = 0u32;
        let mut nan = false;
        for row in lo..hi {
            let q = self.backup(row, v);
            nan |= q.is_nan();
            // Branch-free select (the best action is unpredictable); strict `>` keeps the
            // lowest maximising action.
            let better = q > best;
            best = if better { q } else { best };
            arg = if better { (row - lo) as u32 } else { arg };
        }
        if nan {
            (f64::NAN, arg)
        } else {
            (best, arg)
        }
    }
}

/// Best action value `max_a [r(s,a) + γ P(·|s,a)·v]` of state `s`, with the lowest maximising
/// action. A NaN backup poisons the value (so it is reported, never hidden by `max`).
#[inline]
pub fn best_backup(mdp: &Mdp, s: usize, v: &[f64]) -> (f64, u32) {
    Kernel::new(mdp).best(s, v)
}

/// One Jacobi sweep: `out = T v`, `policy[s]` = lowest greedy action w.r.t. `v`.
/// Returns the statistics of `Δ = T v − v`.
pub fn sweep(mdp: &Mdp, v: &[f64], out: &mut [f64], policy: &mut [u32]) -> SweepStats {
    let n = mdp.n_states();
    assert!(v.len() == n && out.len() == n && policy.len() == n);
    let k = Kernel::new(mdp);
    let block = |start: usize, out: &mut [f64], pol: &mut [u32]| {
        let mut st = SweepStats::EMPTY;
        for (j, (o, p)) in out.iter_mut().zip(pol.iter_mut()).enumerate() {
            let s = start + j;
            let (q, a) = k.best(s, v);
            let d = q - v[s];
            st.min_delta = st.min_delta.min(d);
            st.max_delta = st.max_delta.max(d);
            if d.is_nan() {
                st.min_delta = f64::NAN;
            }
            *o = q;
            *p = a;
        }
        st
    };
    if n < PARALLEL_MIN_STATES {
        return block(0, out, policy);
    }
    out.par_chunks_mut(BLOCK)
        .zip(policy.par_chunks_mut(BLOCK))
        .enumerate()
        .map(|(c, (o, p))| block(c * BLOCK, o, p))
        .reduce(|| SweepStats::EMPTY, SweepStats::merge)
}

/// One Gauss–Seidel sweep in state order, in place: `v(s) ← max_a [r + γ P v]` using the
/// values already updated in this sweep. Returns `‖v_new − v_old‖∞`. Serial by nature.
pub fn gauss_seidel_sweep(mdp: &Mdp, v: &mut [f64], policy: &mut [u32]) -> f64 {
    let k = Kernel::new(mdp);
    let mut change = 0.0f64;
    for s in 0..mdp.n_states() {
        let (q, a) = k.best(s, v);
        let d = (q - v[s]).abs();
        change = if d.is_nan() { f64::NAN } else { change.max(d) };
        v[s] = q;
        policy[s] = a;
    }
    change
}

/// `Q(s,a) = r(s,a) + γ P(·|s,a)·v` for every row.
pub fn q_values(mdp: &Mdp, v: &[f64]) -> Vec<f64> {
    let rows = mdp.n_rows();
    let mut q = vec![0.0; rows];
    let k = Kernel::new(mdp);
    let f = |start: usize, chunk: &mut [f64]| {
        for (j, x) in chunk.iter_mut().enumerate() {
            *x = k.backup(start + j, v);
        }
    };
    if rows < PARALLEL_MIN_STATES {
        f(0, &mut q);
    } else {
        q.par_chunks_mut(BLOCK)
            .enumerate()
            .for_each(|(c, ch)| f(c * BLOCK, ch));
    }
    q
}

/// The greedy policy w.r.t. `v` (ties → lowest action) together with `T v`.
pub fn greedy(mdp: &Mdp, v: &[f64]) -> (Vec<u32>, Vec<f64>, SweepStats) {
    let n = mdp.n_states();
    let mut out = vec![0.0; n];
    let mut pol = vec![0u32; n];
    let st = sweep(mdp, v, &mut out, &mut pol);
    (pol, out, st)
}

pub use crate::numeric::sup_norm;

/// One sweep of `T_π` for a deterministic policy: `out(s) = r(s,π(s)) + γ P(·|s,π(s))·v`.
pub fn policy_sweep(mdp: &Mdp, policy: &[u32], v: &[f64], out: &mut [f64]) {
    let k = Kernel::new(mdp);
    let block = |start: usize, out: &mut [f64]| {
        for (j, o) in out.iter_mut().enumerate() {
            let s = start + j;
            *o = k.backup(k.rows(s).0 + policy[s] as usize, v);
        }
    };
    if out.len() < PARALLEL_MIN_STATES {
        block(0, out);
    } else {
        out.par_chunks_mut(BLOCK)
            .enumerate()
            .for_each(|(c, o)| block(c * BLOCK, o));
    }
}
