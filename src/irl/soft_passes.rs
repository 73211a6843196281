//! The log-space backward and forward passes shared by MaxEnt IRL ([`maxent`](super::maxent))
//! and maximum-causal-entropy IRL ([`mce`](super::mce)), finite horizon, steps `t = 0..T`.
//!
//! * [`Passes::soft_backward`] — the soft Bellman recursion `V_T = 0`,
//!   `Q_t = r + γ P V_{t+1}`, `V_t(s) = log Σ_a exp Q_t(s,a)`, `π_t = exp(Q_t − V_t)`, with max
//!   subtraction: `V_t = m + log Σ_a exp(Q_t − m)`, `m = max_a Q_t`, so every exponent is `≤ 0`.
//!   The exponentials computed for the log-sum-exp are reused as the policy (one `exp` per row
//!   and step, computed in one branch-free batch per block by [`exp_nonpositive`]; one `ln` per
//!   state and step). Cost O(T · nnz).
//! * [`Passes::forward`] — `d_0 = ρ`, `d_t(s,a) = d_t(s) π_t(a|s)`,
//!   `d_{t+1}(s') = Σ_{(s,a)} d_t(s,a) P(s'|s,a)`, accumulating `Σ_t γ^t d_t(s,a)`. The
//!   propagation is a gather over the transposed transition matrix (built once per [`Passes`],
//!   O(nnz)), fused with the next step's policy multiply into one parallel sweep per step, so it
//!   runs in parallel with results independent of the thread count. Cost O(T · nnz).
//! * [`Passes::log_partition_backward`] — MaxEnt's partition functions in log space:
//!   `log Z_T = 0`, `log Z^t_a(s) = r(s,a) + log Σ_{s'} P(s'|s,a) Z^{t+1}(s')` (a log-sum-exp
//!   over successors of `log P + log Z^{t+1}`), `log Z^t(s) = log Σ_a Z^t_a(s)`.
//! * [`Passes::maxent_forward`] — the visitation of the MaxEnt path distribution, with the
//!   successor weights of the path model or of the dynamics alone
//!   ([`MaxEntForward`](super::maxent::MaxEntForward)).
//!
//! **Kernels.** When every state has the same number of actions (and padding costs at most
//! twice the entries), [`soft_backward`](Passes::soft_backward) and
//! [`forward`](Passes::forward) run the SIMD lane kernels of
//! [`lane_passes`](super::lane_passes) — 8 states per block, AVX-512 or AVX2 chosen at run
//! time — on whole blocks and the row-wise code below on the rest; both give bitwise the same
//! numbers (unit test `lane_kernels_equal_the_row_wise_kernels`). The per-step policies are
//! then stored in the layout's lane order (`policies_in_row_order` converts them), and the
//! log-sum-exp's `ln` is the branch-free [`ln_at_least_one`] in both kernels. Steps of more
//! than 2 048 rows are split over the rayon pool in blocks of 512 states (callers run the
//! whole recursion inside the pool, so a step costs no hand-off to it).
//!
//! Memory: the policies of all `T` steps (`T · rows` f64: 200 MB at 65 536 rows and
//! `T = 384`), since the forward pass needs them in the reverse order of their computation.
//!
//! Any NaN or infinity is an [`Error::NonFinite`] naming the step.

use rayon::prelude::*;

use super::lane_passes::LaneLayout;
use super::soft_math::{exp_nonpositive, ln_at_least_one};
use crate::error::{Error, Result};
use crate::mdp::{dot_gather, Mdp};

/// `(log Z^t per state for t = 0..=T, log Z^t_a per row for t = 0..T)`.
pub(crate) type LogPartitions = (Vec<Vec<f64>>, Vec<Vec<f64>>);

pub(crate) use crate::budget::{bytes_of, check_budget};

/// States per parallel task (a multiple of the lane width, so that tasks split at lane
/// blocks; small enough that a 32 × 32 gridworld's 1024 states make two tasks).
const BLOCK: usize = 512;
const _: () = assert!(BLOCK.is_multiple_of(super::lane_passes::LANES));
/// Smallest number of rows swept in parallel.
const PARALLEL_MIN_ROWS: usize = 2_048;

