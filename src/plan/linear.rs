//! Linear solves with the discounted operator `A = I − γM` (M row-stochastic, S × S), the core
//! of exact policy evaluation (`A V = r_π`) and occupancy measures (`Aᵀ x = ρ`).
//!
//! Two engines: faer's sparse LU (exact up to rounding; pays on small or local models) and
//! faer's BiCGSTAB on a parallel matrix-free operator (random successors make LU fill-in
//! explode: ≈10 s at S = 10⁴). Whatever the engine, the answer is checked by computing the true
//! residual `‖b − A x‖∞` ourselves, refined until it meets the target, and returned with it, so
//! callers can turn it into a proven bound (`‖x − x*‖∞ ≤ residual/(1−γ)` for the value system).

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::solvers::Solve;
use faer::matrix_free::{bicgstab, IdentityPrecond, InitialGuessStatus, LinOp};
use faer::sparse::{SparseColMat, SparseRowMat, Triplet};
use faer::{Col, MatMut, MatRef, Par};
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::numeric::dot_gather;

/// Which engine solves the linear system.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinearSolver {
    /// LU for models with at most [`LU_MAX_STATES`] states or a transition bandwidth of at most
    /// [`LU_MAX_BANDWIDTH`] (and at most [`LU_MAX_BANDED_STATES`] states); Krylov otherwise.
    #[default]
    Auto,
    /// faer sparse LU with one step of iterative refinement.
    Lu,
    /// BiCGSTAB, restarted and then polished by fixed-point sweeps until the target is met.
    Krylov,
}

/// Models this small always use LU under [`LinearSolver::Auto`].
pub const LU_MAX_STATES: usize = 500;
/// Bandwidth `max |s − s'|` up to which LU fill-in stays small.
pub const LU_MAX_BANDWIDTH: usize = 64;
/// Largest banded model solved by LU under [`LinearSolver::Auto`].
pub const LU_MAX_BANDED_STATES: usize = 200_000;

/// Evidence of a linear solve.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LinearReport {
    /// The engine that produced the answer.
    pub solver: LinearSolver,
    /// Krylov iterations plus polishing sweeps (0 for LU).
    pub iterations: usize,
    /// True residual `‖b − A x‖∞` of the returned `x`.
    pub residual: f64,
}

const PAR_MIN: usize = 32_768;
const BLOCK: usize = 4096;

/// `out = x − γ M x` for a row-major S × S matrix, parallel over row blocks.
fn apply_discounted(m: &SparseRowMat<u32, f64>, gamma: f64, x: &[f64], out: &mut [f64]) {
    let (rp, ci, pv) = (m.symbolic().row_ptr(), m.symbolic().col_idx(), m.val());
    let f = |start: usize, o: &mut [f64]| {
        for (j, y) in o.iter_mut().enumerate() {
            let i = start + j;
            let (a, b) = (rp[i] as usize, rp[i + 1] as usize);
            *y = x[i] - gamma * dot_gather(&ci[a..b], &pv[a..b], x);
        }
    };
    if out.len() < PAR_MIN {
        f(0, out);
    } else {
        out.par_chunks_mut(BLOCK)
            .enumerate()
            .for_each(|(c, o)| f(c * BLOCK, o));
    }
}

/// `‖b − (x − γMx)‖∞`.
fn residual(
    m: &SparseRowMat<u32, f64>,
    gamma: f64,
    x: &[f64],
    b: &[f64],
    scratch: &mut [f64],
) -> f64 {
    apply_discounted(m, gamma, x, scratch);
    scratch.iter().zip(b).fold(0.0f64, |acc, (ax, bi)| {
        let d = (bi - ax).abs();
        if d.is_nan() || acc.is_nan() {
            f64::NAN
        } else {
            acc.max(d)
        }
    })
}

#[derive(Debug)]
struct DiscountedOp<'a> {
    m: &'a SparseRowMat<u32, f64>,
    gamma: f64,
}

