//! Numerical kernels shared across layers: dense and sparse (gather) dot products, the sup
//! norm and compensated summation. A leaf module: it imports nothing from the crate, so every
//! layer (model, planning, measures, learners, online learning) may use it.

/// `Σ_i a_i b_i` over the common length.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `Σ_k p[k]·v[idx[k]]`, summed in index order (a fixed order, so results do not depend on
/// the thread count). Transition rows are short (a handful of successors), where one running
/// sum is faster than several accumulators (measured: a 1.7× faster sweep on local Garnet
/// models).
#[inline]
pub fn dot_gather(idx: &[u32], p: &[f64], v: &[f64]) -> f64 {
    let mut acc = 0.0;
    for (&i, &q) in idx.iter().zip(p) {
        acc += q * v[i as usize];
    }
    acc
}

/// `max_s |x(s)|`, NaN-propagating.
pub fn sup_norm(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| {
        if v.is_nan() || m.is_nan() {
            f64::NAN
        } else {
            m.max(v.abs())
        }
    })
}

/// Neumaier's compensated sum (error ≈ 2u·Σ|x| independently of the number of terms).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Sum {
    hi: f64,
    lo: f64,
}

impl Sum {
    /// Adds `x`.
    pub(crate) fn add(&mut self, x: f64) {
        let t = self.hi + x;
        if self.hi.abs() >= x.abs() {
            self.lo += (self.hi - t) + x;
        } else {
            self.lo += (x - t) + self.hi;
        }
        self.hi = t;
    }
    /// The sum so far.
    pub(crate) fn value(&self) -> f64 {
        self.hi + self.lo
    }
}