/// The model's transition arrays and their transpose, prepared once for many passes.
pub(crate) struct Passes<'a> {
    mdp: &'a Mdp,
    /// `tr_ptr[s'] .. tr_ptr[s'+1]` index the entries `(tr_row, tr_prob)` with next state `s'`.
    tr_ptr: Vec<usize>,
    tr_row: Vec<u32>,
    tr_prob: Vec<f64>,
    /// With a lane layout, `tr_row` as lane positions (the forward pass keeps its per-row
    /// arrays in lane order).
    tr_pos: Option<Vec<u32>>,
    /// `prefix[t] = 1 + max{s : s reachable from supp ρ in at most t steps}`, until it stops
    /// growing (later steps use the last entry).
    prefix: Vec<usize>,
    /// The lane-interleaved layout, when the model admits it ([`LaneLayout::new`]).
    lanes: Option<LaneLayout>,
}

/// Splits `rows` (one entry per state-action row) and `states` (one per state) into aligned
/// per-block pieces: block `b` holds states `b·BLOCK ..` and their rows.
fn blocks<'s, T: Send, U: Send>(
    mdp: &Mdp,
    states: &'s mut [T],
    rows: &'s mut [U],
) -> Vec<(usize, &'s mut [T], &'s mut [U])> {
    let n = states.len();
    let off = mdp.offsets();
    let mut out = Vec::with_capacity(n.div_ceil(BLOCK));
    let (mut st, mut rw) = (states, rows);
    let mut s0 = 0;
    while s0 < n {
        let s1 = (s0 + BLOCK).min(n);
        let (a, b) = std::mem::take(&mut st).split_at_mut(s1 - s0);
        let (c, d) = std::mem::take(&mut rw).split_at_mut(off[s1] - off[s0]);
        out.push((s0, a, c));
        st = b;
        rw = d;
        s0 = s1;
    }
    out
}

/// Splits two per-row slices (the rows of the states `0..m`) into aligned per-block pieces:
/// `(s0, s1, a, b)` with the rows of the states `s0..s1`.
#[allow(clippy::type_complexity)]
fn row_blocks<'s>(
    off: &[usize],
    m: usize,
    a: &'s mut [f64],
    b: &'s mut [f64],
) -> Vec<(usize, usize, &'s mut [f64], &'s mut [f64])> {
    let mut out = Vec::with_capacity(m.div_ceil(BLOCK));
    let (mut ra, mut rb) = (a, b);
    let mut s0 = 0;
    while s0 < m {
        let s1 = (s0 + BLOCK).min(m);
        let len = off[s1] - off[s0];
        let (x, y) = std::mem::take(&mut ra).split_at_mut(len);
        let (u, v) = std::mem::take(&mut rb).split_at_mut(len);
        out.push((s0, s1, x, u));
        ra = y;
        rb = v;
        s0 = s1;
    }
    out
}

impl<'a> Passes<'a> {
    /// Prepares the passes for `mdp` (transposes the transition matrix, O(nnz)).
    pub(crate) fn new(mdp: &'a Mdp) -> Self {
        let n = mdp.n_states();
        let (rp, ci, pv) = mdp.csr();
        let mut tr_ptr = vec![0usize; n + 1];
        for &j in ci {
            tr_ptr[j as usize + 1] += 1;
        }
        for s in 0..n {
            tr_ptr[s + 1] += tr_ptr[s];
        }
        let mut fill = tr_ptr.clone();
        let mut tr_row = vec![0u32; ci.len()];
        let mut tr_prob = vec![0.0; ci.len()];
        for row in 0..mdp.n_rows() {
            for k in rp[row] as usize..rp[row + 1] as usize {
                let j = ci[k] as usize;
                tr_row[fill[j]] = row as u32;
                tr_prob[fill[j]] = pv[k];
                fill[j] += 1;
            }
        }
        let lanes = LaneLayout::new(mdp, &tr_ptr, &tr_row, &tr_prob);
        let tr_pos = lanes.as_ref().map(|l| {
            tr_row
                .iter()
                .map(|&r| l.position(r as usize) as u32)
                .collect()
        });
        let mut prefix = reachable_prefixes(mdp);
        if lanes.is_some() {
            // Live prefixes end at whole lane blocks (or at the last state), so that the lane
            // kernels never leave part of a block, stored in lane order, to the row-wise ones.
            let n = mdp.n_states();
            for p in &mut prefix {
                *p = p.next_multiple_of(super::lane_passes::LANES).min(n);
            }
        }
        Passes {
            mdp,
            tr_ptr,
            tr_row,
            tr_prob,
            tr_pos,
            prefix,
            lanes,
        }
    }