impl LinOp<f64> for DiscountedOp<'_> {
    fn apply_scratch(&self, _rhs_ncols: usize, _par: Par) -> StackReq {
        StackReq::EMPTY
    }
    fn nrows(&self) -> usize {
        self.m.nrows()
    }
    fn ncols(&self) -> usize {
        self.m.ncols()
    }
    fn apply(
        &self,
        mut out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        _par: Par,
        _stack: &mut MemStack,
    ) {
        let n = self.m.nrows();
        let mut x = vec![0.0; n];
        let mut y = vec![0.0; n];
        for j in 0..rhs.ncols() {
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = rhs[(i, j)];
            }
            apply_discounted(self.m, self.gamma, &x, &mut y);
            for (i, yi) in y.iter().enumerate() {
                out[(i, j)] = *yi;
            }
        }
    }
    fn conj_apply(
        &self,
        out: MatMut<'_, f64>,
        rhs: MatRef<'_, f64>,
        par: Par,
        stack: &mut MemStack,
    ) {
        self.apply(out, rhs, par, stack);
    }
}

/// Largest `|i − j|` over the stored entries.
pub fn bandwidth(m: &SparseRowMat<u32, f64>) -> usize {
    let (rp, ci) = (m.symbolic().row_ptr(), m.symbolic().col_idx());
    let mut w = 0usize;
    for i in 0..m.nrows() {
        for &j in &ci[rp[i] as usize..rp[i + 1] as usize] {
            w = w.max(i.abs_diff(j as usize));
        }
    }
    w
}

/// The engine [`LinearSolver::Auto`] picks for `m`.
pub fn auto_choice(m: &SparseRowMat<u32, f64>) -> LinearSolver {
    let n = m.nrows();
    if n <= LU_MAX_STATES || (n <= LU_MAX_BANDED_STATES && bandwidth(m) <= LU_MAX_BANDWIDTH) {
        LinearSolver::Lu
    } else {
        LinearSolver::Krylov
    }
}

/// Row-major transpose (`Mᵀ` as CSR).
pub fn transpose(m: &SparseRowMat<u32, f64>) -> SparseRowMat<u32, f64> {
    // The CSC form of M has the layout of the CSR form of Mᵀ.
    let csc = m
        .to_col_major()
        .expect("transposing a valid sparse matrix only fails on allocation");
    let (cp, ri, v) = (
        csc.symbolic().col_ptr().to_vec(),
        csc.symbolic().row_idx().to_vec(),
        csc.val().to_vec(),
    );
    let sym = faer::sparse::SymbolicSparseRowMat::new_checked(m.ncols(), m.nrows(), cp, None, ri);
    SparseRowMat::new(sym, v)
}

/// Solves `(I − γM) x = b` for a row-stochastic `M` and `γ ∈ [0, 1)`, driving the true residual
/// to at most `target` when the engine can. The returned report always carries the achieved
/// residual; callers decide whether it is good enough.
pub fn solve_discounted(
    m: &SparseRowMat<u32, f64>,
    gamma: f64,
    b: &[f64],
    engine: LinearSolver,
    target: f64,
) -> Result<(Vec<f64>, LinearReport)> {
    let n = m.nrows();
    assert_eq!(b.len(), n);
    let engine = match engine {
        LinearSolver::Auto => auto_choice(m),
        e => e,
    };
    let mut scratch = vec![0.0; n];
    let (mut x, mut iterations) = match engine {
        LinearSolver::Lu => (lu_solve(m, gamma, b, &mut scratch)?, 0),
        _ => krylov_solve(m, gamma, b, target, &mut scratch)?,
    };
    let mut res = residual(m, gamma, &x, b, &mut scratch);
    // Polish with fixed-point sweeps x ← b + γMx, each multiplying the residual by ≤ γ.
    let mut polish = 0;
    while res > target && res.is_finite() && polish < 200 && gamma > 0.0 {
        for i in 0..n {
            scratch[i] = b[i] - scratch[i]; // the residual vector b − Ax
        }
        // x + (b − Ax) = b + γMx
        for i in 0..n {
            x[i] += scratch[i];
        }
        let new = residual(m, gamma, &x, b, &mut scratch);
        polish += 1;
        if new.is_nan() || new >= res {
            res = new;
            break;
        }
        res = new;
    }
    iterations += polish;
    if !res.is_finite() {
        return Err(Error::NonFinite {
            context: format!("linear solve ({engine:?}) residual"),
        });
    }
    Ok((
        x,
        LinearReport {
            solver: engine,
            iterations,
            residual: res,
        },
    ))
}

