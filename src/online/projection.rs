//! Euclidean projection onto the probability simplex, by sorting.
//!
//! `Π_Δ(v) = argmin_{w ∈ Δ_K} ‖w − v‖₂` has the form `w_i = max(v_i − θ, 0)` with the unique
//! `θ` that makes `Σ w_i = 1` (KKT conditions of the projection). Sorting `v` in decreasing order,
//! `u_1 ≥ … ≥ u_K`, the support is the prefix `1..ρ` with
//! `ρ = max{j : u_j − (Σ_{i≤j} u_i − 1)/j > 0}` and `θ = (Σ_{i≤ρ} u_i − 1)/ρ`
//! (Held, Wolfe & Crowder 1974; Duchi, Shalev-Shwartz, Singer & Chandra 2008, Fig. 1; proof in
//! `proofs/online_gradient_descent.md`, Lemma P). Cost: O(K log K) time, one K-vector of scratch.
//!
//! Numerics: the projection is invariant under `v ↦ v + c·1`, so `v` is first shifted by its
//! maximum (the leading entries are then near 0 and `θ` is computed without cancellation against
//! a large common offset); the result is renormalised with a compensated sum so that it sums to 1
//! to within one rounding.
//!
//! ```
//! use apprentice::online::project_onto_simplex;
//! let mut v = vec![0.9, 0.6, -1.0];
//! project_onto_simplex(&mut v);
//! // θ = (0.9 + 0.6 − 1)/2 = 0.25: w = (0.65, 0.35, 0).
//! assert!((v[0] - 0.65).abs() < 1e-15 && (v[1] - 0.35).abs() < 1e-15 && v[2] == 0.0);
//! ```

use crate::numeric::Sum;

/// Projects `v` (finite entries, at least one) onto the probability simplex in place.
///
/// Allocates one scratch vector; [`project_onto_simplex_with`] reuses a caller's buffer.
pub fn project_onto_simplex(v: &mut [f64]) {
    let mut scratch = Vec::with_capacity(v.len());
    project_onto_simplex_with(v, &mut scratch);
}

/// [`project_onto_simplex`] with a reusable scratch buffer (resized to `v.len()`).
pub fn project_onto_simplex_with(v: &mut [f64], scratch: &mut Vec<f64>) {
    let k = v.len();
    if k == 0 {
        return;
    }
    debug_assert!(
        v.iter().all(|x| x.is_finite()),
        "projection of non-finite input"
    );
    let top = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    for x in v.iter_mut() {
        *x -= top;
    }
    scratch.clear();
    scratch.extend_from_slice(v);
    scratch.sort_unstable_by(|a, b| b.total_cmp(a));
    // The condition u_j − (S_j − 1)/j > 0 holds exactly on a prefix; taking the last index
    // where it holds (rather than stopping at the first failure) keeps the choice robust to
    // rounding. j = 1 always qualifies: u_1 − (u_1 − 1) = 1 > 0.
    let mut prefix = Sum::default();
    let mut theta = 0.0;
    for (j, &u) in scratch.iter().enumerate() {
        prefix.add(u);
        let t = (prefix.value() - 1.0) / (j + 1) as f64;
        if u - t > 0.0 {
            theta = t;
        }
    }
    let mut total = Sum::default();
    for x in v.iter_mut() {
        *x = (*x - theta).max(0.0);
        total.add(*x);
    }
    let total = total.value();
    if total > 0.0 && total != 1.0 {
        for x in v.iter_mut() {
            *x /= total;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_of_the_simplex_are_fixed() {
        let mut v = vec![0.2, 0.3, 0.5];
        project_onto_simplex(&mut v);
        assert!((v[0] - 0.2).abs() < 1e-16 && (v[1] - 0.3).abs() < 1e-16);
        assert!((v[2] - 0.5).abs() < 1e-16);
    }

    #[test]
    fn shift_invariance_and_vertices() {
        let mut a = vec![1e6 + 3.0, 1e6, 1e6 - 7.0];
        project_onto_simplex(&mut a);
        assert_eq!(a, vec![1.0, 0.0, 0.0]);
        let mut b = vec![5.0];
        project_onto_simplex(&mut b);
        assert_eq!(b, vec![1.0]);
        // Equal entries project to the uniform distribution.
        let mut c = vec![-4.0; 4];
        project_onto_simplex(&mut c);
        assert!(c.iter().all(|&x| (x - 0.25).abs() < 1e-16));
    }
}