    /// The same passes without the lane layout (row-wise kernels only), to test that both
    /// give the same results.
    #[cfg(test)]
    fn row_wise(mdp: &'a Mdp) -> Self {
        Passes {
            lanes: None,
            tr_pos: None,
            ..Passes::new(mdp)
        }
    }

    /// Where the soft backward pass stores row `row` of a step (and where the forward pass
    /// reads it): the lane order of [`LaneLayout::position`] when there is a layout, else the
    /// row itself.
    fn position(&self, row: usize) -> usize {
        self.lanes.as_ref().map_or(row, |l| l.position(row))
    }

    /// Puts the per-step policies written by [`soft_backward`](Self::soft_backward) (in the
    /// passes' storage order) into row order, in place.
    pub(crate) fn policies_in_row_order(&self, policies: &mut [f64]) {
        let Some(lanes) = &self.lanes else { return };
        let rows = self.mdp.n_rows();
        for step in policies.chunks_exact_mut(rows) {
            let ordered = lanes.to_row_order(step);
            step.copy_from_slice(&ordered);
        }
    }

    /// The states `0..live(t)` include all that can be occupied at step `t` (all states when
    /// not pruning; with a lane layout the prefix is rounded up to whole lane blocks).
    fn live(&self, t: usize, prune: bool) -> usize {
        if prune {
            self.prefix[t.min(self.prefix.len() - 1)]
        } else {
            self.mdp.n_states()
        }
    }

    fn parallel(&self) -> bool {
        self.mdp.n_rows() >= PARALLEL_MIN_ROWS
    }

    /// Soft backup of the states `s0 .. s0 + vs.len()` (rows `off[s0] ..`, in `pol`; `pol` and
    /// `rewards` in the storage order of [`position`](Self::position)): writes
    /// `π(a|s)` into `pol` and `log Σ_a exp Q(s,a)` into `vs`, returning whether all of `vs`
    /// is finite. Separate sweeps, so that the exponentials form one branch-free loop
    /// ([`exp_nonpositive`]) instead of a library call per row: `Q` and `m = max_a Q`, then
    /// `Q − m` per row, the exponentials, then the per-state normalisation and `m + log Σ`. A NaN or infinite
    /// Q-value makes the state's value NaN.
    fn soft_block(
        &self,
        s0: usize,
        rewards: &[f64],
        gamma: f64,
        v_next: &[f64],
        vs: &mut [f64],
        pol: &mut [f64],
    ) -> bool {
        let Some(lanes) = &self.lanes else {
            return self.soft_rows(s0, rewards, gamma, v_next, vs, pol);
        };
        let (finite, done) = lanes.soft_blocks(s0, rewards, gamma, v_next, vs, pol);
        let off = self.mdp.offsets();
        let split = off[s0 + done] - off[s0];
        let rest = self.soft_rows(
            s0 + done,
            rewards,
            gamma,
            v_next,
            &mut vs[done..],
            &mut pol[split..],
        );
        finite && rest
    }

