//! The log-space backward and forward passes shared by MaxEnt IRL ([`maxent`](super::maxent))
//! and maximum-causal-entropy IRL ([`mce`](super::mce)), finite horizon, steps `t = 0..T`.
//!
//! * [`Passes::soft_backward`] — the soft Bellman recursion `V_T = 0`,
//!   `Q_t = r + γ P V_{t+1}`, `V_t(s) = log Σ_a exp Q_t(s,a)`, `π_t = exp(Q_t − V_t)`, with max
//!   subtraction: `V_t = m + log Σ_a exp(Q_t − m)`, `m = max_a Q_t`, so every exponent is `≤ 0`.
//!   The exponentials computed for the log-sum-exp are reused as the policy (one `exp` per row
//!   and step, one `ln` per state and step). Cost O(T · nnz).
//! * [`Passes::forward`] — `d_0 = ρ`, `d_t(s,a) = d_t(s) π_t(a|s)`,
//!   `d_{t+1}(s') = Σ_{(s,a)} d_t(s,a) P(s'|s,a)`, accumulating `Σ_t γ^t d_t(s,a)`. The
//!   propagation is a gather over the transposed transition matrix (built once per [`Passes`],
//!   O(nnz)), so it runs in parallel with results independent of the thread count. Cost
//!   O(T · nnz).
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

    /// Soft backup of one state (rows `lo..lo + pol.len()`): writes `π(a|s)` into `pol` and
    /// returns `log Σ_a exp Q(s,a)`. A NaN or infinite Q-value makes the result non-finite,
    /// which the caller reports.
    #[inline(always)]
    fn soft_state(
        &self,
        lo: usize,
        rewards: &[f64],
        gamma: f64,
        v_next: &[f64],
        pol: &mut [f64],
    ) -> f64 {
        let (rp, ci, pv) = self.mdp.csr();
        let mut m = f64::NEG_INFINITY;
        let mut bad = false;
        for (j, p) in pol.iter_mut().enumerate() {
            let row = lo + j;
            let (a, b) = (rp[row] as usize, rp[row + 1] as usize);
            let q = rewards[row] + gamma * dot_gather(&ci[a..b], &pv[a..b], v_next);
            *p = q;
            bad |= !q.is_finite();
            m = m.max(q);
        }
        let mut sum = 0.0;
        for p in pol.iter_mut() {
            let e = (*p - m).exp();
            *p = e;
            sum += e;
        }
        let inv = 1.0 / sum;
        for p in pol.iter_mut() {
            *p *= inv;
        }
        if bad {
            f64::NAN
        } else {
            m + sum.ln()
        }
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
                let base = off[s0];
                let mut finite = true;
                for (j, x) in vs.iter_mut().enumerate() {
                    let s = s0 + j;
                    let (lo, hi) = (off[s], off[s + 1]);
                    *x = self.soft_state(
                        lo,
                        rewards,
                        gamma,
                        &v_next,
                        &mut pol[lo - base..hi - base],
                    );
                    finite &= x.is_finite();
                }
                finite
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

    /// `d_{t+1} = Pᵀ w` by a gather over the transposed matrix (for the states of `out`).
    fn propagate(&self, w: &[f64], out: &mut [f64]) {
        let gather = |s0: usize, o: &mut [f64]| {
            for (j, x) in o.iter_mut().enumerate() {
                let s = s0 + j;
                let (a, b) = (self.tr_ptr[s], self.tr_ptr[s + 1]);
                *x = dot_gather(&self.tr_row[a..b], &self.tr_prob[a..b], w);
            }
        };
        if self.parallel() {
            out.par_chunks_mut(BLOCK)
                .enumerate()
                .for_each(|(c, o)| gather(c * BLOCK, o));
        } else {
            gather(0, out);
        }
    }

    /// The forward pass (module docs): returns `Σ_{t<T} γ^t d_t(s,a)` per row for the
    /// per-step policies `policies[t·rows ..]` from `initial`. With `prune`, step `t` touches
    /// only the states `0..live(t)` (the others have `d_t = 0`; `initial` must be the model's
    /// `ρ`, whose support defines `live`).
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
        let mut d = initial.to_vec();
        let mut w = vec![0.0; rows];
        let mut occ = vec![0.0; rows];
        let mut weight = 1.0;
        for t in 0..horizon {
            let pol_t = &policies[t * rows..(t + 1) * rows];
            let m = self.live(t, prune);
            let step = |s0: usize, ds: &mut [f64], ws: &mut [f64], os: &mut [f64]| {
                let base = off[s0];
                for (j, &dj) in ds.iter().enumerate() {
                    let s = s0 + j;
                    for row in off[s]..off[s + 1] {
                        let x = dj * pol_t[row];
                        ws[row - base] = x;
                        os[row - base] += weight * x;
                    }
                }
            };
            if self.parallel() {
                let mut dd = std::mem::take(&mut d);
                let b1 = blocks(mdp, &mut dd[..m], &mut w[..off[m]]);
                let mut occ_chunks = Vec::with_capacity(b1.len());
                let mut rest = occ.as_mut_slice();
                for (s0, ds, _) in &b1 {
                    let len = off[s0 + ds.len()] - off[*s0];
                    let (a, b) = std::mem::take(&mut rest).split_at_mut(len);
                    occ_chunks.push(a);
                    rest = b;
                }
                b1.into_par_iter()
                    .zip(occ_chunks)
                    .for_each(|((s0, ds, ws), os)| step(s0, ds, ws, os));
                d = dd;
            } else {
                step(0, &mut d[..m], &mut w[..off[m]], &mut occ[..off[m]]);
            }
            if t + 1 < horizon {
                // States at or beyond live(t + 1) keep d = 0: no row below off[live(t)]
                // reaches them.
                let m1 = self.live(t + 1, prune);
                self.propagate(&w, &mut d[..m1]);
                if let Some(s) = d.iter().position(|x| !x.is_finite()) {
                    return Err(Error::NonFinite {
                        context: format!("forward visitation pass, step {}, state {s}", t + 1),
                    });
                }
            }
            weight *= gamma;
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

/// `log Σ_i exp(x_i)` with max subtraction; NaN in, NaN out.
#[inline]
pub(crate) fn log_sum_exp(x: &[f64]) -> f64 {
    crate::plan::soft::log_sum_exp(x, 1.0)
}

/// `Σ_i a_i b_i`.
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envs::Garnet;
    use crate::mdp::{NonStationaryPolicy, Policy};
    use crate::measure::finite_horizon_occupancy;
    use crate::plan::soft::SoftFiniteHorizon;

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