fn lu_solve(
    m: &SparseRowMat<u32, f64>,
    gamma: f64,
    b: &[f64],
    scratch: &mut [f64],
) -> Result<Vec<f64>> {
    let n = m.nrows();
    let (rp, ci, pv) = (m.symbolic().row_ptr(), m.symbolic().col_idx(), m.val());
    let mut t = Vec::with_capacity(n + pv.len());
    for i in 0..n {
        t.push(Triplet::new(i, i, 1.0));
        for k in rp[i] as usize..rp[i + 1] as usize {
            t.push(Triplet::new(i, ci[k] as usize, -gamma * pv[k]));
        }
    }
    let a =
        SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).map_err(|e| Error::Solver {
            method: "sparse LU",
            reason: format!("could not assemble I − γP: {e:?}"),
        })?;
    let lu = a.sp_lu().map_err(|e| Error::Solver {
        method: "sparse LU",
        reason: format!("factorisation failed: {e:?}"),
    })?;
    let rhs = Col::<f64>::from_fn(n, |i| b[i]);
    let x = lu.solve(&rhs);
    let mut x: Vec<f64> = x.iter().copied().collect();
    // One step of iterative refinement.
    apply_discounted(m, gamma, &x, scratch);
    let r = Col::<f64>::from_fn(n, |i| b[i] - scratch[i]);
    let dx = lu.solve(&r);
    for (xi, d) in x.iter_mut().zip(dx.iter()) {
        *xi += d;
    }
    Ok(x)
}

fn krylov_solve(
    m: &SparseRowMat<u32, f64>,
    gamma: f64,
    b: &[f64],
    target: f64,
    scratch: &mut [f64],
) -> Result<(Vec<f64>, usize)> {
    // Iterative refinement around BiCGSTAB: each round solves A·dx = b − A x (the true
    // residual, computed by us) to a moderate relative tolerance, which BiCGSTAB reaches
    // reliably; asking it for 1e-13 directly makes its recurrence drift and stagnate.
    let n = m.nrows();
    let op = DiscountedOp { m, gamma };
    let id = IdentityPrecond { dim: n };
    let mut buf = MemBuffer::new(bicgstab::bicgstab_scratch(id, id, &op, 1, Par::Seq));
    let mut x = vec![0.0; n];
    let mut total = 0;
    let mut res = super::bellman::sup_norm(b);
    for _round in 0..KRYLOV_ROUNDS {
        if res <= target {
            break;
        }
        // scratch = A x; r = b − A x.
        apply_discounted(m, gamma, &x, scratch);
        let r = Col::<f64>::from_fn(n, |i| b[i] - scratch[i]);
        let mut dx = Col::<f64>::zeros(n);
        let params = bicgstab::BicgParams {
            // `MaybeNonZero` with a zero start: faer 0.24 leaves the residual uninitialised
            // under `InitialGuessStatus::Zero`, so never use that mode.
            initial_guess: InitialGuessStatus::MaybeNonZero,
            abs_tolerance: 0.0,
            rel_tolerance: KRYLOV_REL_TOLERANCE,
            max_iters: KRYLOV_MAX_ITERS,
            ..Default::default()
        };
        let info = bicgstab::bicgstab(
            dx.as_mat_mut(),
            id,
            id,
            &op,
            r.as_mat(),
            params,
            |_| {},
            Par::Seq,
            MemStack::new(&mut buf),
        );
        total += match info {
            Ok(i) => i.iter_count,
            Err(_) => KRYLOV_MAX_ITERS,
        };
        let candidate: Vec<f64> = x.iter().zip(dx.iter()).map(|(a, d)| a + d).collect();
        let new = residual(m, gamma, &candidate, b, scratch);
        if new.is_nan() || new >= res {
            break; // no progress (breakdown or stagnation): keep the best iterate
        }
        x = candidate;
        res = new;
    }
    Ok((x, total))
}

/// Refinement rounds of the Krylov engine.
const KRYLOV_ROUNDS: usize = 8;
/// Relative tolerance of each inner BiCGSTAB solve.
const KRYLOV_REL_TOLERANCE: f64 = 1e-7;
/// Iteration cap of each inner BiCGSTAB solve (the outer loop reports the true residual).
const KRYLOV_MAX_ITERS: usize = 1000;