    /// [`soft_block`](Self::soft_block) one state (and its rows) at a time.
    fn soft_rows(
        &self,
        s0: usize,
        rewards: &[f64],
        gamma: f64,
        v_next: &[f64],
        vs: &mut [f64],
        pol: &mut [f64],
    ) -> bool {
        let (rp, ci, pv) = self.mdp.csr();
        let off = self.mdp.offsets();
        let base = off[s0];
        for (j, x) in vs.iter_mut().enumerate() {
            let (lo, hi) = (off[s0 + j], off[s0 + j + 1]);
            let p = &mut pol[lo - base..hi - base];
            let mut m = f64::NEG_INFINITY;
            let mut bad = false;
            for (k, q) in p.iter_mut().enumerate() {
                let row = lo + k;
                let (a, b) = (rp[row] as usize, rp[row + 1] as usize);
                *q = rewards[row] + gamma * dot_gather(&ci[a..b], &pv[a..b], v_next);
                bad |= !q.is_finite();
                m = m.max(*q);
            }
            *x = if bad { f64::NAN } else { m };
        }
        // A separate sweep: subtracting right after the scalar stores of the Q-values made the
        // vectorised loads wait on store forwarding.
        for (j, &m) in vs.iter().enumerate() {
            for q in &mut pol[off[s0 + j] - base..off[s0 + j + 1] - base] {
                *q -= m;
            }
        }
        exp_nonpositive(pol);
        let mut finite = true;
        for (j, x) in vs.iter_mut().enumerate() {
            let p = &mut pol[off[s0 + j] - base..off[s0 + j + 1] - base];
            let sum: f64 = p.iter().sum();
            let inv = 1.0 / sum;
            for e in p.iter_mut() {
                *e *= inv;
            }
            *x += ln_at_least_one(sum);
            finite &= x.is_finite();
        }
        finite
    }

    /// The finite-horizon soft Bellman recursion (module docs) for per-row `rewards`: writes
    /// `π_t` into `policies[t·rows .. (t+1)·rows]`, each step in the passes' storage order
    /// ([`policies_in_row_order`](Self::policies_in_row_order) puts it in row order; the
    /// forward pass reads it as stored), and returns `V_0`. With `prune`, step `t`
    /// only computes the states `0..live(t)` (those that can be occupied at step `t` and the
    /// states below them): `ρ·V_0` and every value the forward pass reads are unchanged
    /// (bitwise), while `V_t` and `π_t` of the skipped states are left unspecified.
    pub(crate) fn soft_backward(
        &self,
        rewards: &[f64],
        horizon: usize,
        gamma: f64,
        policies: &mut [f64],
        prune: bool,
    ) -> Result<Vec<f64>> {
        let mdp = self.mdp;
        let (n, rows) = (mdp.n_states(), mdp.n_rows());
        assert_eq!(policies.len(), horizon * rows);
        let off = mdp.offsets();
        let lane_rewards = self.lanes.as_ref().map(|l| l.to_lane_order(rewards));
        let rewards = lane_rewards.as_deref().unwrap_or(rewards);
        let mut v_next = vec![0.0; n];
        let mut v = vec![0.0; n];
        for t in (0..horizon).rev() {
            let m = self.live(t, prune);
            let pol_t = &mut policies[t * rows..t * rows + off[m]];
            let vm = &mut v[..m];
            let work = |s0: usize, vs: &mut [f64], pol: &mut [f64]| -> bool {
                self.soft_block(s0, rewards, gamma, &v_next, vs, pol)
            };
            let finite = if self.parallel() {
                blocks(mdp, vm, pol_t)
                    .into_par_iter()
                    .map(|(s0, vs, pol)| work(s0, vs, pol))
                    .reduce(|| true, |a, b| a && b)
            } else {
                work(0, vm, pol_t)
            };
            if !finite {
                let s = v[..m].iter().position(|x| !x.is_finite()).unwrap_or(0);
                return Err(Error::NonFinite {
                    context: format!("soft Bellman recursion, step {t}, state {s}"),
                });
            }
            std::mem::swap(&mut v, &mut v_next);
        }
        Ok(v_next)
    }

