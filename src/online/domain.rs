//! Decision sets of the online learners: the probability simplex Δ_K and axis-aligned boxes.
//!
//! The simplex is the decision set of every learner over K actions (a distribution is played each
//! round). Boxes exist for the one-dimensional test families of docs/theory.md §3.2 and §3.4
//! (`x ∈ [−1, 1]`) and for learners of real-valued parameters; only [`FollowTheLeader`] and
//! [`OnlineGradientDescent`] accept them.
//!
//! [`FollowTheLeader`]: super::FollowTheLeader
//! [`OnlineGradientDescent`]: super::OnlineGradientDescent

use super::projection::project_onto_simplex_with;
use crate::error::{Error, Result};

/// A compact convex decision set.
#[derive(Debug, Clone, PartialEq)]
pub enum Domain {
    /// The probability simplex `Δ_K = {w ∈ R^K : w ≥ 0, Σ w_i = 1}` over `K ≥ 1` actions.
    Simplex(usize),
    /// The box `Π_i [lower_i, upper_i]`, finite bounds with `lower_i ≤ upper_i`, dimension ≥ 1.
    Box {
        /// Lower corner.
        lower: Vec<f64>,
        /// Upper corner.
        upper: Vec<f64>,
    },
}

/// Slack allowed when checking that a caller's point lies in the domain (absolute, on entries
/// and on the simplex's sum). Learners' own iterates satisfy the constraints to rounding.
pub const MEMBERSHIP_TOLERANCE: f64 = 1e-9;

impl Domain {
    /// The simplex over `k ≥ 1` actions.
    pub fn simplex(k: usize) -> Result<Domain> {
        let d = Domain::Simplex(k);
        d.check()?;
        Ok(d)
    }

    /// The interval `[lower, upper]` (a one-dimensional box).
    pub fn interval(lower: f64, upper: f64) -> Result<Domain> {
        Domain::hyperbox(vec![lower], vec![upper])
    }

    /// The box `Π_i [lower_i, upper_i]`.
    pub fn hyperbox(lower: Vec<f64>, upper: Vec<f64>) -> Result<Domain> {
        let d = Domain::Box { lower, upper };
        d.check()?;
        Ok(d)
    }

    /// Validates the domain (the variants' fields are public, so learners call this).
    pub fn check(&self) -> Result<()> {
        match self {
            Domain::Simplex(0) => Err(Error::setting(
                "domain",
                "the simplex needs at least one action (K ≥ 1)",
            )),
            Domain::Simplex(_) => Ok(()),
            Domain::Box { lower, upper } => {
                if lower.is_empty() {
                    return Err(Error::setting("domain", "a box needs dimension ≥ 1"));
                }
                if lower.len() != upper.len() {
                    return Err(Error::setting(
                        "domain",
                        format!(
                            "box corners have lengths {} and {}",
                            lower.len(),
                            upper.len()
                        ),
                    ));
                }
                for (i, (&lo, &hi)) in lower.iter().zip(upper).enumerate() {
                    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                        return Err(Error::setting(
                            "domain",
                            format!("box side {i} is [{lo}, {hi}]: need finite lower ≤ upper"),
                        ));
                    }
                }
                Ok(())
            }
        }
    }

    /// Dimension of the ambient space (K for the simplex).
    pub fn dim(&self) -> usize {
        match self {
            Domain::Simplex(k) => *k,
            Domain::Box { lower, .. } => lower.len(),
        }
    }

    /// Whether this is the simplex.
    pub fn is_simplex(&self) -> bool {
        matches!(self, Domain::Simplex(_))
    }

    /// Euclidean diameter `D = max ‖x − y‖₂`: √2 for Δ_K with K ≥ 2 (two vertices), 0 for Δ_1,
    /// `‖upper − lower‖₂` for a box.
    pub fn diameter(&self) -> f64 {
        match self {
            Domain::Simplex(k) => {
                if *k >= 2 {
                    std::f64::consts::SQRT_2
                } else {
                    0.0
                }
            }
            Domain::Box { lower, upper } => lower
                .iter()
                .zip(upper)
                .map(|(l, u)| (u - l) * (u - l))
                .sum::<f64>()
                .sqrt(),
        }
    }

    /// The default starting point: the uniform distribution, or the box's centre.
    pub fn center(&self) -> Vec<f64> {
        match self {
            Domain::Simplex(k) => vec![1.0 / *k as f64; *k],
            Domain::Box { lower, upper } => lower
                .iter()
                .zip(upper)
                .map(|(l, u)| 0.5 * (l + u))
                .collect(),
        }
    }

    /// Euclidean projection onto the domain, in place (`v` finite, of length [`dim`](Self::dim)).
    /// Simplex: the sort-based algorithm of [`project_onto_simplex`](super::project_onto_simplex);
    /// box: clamping each coordinate.
    pub fn project(&self, v: &mut [f64]) {
        let mut scratch = Vec::new();
        self.project_with(v, &mut scratch);
    }

    pub(crate) fn project_with(&self, v: &mut [f64], scratch: &mut Vec<f64>) {
        match self {
            Domain::Simplex(_) => project_onto_simplex_with(v, scratch),
            Domain::Box { lower, upper } => {
                for ((x, &l), &u) in v.iter_mut().zip(lower).zip(upper) {
                    *x = x.clamp(l, u);
                }
            }
        }
    }

    /// Checks that `x` is a point of the domain to within [`MEMBERSHIP_TOLERANCE`]; `what` names
    /// the point in the error.
    pub fn check_member(&self, x: &[f64], what: &'static str) -> Result<()> {
        if x.len() != self.dim() {
            return Err(Error::setting(
                what,
                format!(
                    "has length {}, the domain has dimension {}",
                    x.len(),
                    self.dim()
                ),
            ));
        }
        crate::error::ensure_finite(x, what)?;
        let tol = MEMBERSHIP_TOLERANCE;
        match self {
            Domain::Simplex(_) => {
                if let Some(i) = x.iter().position(|&p| p < -tol) {
                    return Err(Error::setting(
                        what,
                        format!("entry {i} is {}, not a probability", x[i]),
                    ));
                }
                let s: f64 = x.iter().sum();
                if (s - 1.0).abs() > tol {
                    return Err(Error::setting(
                        what,
                        format!("sums to {s}, not 1 (tolerance {tol:e})"),
                    ));
                }
            }
            Domain::Box { lower, upper } => {
                for (i, ((&v, &l), &u)) in x.iter().zip(lower).zip(upper).enumerate() {
                    if v < l - tol || v > u + tol {
                        return Err(Error::setting(
                            what,
                            format!("entry {i} is {v}, outside [{l}, {u}]"),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_domains_are_rejected() {
        assert!(Domain::simplex(0).is_err());
        assert!(Domain::interval(1.0, -1.0).is_err());
        assert!(Domain::interval(f64::NAN, 1.0).is_err());
        assert!(Domain::hyperbox(vec![], vec![]).is_err());
        assert!(Domain::hyperbox(vec![0.0], vec![1.0, 2.0]).is_err());
    }

    #[test]
    fn diameters_and_centres() {
        assert_eq!(Domain::simplex(1).unwrap().diameter(), 0.0);
        assert_eq!(Domain::simplex(5).unwrap().diameter(), 2f64.sqrt());
        let b = Domain::interval(-1.0, 1.0).unwrap();
        assert_eq!(b.diameter(), 2.0);
        assert_eq!(b.center(), vec![0.0]);
        let mut v = vec![3.0];
        b.project(&mut v);
        assert_eq!(v, vec![1.0]);
    }
}
