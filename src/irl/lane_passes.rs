//! The soft backward and forward sweeps of [`soft_passes`](super::soft_passes) with one SIMD
//! lane per state: [`LANES`] consecutive states are processed together, so the successor
//! gathers, the log-sum-exp and the policy multiply run as short fixed-width loops the compiler
//! turns into vector instructions, instead of one short variable-length row at a time.
//!
//! The layout ([`LaneLayout`]) stores, for every block of [`LANES`] states, each action's
//! successors as `width` slots per lane (ELLPACK, lane-interleaved), padded with probability
//! `0` at the row's own first successor; likewise the transposed matrix's incoming entries per
//! state. It applies when every state has the same number of actions and padding at most
//! doubles the stored entries (otherwise the row-wise kernels run — e.g. when one state has
//! far more predecessors than the others, as an absorbing state reached from everywhere). When
//! all rows of a state share one successor list (gridworlds: an action changes only the
//! probabilities), the successor values are gathered once per state, not once per row.
//!
//! **Lane order.** The per-row arrays the sweeps read and write (rewards, the stored policies,
//! the forward pass's `d_t(s)π_t(a|s)` and occupancy) are kept in lane order
//! ([`LaneLayout::position`]): block `b`'s rows action-major, so each action's values of a
//! block are one contiguous vector and every store is a vector store. `soft_passes` converts
//! at its boundary (rewards in, occupancy out, policies on request).
//!
//! **Same results, bit for bit.** Every sum is taken in the same order as the row-wise kernel
//! (slots in the CSR order), and a padded slot adds `0·v = ±0`, which leaves a finite sum
//! unchanged (`v` finite: the passes stop at the first non-finite value, and a pad reads a
//! successor of its own row). The exponentials are the same function per entry. So the lane
//! sweeps return exactly what the row-wise ones return (tested on random models).
//!
//! **Run-time dispatch.** On x86-64 the same code is compiled three times — with AVX-512F
//! (8 `f64` lanes per register), with AVX2 (4) and for the baseline (SSE2, 2) — and the widest
//! the CPU supports is chosen at run time with `is_x86_feature_detected!`. No floating-point
//! contraction is enabled (no FMA), so every version computes the same IEEE operations in the
//! same order: identical results (unit test in `soft_passes`). The only `unsafe` are these
//! calls (sound after the feature check) and the unchecked gathers (indices validated when the
//! layout is built, slice lengths asserted on entry); each carries its argument.

// The lane loops index several arrays by the lane number `l`: the fixed-width form that the
// compiler vectorises, clearer than zipped iterators over four arrays.
#![allow(clippy::needless_range_loop)]

use crate::mdp::Mdp;

/// `0` for a finite `x`, NaN for an infinite or NaN one: summing these flags non-finite values
/// with vector arithmetic instead of a branch per value.
#[inline(always)]
#[allow(clippy::eq_op)]
fn finite_flag(x: f64) -> f64 {
    x - x
}

/// States per SIMD block.
pub(crate) const LANES: usize = 8;
/// Lane blocks per batch of exponentials (a 4-action batch is `4 · 8 · 16 = 512` entries).
const BATCH: usize = 16;