    /// The forward pass (module docs): returns `Σ_{t<T} γ^t d_t(s,a)` per row (in row order)
    /// for the per-step policies `policies[t·rows ..]` (as stored by
    /// [`soft_backward`](Self::soft_backward)) from `initial`. With `prune`, step `t` touches
    /// only the states `0..live(t)` (the others have `d_t = 0`; `initial` must be the model's
    /// `ρ`, whose support defines `live`).
    ///
    /// One sweep per step: for each state `s'` (in parallel blocks) the gather
    /// `d_{t+1}(s') = Σ P(s'|s,a) w_t(s,a)` over the transposed matrix is followed at once by
    /// `w_{t+1}(s',a) = d_{t+1}(s') π_{t+1}(a|s')` and the occupancy update of the rows of `s'`,
    /// with `w_t` and `w_{t+1}` in two buffers (the rows of states beyond `live(t)` stay 0
    /// since `live` never shrinks). The sums are those of a separate multiply-then-propagate
    /// pass, in the same order.
    pub(crate) fn forward(
        &self,
        policies: &[f64],
        initial: &[f64],
        horizon: usize,
        gamma: f64,
        prune: bool,
    ) -> Result<Vec<f64>> {
        let mdp = self.mdp;
        let rows = mdp.n_rows();
        let off = mdp.offsets();
        let mut w = vec![0.0; rows];
        let mut w_next = vec![0.0; rows];
        let mut occ = vec![0.0; rows];
        if horizon == 0 {
            return Ok(occ);
        }
        let m0 = self.live(0, prune);
        for s in 0..m0 {
            for row in off[s]..off[s + 1] {
                let i = self.position(row);
                let x = initial[s] * policies[i];
                w[i] = x;
                occ[i] += x;
            }
        }
        let tr_row = self.tr_pos.as_deref().unwrap_or(&self.tr_row);
        let mut weight = 1.0;
        for t in 1..horizon {
            weight *= gamma;
            let pol_t = &policies[t * rows..(t + 1) * rows];
            // States at or beyond live(t) keep d_t = 0: no row below off[live(t − 1)] reaches
            // them.
            let m = self.live(t, prune);
            let w_prev = &w;
            let step = |s0: usize, s1: usize, ws: &mut [f64], os: &mut [f64]| -> Option<usize> {
                let base = off[s0];
                let (mut bad, done) = match &self.lanes {
                    Some(lanes) => lanes.forward_blocks(s0, s1, w_prev, pol_t, weight, ws, os),
                    None => (None, 0),
                };
                for s in s0 + done..s1 {
                    let (a, b) = (self.tr_ptr[s], self.tr_ptr[s + 1]);
                    let d = dot_gather(&tr_row[a..b], &self.tr_prob[a..b], w_prev);
                    if !d.is_finite() && bad.is_none() {
                        bad = Some(s);
                    }
                    for row in off[s]..off[s + 1] {
                        let x = d * pol_t[row];
                        ws[row - base] = x;
                        os[row - base] += weight * x;
                    }
                }
                bad
            };
            let (wn, oc) = (&mut w_next[..off[m]], &mut occ[..off[m]]);
            let bad = if self.parallel() {
                row_blocks(off, m, wn, oc)
                    .into_par_iter()
                    .map(|(s0, s1, ws, os)| step(s0, s1, ws, os))
                    .reduce(
                        || None,
                        |x, y| match (x, y) {
                            (Some(a), Some(b)) => Some(a.min(b)),
                            (a, b) => a.or(b),
                        },
                    )
            } else {
                step(0, m, wn, oc)
            };
            if let Some(s) = bad {
                return Err(Error::NonFinite {
                    context: format!("forward visitation pass, step {t}, state {s}"),
                });
            }
            std::mem::swap(&mut w, &mut w_next);
        }
        Ok(match &self.lanes {
            Some(l) => l.to_row_order(&occ),
            None => occ,
        })
    }

