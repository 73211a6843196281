//! The soft backward and forward sweeps of [`soft_passes`](super::soft_passes) with one SIMD
//! lane per state: [`LANES`] consecutive states are processed together, so the successor
//! gathers, the log-sum-exp and the policy multiply run as short fixed-width loops the compiler
//! turns into vector instructions, instead of one short variable-length row at a time.
//!
//! The layout ([`LaneLayout`]) stores, for every block of [`LANES`] states, each action's
//! successors as `width` slots per lane (ELLPACK, lane-interleaved), padded with probability
//! `0` at the row's own first successor; likewise the transposed matrix's incoming entries per
//! state. It applies when every state has the same number of actions and padding at most
//! doubles the stored entries (otherwise the row-wise kernels run).
//!
//! **Same results, bit for bit.** Every sum is taken in the same order as the row-wise kernel
//! (slots in the CSR order), and a padded slot adds `0·v = ±0`, which leaves a finite sum
//! unchanged (`v` finite: the passes stop at the first non-finite value, and a pad reads a
//! successor of its own row). The exponentials are the same function per entry. So the lane
//! sweeps return exactly what the row-wise ones return (tested on random models).
//!
//! **Run-time dispatch.** On x86-64 CPUs with AVX2 the same code is compiled a second time with
//! AVX2 enabled (4 `f64` lanes instead of SSE2's 2) and chosen at run time with
//! `is_x86_feature_detected!`. No floating-point contraction is enabled (no FMA), so both
//! versions compute the same IEEE operations in the same order: identical results.

use crate::mdp::Mdp;

/// States per SIMD block.
pub(crate) const LANES: usize = 4;
/// Lane blocks per batch of exponentials (a 4-action batch is `4 · 4 · 16 = 256` entries).
const BATCH: usize = 16;

/// The lane-interleaved transition arrays (module docs).
pub(crate) struct LaneLayout {
    n_states: usize,
    n_rows: usize,
    /// Actions per state (the same for all).
    actions: usize,
    /// Successor slots per row.
    out_width: usize,
    /// `out_col[((b·A + a)·out_width + k)·LANES + l]`: slot `k` of row `(4b + l, a)`.
    out_col: Vec<u32>,
    out_prob: Vec<f64>,
    /// Incoming slots per state.
    in_width: usize,
    /// `in_row[(b·in_width + k)·LANES + l]`: incoming slot `k` of state `4b + l` (a row index).
    in_row: Vec<u32>,
    in_prob: Vec<f64>,
}