/// Defines the method `$name`, which runs `$portable` compiled for the widest instruction set
/// among AVX-512F, AVX2 and the baseline that the CPU supports (checked at run time). The
/// wrappers are the same function body (`$portable` is `#[inline(always)]`) under a
/// `#[target_feature]` attribute, so each is vectorised for its width.
macro_rules! dispatched {
    ($(#[$doc:meta])* fn $name:ident => $portable:ident($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty) => {
        $(#[$doc])*
        #[allow(clippy::too_many_arguments)]
        pub(crate) fn $name(&self, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                #[allow(clippy::too_many_arguments)]
                fn avx512(this: &LaneLayout, $($arg: $ty),*) -> $ret {
                    this.$portable($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                #[allow(clippy::too_many_arguments)]
                fn avx2(this: &LaneLayout, $($arg: $ty),*) -> $ret {
                    this.$portable($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: `avx512` only adds the AVX-512F target feature to safe code;
                    // calling it is sound on a CPU with AVX-512F, just checked at run time.
                    return unsafe { avx512(self, $($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: likewise, AVX2 was just detected.
                    return unsafe { avx2(self, $($arg),*) };
                }
            }
            self.$portable($($arg),*)
        }
    };
}

/// The lane-interleaved transition arrays (module docs).
pub(crate) struct LaneLayout {
    /// Whole lane blocks; the states `blocks·LANES ..` (fewer than `LANES`) are left to the
    /// row-wise kernels.
    blocks: usize,
    n_states: usize,
    n_rows: usize,
    /// Actions per state (the same for all).
    actions: usize,
    /// Successor slots per row.
    out_width: usize,
    /// Whether all rows of each state have the same successor list (as in gridworlds, where
    /// an action only changes the probabilities): then `out_col` holds one list per state and
    /// the successor values are gathered once per state instead of once per row.
    shared: bool,
    /// `out_col[((b·A + a)·out_width + k)·LANES + l]`: slot `k` of row `(LANES·b + l, a)`; when
    /// `shared`, `out_col[(b·out_width + k)·LANES + l]`, the same for every action.
    out_col: Vec<u32>,
    /// `out_prob[((b·A + a)·out_width + k)·LANES + l]`: the probability of that slot.
    out_prob: Vec<f64>,
    /// Incoming slots per state.
    in_width: usize,
    /// `in_row[(b·in_width + k)·LANES + l]`: incoming slot `k` of state `LANES·b + l`, as the lane
    /// position ([`position`](Self::position)) of its row.
    in_row: Vec<u32>,
    in_prob: Vec<f64>,
}

/// Where row `s·A + a` sits in lane order: the rows of lane block `b` are stored action-major,
/// `(b·A + a)·LANES + l` for state `b·LANES + l`, so that each action's values of a block are
/// one contiguous vector; the rows of the states after the last whole block keep their index.
fn lane_position(blocks: usize, actions: usize, row: usize) -> usize {
    if row >= blocks * LANES * actions {
        return row;
    }
    let (s, a) = (row / actions, row % actions);
    (s / LANES * actions + a) * LANES + s % LANES
}

impl LaneLayout {
    /// The lane-order position of `row` (a permutation of the rows; [`lane_position`]). The
    /// rows of the first `k·LANES` states occupy the first `k·LANES·A` positions, so per-block
    /// slices are the same ranges in both orders.
    pub(crate) fn position(&self, row: usize) -> usize {
        lane_position(self.blocks, self.actions, row)
    }

    /// `x` (one entry per row) in lane order.
    pub(crate) fn to_lane_order(&self, x: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; x.len()];
        for (r, &v) in x.iter().enumerate() {
            out[self.position(r)] = v;
        }
        out
    }

    /// `x` (one entry per row, in lane order) back in row order.
    pub(crate) fn to_row_order(&self, x: &[f64]) -> Vec<f64> {
        (0..x.len()).map(|r| x[self.position(r)]).collect()
    }

    /// The layout of `mdp` with the transposed matrix `(tr_ptr, tr_row, tr_prob)`, or `None`
    /// when the action counts differ between states, a row has no entry, or the padding would
    /// more than double the stored entries. A state without predecessors gets only padded
    /// incoming slots (probability 0 at row 0).
    pub(crate) fn new(
        mdp: &Mdp,
        tr_ptr: &[usize],
        tr_row: &[u32],
        tr_prob: &[f64],
    ) -> Option<Self> {
        let n = mdp.n_states();
        let (rp, ci, pv) = mdp.csr();
        let off = mdp.offsets();
        let actions = mdp.n_actions(0);
        if n < LANES || (0..n).any(|s| off[s + 1] - off[s] != actions) {
            return None;
        }
        let row_len = |r: usize| (rp[r + 1] - rp[r]) as usize;
        let in_len = |s: usize| tr_ptr[s + 1] - tr_ptr[s];
        if (0..mdp.n_rows()).any(|r| row_len(r) == 0) {
            return None;
        }
        let out_width = (0..mdp.n_rows()).map(row_len).max()?;
        let in_width = (0..n).map(in_len).max()?;
        let blocks = n / LANES;
        let nnz = ci.len();
        let padded = blocks * LANES * (actions * out_width + in_width);
        if padded > 4 * nnz {
            return None;
        }
        let shared = (0..blocks * LANES).all(|s| {
            let cols = |a: usize| &ci[rp[off[s] + a] as usize..rp[off[s] + a + 1] as usize];
            (1..actions).all(|a| cols(a) == cols(0))
        });
        // One successor list per state when shared, else one per row.
        let col_lists = if shared { 1 } else { actions };
        let mut out_col = vec![0u32; blocks * col_lists * out_width * LANES];
        let mut out_prob = vec![0.0; blocks * actions * out_width * LANES];
        let mut in_row = vec![0u32; blocks * in_width * LANES];
        let mut in_prob = vec![0.0; in_row.len()];
        for b in 0..blocks {
            for l in 0..LANES {
                let s = b * LANES + l;
                for a in 0..actions {
                    let r = off[s] + a;
                    let (lo, hi) = (rp[r] as usize, rp[r + 1] as usize);
                    for k in 0..out_width {
                        let i = ((b * actions + a) * out_width + k) * LANES + l;
                        // A pad reads the row's first successor with weight 0.
                        let (c, p) = if lo + k < hi {
                            (ci[lo + k], pv[lo + k])
                        } else {
                            (ci[lo], 0.0)
                        };
                        out_prob[i] = p;
                        if !shared {
                            out_col[i] = c;
                        } else if a == 0 {
                            out_col[(b * out_width + k) * LANES + l] = c;
                        }
                    }
                }
                let (lo, hi) = (tr_ptr[s], tr_ptr[s + 1]);
                for k in 0..in_width {
                    let i = (b * in_width + k) * LANES + l;
                    let (r, p) = if lo + k < hi {
                        (tr_row[lo + k], tr_prob[lo + k])
                    } else if lo < hi {
                        (tr_row[lo], 0.0)
                    } else {
                        (0, 0.0)
                    };
                    in_row[i] = lane_position(blocks, actions, r as usize) as u32;
                    in_prob[i] = p;
                }
            }
        }
        // The kernels' unchecked gathers rely on these bounds (they hold for any valid model;
        // checked here so that soundness does not depend on it).
        assert!(out_col.iter().all(|&c| (c as usize) < n));
        assert!(in_row.iter().all(|&r| (r as usize) < mdp.n_rows()));
        Some(LaneLayout {
            blocks,
            shared,
            n_states: n,
            n_rows: mdp.n_rows(),
            actions,
            out_width,
            out_col,
            out_prob,
            in_width,
            in_row,
            in_prob,
        })
    }

    dispatched! {
        /// The soft backup of the whole lane blocks of states `s0 .. s0 + L·⌊vs.len()/L⌋`
        /// (`L` = [`LANES`], `s0` a multiple of it): with `rewards` in lane order, writes
        /// `π(a|s)` into `pol` (their rows, in lane order) and `log Σ_a exp Q(s,a)` into `vs`
        /// exactly as the row-wise `soft_block` does, returning whether those values are finite
        /// and how many states were done. The remaining `vs.len() mod L` states are the caller's.
        fn soft_blocks => soft_blocks_portable(
            s0: usize,
            rewards: &[f64],
            gamma: f64,
            v_next: &[f64],
            vs: &mut [f64],
            pol: &mut [f64],
        ) -> (bool, usize)
    }

    #[inline(always)]
    pub(crate) fn soft_blocks_portable(
        &self,
        s0: usize,
        rewards: &[f64],
        gamma: f64,
        v_next: &[f64],
        vs: &mut [f64],
        pol: &mut [f64],
    ) -> (bool, usize) {
        assert_eq!(s0 % LANES, 0);
        // The unchecked gathers below rely on this.
        assert!(v_next.len() >= self.n_states);
        let na = self.actions;
        let kw = self.out_width;
        let blocks = vs.len() / LANES;
        let b0 = s0 / LANES;
        // Per batch: the Q-values (then the exponentials) as [block][action][lane], the maxima.
        let mut e = vec![0.0; BATCH * na * LANES];
        let mut mx = [[0.0; LANES]; BATCH];
        // The successor values of a block's states when the lists are shared.
        let mut g = vec![0.0; kw * LANES];
        // Stays 0 while every value is finite (`x − x`, as for the Q-values below).
        let mut chk = [0.0; LANES];
        let mut first = 0;
        while first < blocks {
            let count = BATCH.min(blocks - first);
            for j in 0..count {
                let b = b0 + first + j;
                let mut m = [f64::NEG_INFINITY; LANES];
                // `x − x` is 0 for finite x and NaN otherwise: `qchk` flags any non-finite Q.
                let mut qchk = [0.0; LANES];
                if self.shared {
                    let cols = &self.out_col[b * kw * LANES..(b + 1) * kw * LANES];
                    for (gk, c) in g.chunks_exact_mut(LANES).zip(cols.chunks_exact(LANES)) {
                        for l in 0..LANES {
                            // SAFETY: as below.
                            gk[l] = unsafe { *v_next.get_unchecked(c[l] as usize) };
                        }
                    }
                }
                for a in 0..na {
                    let base = (b * na + a) * kw * LANES;
                    let probs = &self.out_prob[base..base + kw * LANES];
                    let mut acc = [0.0; LANES];
                    if self.shared {
                        // The same products in the same order as the row-wise sum.
                        for (gk, p) in g.chunks_exact(LANES).zip(probs.chunks_exact(LANES)) {
                            for l in 0..LANES {
                                acc[l] += p[l] * gk[l];
                            }
                        }
                    } else {
                        let cols = &self.out_col[base..base + kw * LANES];
                        for (c, p) in cols.chunks_exact(LANES).zip(probs.chunks_exact(LANES)) {
                            for l in 0..LANES {
                                // SAFETY: every `out_col` entry is a column index of the
                                // model's transition matrix, so `< n_states` (checked in
                                // `new`), and `v_next.len() >= n_states` was asserted above.
                                acc[l] += p[l] * unsafe { *v_next.get_unchecked(c[l] as usize) };
                            }
                        }
                    }
                    let q = &mut e[(j * na + a) * LANES..(j * na + a + 1) * LANES];
                    let rw = &rewards[(b * na + a) * LANES..(b * na + a + 1) * LANES];
                    for l in 0..LANES {
                        let x = rw[l] + gamma * acc[l];
                        q[l] = x;
                        qchk[l] += finite_flag(x);
                        m[l] = if x > m[l] { x } else { m[l] };
                    }
                }
                for l in 0..LANES {
                    // NaN when a Q-value is not finite (as the row-wise kernel's flag).
                    mx[j][l] = m[l] + qchk[l];
                }
                for a in 0..na {
                    let q = &mut e[(j * na + a) * LANES..(j * na + a + 1) * LANES];
                    for l in 0..LANES {
                        q[l] -= m[l];
                    }
                }
            }
            super::soft_math::exp_nonpositive(&mut e[..count * na * LANES]);
            for j in 0..count {
                let local = (first + j) * LANES;
                let mut sum = [0.0; LANES];
                for a in 0..na {
                    let x = &e[(j * na + a) * LANES..(j * na + a + 1) * LANES];
                    for l in 0..LANES {
                        sum[l] += x[l];
                    }
                }
                let mut inv = [0.0; LANES];
                let mut v = [0.0; LANES];
                for l in 0..LANES {
                    inv[l] = 1.0 / sum[l];
                    v[l] = mx[j][l] + super::soft_math::ln_at_least_one(sum[l]);
                    chk[l] += finite_flag(v[l]);
                }
                vs[local..local + LANES].copy_from_slice(&v);
                let p = &mut pol[local * na..(local + LANES) * na];
                for a in 0..na {
                    let x = &e[(j * na + a) * LANES..(j * na + a + 1) * LANES];
                    let pa = &mut p[a * LANES..(a + 1) * LANES];
                    for l in 0..LANES {
                        pa[l] = x[l] * inv[l];
                    }
                }
            }
            first += count;
        }
        (chk.iter().all(|&c| c == 0.0), blocks * LANES)
    }

    dispatched! {
        /// The fused forward step of the whole lane blocks of states `s0 .. s0 + L·⌊(s1 − s0)/L⌋`
        /// (`s0` a multiple of `L` = [`LANES`]), all per-row arrays in lane order:
        /// `d(s') = Σ P(s'|s,a) w_prev(s,a)` over the incoming slots, then `ws[row] = d·π(row)` and
        /// `os[row] += weight · ws[row]` for the rows of `s'` (`ws`, `os` start at the first row of
        /// `s0`), exactly as the row-wise step. Returns the first state whose `d` is not finite,
        /// and the number of states done.
        fn forward_blocks => forward_blocks_portable(
            s0: usize,
            s1: usize,
            w_prev: &[f64],
            pol_t: &[f64],
            weight: f64,
            ws: &mut [f64],
            os: &mut [f64],
        ) -> (Option<usize>, usize)
    }

    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn forward_blocks_portable(
        &self,
        s0: usize,
        s1: usize,
        w_prev: &[f64],
        pol_t: &[f64],
        weight: f64,
        ws: &mut [f64],
        os: &mut [f64],
    ) -> (Option<usize>, usize) {
        assert_eq!(s0 % LANES, 0);
        // The unchecked gathers below rely on this.
        assert!(w_prev.len() >= self.n_rows);
        let na = self.actions;
        let kw = self.in_width;
        let blocks = (s1 - s0) / LANES;
        let b0 = s0 / LANES;
        let base_row = s0 * na;
        let mut bad = None;
        for j in 0..blocks {
            let b = b0 + j;
            let base = b * kw * LANES;
            let rows = &self.in_row[base..base + kw * LANES];
            let probs = &self.in_prob[base..base + kw * LANES];
            let mut d = [0.0; LANES];
            for (r, p) in rows.chunks_exact(LANES).zip(probs.chunks_exact(LANES)) {
                for l in 0..LANES {
                    // SAFETY: every `in_row` entry is a row index of the model (`< n_rows`,
                    // checked in `new`), and `w_prev.len() >= n_rows` was asserted above.
                    d[l] += p[l] * unsafe { *w_prev.get_unchecked(r[l] as usize) };
                }
            }
            for l in 0..LANES {
                if !d[l].is_finite() && bad.is_none() {
                    bad = Some(b * LANES + l);
                }
            }
            let first = b * LANES * na;
            let pol = &pol_t[first..first + LANES * na];
            let w = &mut ws[first - base_row..first - base_row + LANES * na];
            let o = &mut os[first - base_row..first - base_row + LANES * na];
            for a in 0..na {
                for l in 0..LANES {
                    let i = a * LANES + l;
                    let x = d[l] * pol[i];
                    w[i] = x;
                    o[i] += weight * x;
                }
            }
        }
        (bad, blocks * LANES)
    }
}