    /// MaxEnt's partition functions in log space (module docs) for per-row `rewards`:
    /// returns `(log Z^t for t = 0..=T, log Z^t_a per row for t = 0..T)`.
    pub(crate) fn log_partition_backward(
        &self,
        rewards: &[f64],
        horizon: usize,
    ) -> Result<LogPartitions> {
        let mdp = self.mdp;
        let n = mdp.n_states();
        let (rp, ci, pv) = mdp.csr();
        let log_p: Vec<f64> = pv.iter().map(|p| p.ln()).collect();
        let mut log_z = vec![vec![0.0; n]; horizon + 1];
        let mut log_za = vec![Vec::new(); horizon];
        let mut terms = Vec::with_capacity(mdp.max_row_len());
        for t in (0..horizon).rev() {
            let next = &log_z[t + 1];
            let mut za = vec![0.0; mdp.n_rows()];
            for (row, x) in za.iter_mut().enumerate() {
                terms.clear();
                for k in rp[row] as usize..rp[row + 1] as usize {
                    terms.push(log_p[k] + next[ci[k] as usize]);
                }
                *x = rewards[row] + log_sum_exp(&terms);
            }
            let z: Vec<f64> = (0..n).map(|s| log_sum_exp(&za[mdp.rows_of(s)])).collect();
            if let Some(s) = z.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    context: format!("log partition function, step {t}, state {s}"),
                });
            }
            log_z[t] = z;
            log_za[t] = za;
        }
        Ok((log_z, log_za))
    }

    /// Visitation of the MaxEnt path distribution: returns `Σ_{t<T} d_t(s,a)` per row, where
    /// `d_t(s,a) = d_t(s) Z^t_a(s)/Z^t(s)` and the successor of `(s,a)` is drawn with weight
    /// `P(s'|s,a) Z^{t+1}(s') / Σ_{s''} P(s''|s,a) Z^{t+1}(s'')` (`reweight`, the path model)
    /// or `P(s'|s,a)` (the dynamics alone).
    pub(crate) fn maxent_forward(
        &self,
        rewards: &[f64],
        log_z: &[Vec<f64>],
        log_za: &[Vec<f64>],
        initial: &[f64],
        reweight: bool,
    ) -> Result<Vec<f64>> {
        let mdp = self.mdp;
        let horizon = log_za.len();
        let (rp, ci, pv) = mdp.csr();
        let mut d = initial.to_vec();
        let mut occ = vec![0.0; mdp.n_rows()];
        let mut local = vec![0.0; mdp.max_actions()];
        for t in 0..horizon {
            let mut next = vec![0.0; mdp.n_states()];
            for (s, &ds) in d.iter().enumerate() {
                if ds == 0.0 {
                    continue;
                }
                // π_t(·|s) = Z^t_a(s)/Z^t(s), normalised in log space.
                let rows = mdp.rows_of(s);
                let pi = &mut local[..rows.len()];
                crate::plan::soft::soft_max_into(&log_za[t][rows.clone()], 1.0, pi);
                for (row, &p_row) in rows.zip(pi.iter()) {
                    let x = ds * p_row;
                    occ[row] += x;
                    if t + 1 == horizon {
                        continue;
                    }
                    // log Σ_{s'} P(s'|row) Z^{t+1}(s') = log Z^t_a(s) − r(s,a).
                    let log_mass = log_za[t][row] - rewards[row];
                    for k in rp[row] as usize..rp[row + 1] as usize {
                        let j = ci[k] as usize;
                        let p = if reweight {
                            (pv[k].ln() + log_z[t + 1][j] - log_mass).exp()
                        } else {
                            pv[k]
                        };
                        next[j] += x * p;
                    }
                }
            }
            if let Some(s) = next.iter().position(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    context: format!("MaxEnt forward pass, step {}, state {s}", t + 1),
                });
            }
            d = next;
        }
        Ok(occ)
    }
}

/// `prefix[t] = 1 + max{s : dist(s) ≤ t}`, `dist` the breadth-first distance from the support
/// of `ρ` over all transitions; the list stops when it stops growing. A state is occupied at step
/// `t` only if `dist(s) ≤ t`, so only the states `0..prefix[t]` can be. Cost O(nnz).
fn reachable_prefixes(mdp: &Mdp) -> Vec<usize> {
    let n = mdp.n_states();
    let mut dist = vec![u32::MAX; n];
    let mut frontier: Vec<usize> = (0..n).filter(|&s| mdp.initial()[s] > 0.0).collect();
    frontier.iter().for_each(|&s| dist[s] = 0);
    let mut prefix = vec![frontier.iter().max().map_or(0, |m| m + 1)];
    let mut d = 0u32;
    while !frontier.is_empty() {
        d += 1;
        let mut next = Vec::new();
        for &s in &frontier {
            for row in mdp.rows_of(s) {
                for &j in mdp.successors(row).0 {
                    let j = j as usize;
                    if dist[j] == u32::MAX {
                        dist[j] = d;
                        next.push(j);
                    }
                }
            }
        }
        let last = *prefix.last().unwrap_or(&0);
        let grown = next.iter().map(|s| s + 1).max().unwrap_or(0).max(last);
        prefix.push(grown);
        frontier = next;
    }
    prefix
}