impl LaneLayout {
    /// The layout of `mdp` with the transposed matrix `(tr_ptr, tr_row, tr_prob)`, or `None`
    /// when the action counts differ between states, a row or a state has no entry, or the
    /// padding would more than double the stored entries.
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
        if (0..mdp.n_rows()).any(|r| row_len(r) == 0) || (0..n).any(|s| in_len(s) == 0) {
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
        let mut out_col = vec![0u32; blocks * actions * out_width * LANES];
        let mut out_prob = vec![0.0; out_col.len()];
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
                        out_col[i] = c;
                        out_prob[i] = p;
                    }
                }
                let (lo, hi) = (tr_ptr[s], tr_ptr[s + 1]);
                for k in 0..in_width {
                    let i = (b * in_width + k) * LANES + l;
                    let (r, p) = if lo + k < hi {
                        (tr_row[lo + k], tr_prob[lo + k])
                    } else {
                        (tr_row[lo], 0.0)
                    };
                    in_row[i] = r;
                    in_prob[i] = p;
                }
            }
        }
        // The kernels' unchecked gathers rely on these bounds (they hold for any valid model;
        // checked here so that soundness does not depend on it).
        assert!(out_col.iter().all(|&c| (c as usize) < n));
        assert!(in_row.iter().all(|&r| (r as usize) < mdp.n_rows()));
        Some(LaneLayout {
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

    /// The soft backup of the whole lane blocks of states `s0 .. s0 + 4·⌊vs.len()/4⌋`
    /// (`s0` a multiple of [`LANES`]; `pol` holds their rows): writes `π(a|s)` into `pol` and
    /// `log Σ_a exp Q(s,a)` into `vs` exactly as the row-wise `soft_block` does, returning
    /// whether those values are finite and how many states were done. The remaining
    /// `vs.len() mod 4` states are the caller's.
    pub(crate) fn soft_blocks(
        &self,
        s0: usize,
        rewards: &[f64],
        gamma: f64,
        v_next: &[f64],
        vs: &mut [f64],
        pol: &mut [f64],
    ) -> (bool, usize) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: `soft_blocks_avx2` only differs from the portable version by being
            // compiled with AVX2 enabled; calling it is sound when the CPU supports AVX2,
            // which was just checked at run time.
            return unsafe { self.soft_blocks_avx2(s0, rewards, gamma, v_next, vs, pol) };
        }
        self.soft_blocks_portable(s0, rewards, gamma, v_next, vs, pol)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn soft_blocks_avx2(
        &self,
        s0: usize,
        rewards: &[f64],
        gamma: f64,
        v_next: &[f64],
        vs: &mut [f64],
        pol: &mut [f64],
    ) -> (bool, usize) {
        self.soft_blocks_portable(s0, rewards, gamma, v_next, vs, pol)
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
        // Stays 0 while every value is finite (`x − x`, as for the Q-values below).
        let mut chk = [0.0; LANES];
        let mut first = 0;
        while first < blocks {
            let count = BATCH.min(blocks - first);
            for j in 0..count {
                let b = b0 + first + j;
                let rw = &rewards[b * LANES * na..(b + 1) * LANES * na];
                let mut m = [f64::NEG_INFINITY; LANES];
                // `x − x` is 0 for finite x and NaN otherwise: `qchk` flags any non-finite Q.
                let mut qchk = [0.0; LANES];
                for a in 0..na {
                    let base = (b * na + a) * kw * LANES;
                    let cols = &self.out_col[base..base + kw * LANES];
                    let probs = &self.out_prob[base..base + kw * LANES];
                    let mut acc = [0.0; LANES];
                    for (c, p) in cols.chunks_exact(LANES).zip(probs.chunks_exact(LANES)) {
                        for l in 0..LANES {
                            // SAFETY: every `out_col` entry is a column index of the model's
                            // transition matrix, so `< n_states` (checked in `new`), and
                            // `v_next.len() >= n_states` was asserted above.
                            acc[l] += p[l] * unsafe { *v_next.get_unchecked(c[l] as usize) };
                        }
                    }
                    let q = &mut e[(j * na + a) * LANES..(j * na + a + 1) * LANES];
                    for l in 0..LANES {
                        let x = rw[l * na + a] + gamma * acc[l];
                        q[l] = x;
                        qchk[l] += x - x;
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
            super::soft_passes::exp_nonpositive(&mut e[..count * na * LANES]);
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
                    v[l] = mx[j][l] + super::soft_passes::ln_at_least_one(sum[l]);
                    chk[l] += v[l] - v[l];
                }
                vs[local..local + LANES].copy_from_slice(&v);
                let p = &mut pol[local * na..(local + LANES) * na];
                for a in 0..na {
                    let x = &e[(j * na + a) * LANES..(j * na + a + 1) * LANES];
                    for l in 0..LANES {
                        p[l * na + a] = x[l] * inv[l];
                    }
                }
            }
            first += count;
        }
        (chk.iter().all(|&c| c == 0.0), blocks * LANES)
    }

    /// The fused forward step of the whole lane blocks of states `s0 .. s0 + 4·⌊(s1 − s0)/4⌋`
    /// (`s0` a multiple of [`LANES`]): `d(s') = Σ P(s'|s,a) w_prev(s,a)` over the incoming
    /// slots, then `ws[row] = d·π(row)` and `os[row] += weight · ws[row]` for the rows of `s'`
    /// (`ws`, `os` start at the first row of `s0`), exactly as the row-wise step. Returns the
    /// first state whose `d` is not finite, and the number of states done.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn forward_blocks(
        &self,
        s0: usize,
        s1: usize,
        w_prev: &[f64],
        pol_t: &[f64],
        weight: f64,
        ws: &mut [f64],
        os: &mut [f64],
    ) -> (Option<usize>, usize) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: as in `soft_blocks`: the AVX2 build of the same code, called only after
            // the run-time check that the CPU supports AVX2.
            return unsafe { self.forward_blocks_avx2(s0, s1, w_prev, pol_t, weight, ws, os) };
        }
        self.forward_blocks_portable(s0, s1, w_prev, pol_t, weight, ws, os)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[allow(clippy::too_many_arguments)]
    fn forward_blocks_avx2(
        &self,
        s0: usize,
        s1: usize,
        w_prev: &[f64],
        pol_t: &[f64],
        weight: f64,
        ws: &mut [f64],
        os: &mut [f64],
    ) -> (Option<usize>, usize) {
        self.forward_blocks_portable(s0, s1, w_prev, pol_t, weight, ws, os)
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
            for l in 0..LANES {
                for a in 0..na {
                    let i = l * na + a;
                    let x = d[l] * pol[i];
                    w[i] = x;
                    o[i] += weight * x;
                }
            }
        }
        (bad, blocks * LANES)
    }
}
