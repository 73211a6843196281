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
//! Memory: the policies of all `T` steps (`T · rows` f64: 200 MB at 65 536 rows and
//! `T = 384`), since the forward pass needs them in the reverse order of their computation.
//!
//! Any NaN or infinity is an [`Error::NonFinite`] naming the step.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::mdp::{dot_gather, Mdp};

/// `(log Z^t per state for t = 0..=T, log Z^t_a per row for t = 0..T)`.
pub(crate) type LogPartitions = (Vec<Vec<f64>>, Vec<Vec<f64>>);

/// States per parallel task.
const BLOCK: usize = 2048;
/// Smallest number of rows swept in parallel.
const PARALLEL_MIN_ROWS: usize = 16_384;

/// The model's transition arrays and their transpose, prepared once for many passes.
pub(crate) struct Passes<'a> {
    mdp: &'a Mdp,
    /// `tr_ptr[s'] .. tr_ptr[s'+1]` index the entries `(tr_row, tr_prob)` with next state `s'`.
    tr_ptr: Vec<usize>,
    tr_row: Vec<u32>,
    tr_prob: Vec<f64>,
    /// `prefix[t] = 1 + max{s : s reachable from supp ρ in at most t steps}`, until it stops
    /// growing (later steps use the last entry).
    prefix: Vec<usize>,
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
        Passes {
            mdp,
            tr_ptr,
            tr_row,
            tr_prob,
            prefix: reachable_prefixes(mdp),
        }
    }

    /// The states `0..live(t)` are the only ones that can be occupied at step `t` (all states
    /// when not pruning).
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

    /// Soft backup of the states `s0 .. s0 + vs.len()` (rows `off[s0] ..`, in `pol`): writes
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
            *x += sum.ln();
            finite &= x.is_finite();
        }
        finite
    }

    /// The finite-horizon soft Bellman recursion (module docs) for per-row `rewards`: writes
    /// `π_t` into `policies[t·rows .. (t+1)·rows]` and returns `V_0`. With `prune`, step `t`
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

    /// The forward pass (module docs): returns `Σ_{t<T} γ^t d_t(s,a)` per row for the
    /// per-step policies `policies[t·rows ..]` from `initial`. With `prune`, step `t` touches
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
                let x = initial[s] * policies[row];
                w[row] = x;
                occ[row] += x;
            }
        }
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
                let mut bad = None;
                for s in s0..s1 {
                    let (a, b) = (self.tr_ptr[s], self.tr_ptr[s + 1]);
                    let d = dot_gather(&self.tr_row[a..b], &self.tr_prob[a..b], w_prev);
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
        Ok(occ)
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
        for t in 0..horizon {
            let mut next = vec![0.0; mdp.n_states()];
            for (s, &ds) in d.iter().enumerate() {
                if ds == 0.0 {
                    continue;
                }
                for row in mdp.rows_of(s) {
                    let x = ds * (log_za[t][row] - log_z[t][s]).exp();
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

const LN2_HI: f64 = f64::from_bits(0x3FE6_2E42_FEE0_0000);
const LN2_LO: f64 = f64::from_bits(0x3DEA_39EF_3579_3C76);
/// `1.5 · 2⁵²`: adding it rounds a number of magnitude below `2⁵¹` to an integer, which then
/// sits in the low bits of the sum's representation.
const ROUND: f64 = 6_755_399_441_055_744.0;
/// Below this the result is set to 0 (`e^{−708} ≈ 3.3·10⁻³⁰⁸` is the smallest normal range
/// the scaling by `2ⁿ` through the exponent bits can produce).
const EXP_UNDERFLOW: f64 = -708.0;

/// `x ← eˣ` for `x ≤ 0` in place, as one branch-free loop the compiler vectorises (two `f64`
/// lanes on plain x86-64), about 1.5× faster than a call to the library's `exp` per entry.
///
/// Cody–Waite reduction `x = n ln 2 + r`, `|r| ≤ ln 2 / 2` (`n` rounded with [`ROUND`], `ln 2`
/// split in a 32-bit head, so `n·LN2_HI` is exact, and a tail), the Taylor polynomial of `eʳ`
/// to degree 13 (truncation below `4·10⁻¹⁸` relative), and `2ⁿ` built from the exponent bits.
/// Relative error within about one ulp of `f64::exp` (unit test: `≤ 4·10⁻¹⁶`), exactly 1 at
/// 0, exactly 0 below [`EXP_UNDERFLOW`] (where `f64::exp` would return ≤ `3.3·10⁻³⁰⁸`).
/// Positive inputs are outside the contract; NaN gives an unspecified value (callers detect
/// non-finite inputs before).
pub(crate) fn exp_nonpositive(xs: &mut [f64]) {
    for x in xs.iter_mut() {
        let v = *x;
        let xc = v.max(EXP_UNDERFLOW);
        let k = xc * std::f64::consts::LOG2_E + ROUND;
        let n = k - ROUND;
        let r = (xc - n * LN2_HI) - n * LN2_LO;
        let mut p = 1.0 / 6_227_020_800.0;
        p = p * r + 1.0 / 479_001_600.0;
        p = p * r + 1.0 / 39_916_800.0;
        p = p * r + 1.0 / 3_628_800.0;
        p = p * r + 1.0 / 362_880.0;
        p = p * r + 1.0 / 40_320.0;
        p = p * r + 1.0 / 5_040.0;
        p = p * r + 1.0 / 720.0;
        p = p * r + 1.0 / 120.0;
        p = p * r + 1.0 / 24.0;
        p = p * r + 1.0 / 6.0;
        p = p * r + 0.5;
        // e^r = 1 + (r + r² p): the small part summed first keeps the rounding at the end.
        let y = 1.0 + (p * r * r + r);
        // The low bits of k hold n (two's complement); n + 1023 in 1..=2046 is the exponent.
        let scale = f64::from_bits(k.to_bits().wrapping_add(1023) << 52);
        let e = y * scale;
        *x = if v < EXP_UNDERFLOW { 0.0 } else { e };
    }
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
    use crate::mdp::{NonStationaryPolicy, Policy};
    use crate::measure::finite_horizon_occupancy;
    use crate::plan::soft::SoftFiniteHorizon;

    /// The batched exponential against the standard library's `f64::exp` (an independent
    /// implementation, correctly rounded to within an ulp): relative error ≤ 4e-16 on a dense
    /// grid of [−708, 0] (cubically spaced, so dense near 0, plus a uniform grid of [−1, 0]),
    /// exactly 1 at 0 (and at −0), exactly 0 below the underflow threshold.
    #[test]
    fn batched_exp_matches_the_standard_library() {
        let n = 200_000;
        let mut xs: Vec<f64> = (0..=n)
            .map(|i| -708.0 * (i as f64 / n as f64).powi(3))
            .chain((0..=n).map(|i| -(i as f64) / n as f64))
            .chain([-1e-300, -5e-324, -0.5 * std::f64::consts::LN_2, -707.999])
            .collect();
        let reference: Vec<f64> = xs.iter().map(|x| x.exp()).collect();
        exp_nonpositive(&mut xs);
        let worst = xs
            .iter()
            .zip(&reference)
            .map(|(a, b)| ((a - b) / b).abs())
            .fold(0.0, f64::max);
        assert!(worst <= 4e-16, "max relative error {worst:e}");
        let mut edge = vec![0.0, -0.0, -708.0001, -745.2, -1e300, f64::NEG_INFINITY];
        exp_nonpositive(&mut edge);
        assert_eq!(edge, vec![1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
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
        assert!(p.prefix[0] == 1 && p.prefix[3] < mdp.n_states());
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
        let reference = SoftFiniteHorizon::new(1.0).solve(&mdp).unwrap();
        for (a, b) in v0.iter().zip(&reference.values[0]) {
            assert!((a - b).abs() < 1e-12);
        }
        let steps: Vec<Policy> = (0..5)
            .map(|t| Policy::Stochastic(pol[t * rows..(t + 1) * rows].to_vec()))
            .collect();
        assert_eq!(steps.len(), reference.policy.steps.len());
        let nsp = NonStationaryPolicy { steps };
        let occ = p.forward(&pol, mdp.initial(), 5, 0.8, false).unwrap();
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