/// `log Σ_i exp(x_i)` with max subtraction; NaN in, NaN out.
#[inline]
pub(crate) fn log_sum_exp(x: &[f64]) -> f64 {
    crate::plan::soft::log_sum_exp(x, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::Garnet;
    use crate::irl::lane_passes::LANES;
    use crate::mdp::{NonStationaryPolicy, Policy};
    use crate::measure::finite_horizon_occupancy;
    use crate::plan::soft::SoftFiniteHorizon;

    /// The lane kernels (`lane_passes`) return bitwise what the row-wise kernels return: on
    /// slippery gridworlds (49 states: a partial last lane block; 64 states), a chain whose
    /// first state has no predecessor (incoming slots all padding), and random Garnets of
    /// several shapes (irregular incoming counts, so padded slots), for the
    /// backward pass (every `V_0` and every stored policy entry) and the forward pass (every
    /// occupancy), with and without pruning; and the run-time-dispatched (AVX2 where
    /// available) lane sweep equals the portable one. Equality is `==` on every f64: the
    /// module docs of `lane_passes` argue why the sums are the same.
    #[test]
    fn lane_kernels_equal_the_row_wise_kernels() {
        let mut models = vec![
            crate::envs::SlipperyGridworld::new(7).build().unwrap(),
            crate::envs::SlipperyGridworld::new(8).build().unwrap(),
        ];
        // A chain (s → s+1 or s+2, the last state absorbing) whose state 0 has no predecessor:
        // its incoming slots are all padding.
        let chain = 21;
        let rows: Vec<Vec<(usize, f64)>> = (0..chain)
            .flat_map(|s| {
                let next = |d: usize| (s + d).min(chain - 1);
                [vec![(next(1), 0.7), (next(2), 0.3)], vec![(next(2), 1.0)]]
            })
            .map(|r| {
                if r.len() == 2 && r[0].0 == r[1].0 {
                    vec![(r[0].0, 1.0)]
                } else {
                    r
                }
            })
            .collect();
        models.push(
            Mdp::builder(chain, 2)
                .transitions_rows(rows)
                .rewards(crate::mdp::Rewards::PerState(vec![0.0; chain]))
                .discount(0.9)
                .build()
                .unwrap(),
        );
        for (seed, (n, a, b)) in [(9, 3, 3), (37, 3, 4), (64, 4, 5), (101, 2, 7)]
            .iter()
            .enumerate()
        {
            models.push(Garnet::new(*n, *a, *b).seed(seed as u64).build().unwrap());
        }
        for mdp in &models {
            let horizon = 9;
            let lanes = Passes::new(mdp);
            let rows_only = Passes::row_wise(mdp);
            assert!(
                lanes.lanes.is_some(),
                "layout expected for {} states",
                mdp.n_states()
            );
            let rows = mdp.n_rows();
            let r: Vec<f64> = (0..rows)
                .map(|i| ((i * 7919) % 13) as f64 * 0.37 - 2.0)
                .collect();
            for prune in [false, true] {
                let (mut a, mut b) = (vec![0.0; horizon * rows], vec![0.0; horizon * rows]);
                let va = lanes
                    .soft_backward(&r, horizon, 0.9, &mut a, prune)
                    .unwrap();
                let vb = rows_only
                    .soft_backward(&r, horizon, 0.9, &mut b, prune)
                    .unwrap();
                // The forward pass reads the policies as stored.
                let oa = lanes
                    .forward(&a, mdp.initial(), horizon, 0.9, prune)
                    .unwrap();
                let ob = rows_only
                    .forward(&b, mdp.initial(), horizon, 0.9, prune)
                    .unwrap();
                assert_eq!(oa, ob);
                if prune {
                    assert_eq!(va[0], vb[0]);
                } else {
                    assert_eq!(va, vb);
                    lanes.policies_in_row_order(&mut a);
                    assert_eq!(a, b);
                }
            }
            let layout = lanes.lanes.as_ref().unwrap();
            let m = mdp.n_states() / LANES * LANES;
            let v_next: Vec<f64> = (0..mdp.n_states()).map(|i| (i % 5) as f64 * 0.3).collect();
            let r = layout.to_lane_order(&r);
            let (mut v1, mut v2) = (vec![0.0; m], vec![0.0; m]);
            let (mut p1, mut p2) = (
                vec![0.0; m * mdp.n_actions(0)],
                vec![0.0; m * mdp.n_actions(0)],
            );
            let d1 = layout.soft_blocks(0, &r, 0.9, &v_next, &mut v1, &mut p1);
            let d2 = layout.soft_blocks_portable(0, &r, 0.9, &v_next, &mut v2, &mut p2);
            assert_eq!((d1, &v1, &p1), (d2, &v2, &p2));
        }
    }

    /// A non-finite reward reaches the lane kernel's flag: the backward pass fails with an
    /// error naming a step, as in the row-wise kernel.
    #[test]
    fn lane_kernel_reports_non_finite_values() {
        let mdp = crate::envs::SlipperyGridworld::new(8).build().unwrap();
        let p = Passes::new(&mdp);
        assert!(p.lanes.is_some());
        let rows = mdp.n_rows();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut r = vec![0.1; rows];
            r[4 * 9 + 2] = bad;
            let mut pol = vec![0.0; 3 * rows];
            let e = p.soft_backward(&r, 3, 0.9, &mut pol, false).unwrap_err();
            assert!(matches!(e, Error::NonFinite { .. }), "{e:?}");
        }
    }

    /// Pruning to the reachable prefix changes nothing the gradient uses: on the slippery
    /// gridworld from the corner (where the prefix grows by about n states per step) the pruned
    /// passes give bitwise the same occupancy and the same V_0 on the support of ρ.
    #[test]
    fn pruned_passes_are_bitwise_identical() {
        let mdp = crate::envs::SlipperyGridworld::new(7)
            .horizon(Some(12))
            .build()
            .unwrap();
        let p = Passes::new(&mdp);
        assert!(p.prefix[0] <= LANES && p.prefix[3] < mdp.n_states());
        let rows = mdp.n_rows();
        let r: Vec<f64> = (0..rows).map(|i| ((i * 7919) % 13) as f64 * 0.1).collect();
        let (mut a, mut b) = (vec![0.0; 12 * rows], vec![0.0; 12 * rows]);
        let va = p.soft_backward(&r, 12, 0.9, &mut a, false).unwrap();
        let vb = p.soft_backward(&r, 12, 0.9, &mut b, true).unwrap();
        assert_eq!(va[0], vb[0]);
        let oa = p.forward(&a, mdp.initial(), 12, 0.9, false).unwrap();
        let ob = p.forward(&b, mdp.initial(), 12, 0.9, true).unwrap();
        assert_eq!(oa, ob);
    }

    /// The backward pass equals plan::soft's soft backward induction (a separate
    /// implementation) and the forward pass equals measure's finite-horizon occupancy.
    #[test]
    fn passes_match_the_planning_and_measure_modules() {
        let mdp = Garnet::new(9, 3, 3)
            .seed(5)
            .build()
            .unwrap()
            .with_horizon(Some(5))
            .unwrap()
            .with_discount(0.8)
            .unwrap();
        let p = Passes::new(&mdp);
        let rows = mdp.n_rows();
        let mut pol = vec![0.0; 5 * rows];
        let v0 = p
            .soft_backward(mdp.rewards(), 5, 0.8, &mut pol, false)
            .unwrap();
        let stored = pol.clone();
        p.policies_in_row_order(&mut pol);
        let reference = SoftFiniteHorizon::default()
            .with_temperature(1.0)
            .solve(&mdp)
            .unwrap();
        for (a, b) in v0.iter().zip(&reference.values[0]) {
            assert!((a - b).abs() < 1e-12);
        }
        let steps: Vec<Policy> = (0..5)
            .map(|t| Policy::Stochastic(pol[t * rows..(t + 1) * rows].to_vec()))
            .collect();
        assert_eq!(steps.len(), reference.policy.steps.len());
        let nsp = NonStationaryPolicy { steps };
        let occ = p.forward(&stored, mdp.initial(), 5, 0.8, false).unwrap();
        let fh = finite_horizon_occupancy(&mdp, &nsp).unwrap();
        let mut expect = vec![0.0; rows];
        let mut w = 1.0;
        for d in &fh.state_actions {
            for (e, x) in expect.iter_mut().zip(d) {
                *e += w * x;
            }
            w *= 0.8;
        }
        for (a, b) in occ.iter().zip(&expect) {
            assert!((a - b).abs() < 1e-12);
        }
    }
}
