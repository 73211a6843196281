//! Cumulative loss, the best fixed decision in hindsight, and the regret.
//!
//! docs/theory.md §3: after T rounds, `R_T(u) = Σ_t f_t(x_t) − Σ_t f_t(u)` and the regret is
//! `max_{u ∈ K} R_T(u) = Σ_t f_t(x_t) − min_{u ∈ K} Σ_t f_t(u)`.
//!
//! A [`RegretTracker`] sums, with compensated (Neumaier) summation, the learner's losses
//! `f_t(x_t)` and the quadratic models `(α_t, c_t, κ_t)` of the losses (see [`Loss`]); the
//! cumulative model `F(u) = (A/2)‖u‖² + ⟨C, u⟩ + K₀`, `A = Σα_t`, `C = Σc_t`, `K₀ = Σκ_t`, is
//! minimised exactly over the domain:
//! - `A = 0` on the simplex (linear losses): the best vertex `e_i`, `i = argmin_i C_i`, ties to the
//!   lowest index (a linear function on Δ_K is minimised at a vertex);
//! - `A = 0` on a box: each coordinate at its lower end if `C_i ≥ 0`, else at its upper end;
//! - `A > 0`: `F(u) = (A/2)‖u + C/A‖² + const`, minimised at the Euclidean projection
//!   `Π(−C/A)`.
//!
//! One tracker is shared by every learner of this module (each owns one), and it is public so
//! that a caller with a learner of its own (e.g. an aggregating classifier) can track that
//! learner's regret the same way. Cost: O(K) per round; [`RegretTracker::regret`] O(K log K).

use super::domain::Domain;
use super::loss::Loss;
use crate::error::Result;
use crate::numeric::Sum;

/// The regret of a learner after some rounds.
#[derive(Debug, Clone, PartialEq)]
pub struct Regret {
    /// Rounds played, T.
    pub rounds: usize,
    /// The learner's cumulative loss `Σ_t f_t(x_t)` (on the simplex with linear losses: the
    /// expected loss of the played distributions).
    pub cumulative: f64,
    /// `min_{u ∈ K} Σ_t f_t(u)`: the loss of the best fixed decision in hindsight.
    pub best_fixed: f64,
    /// `Some(i)` when the best fixed decision is the vertex `e_i` of the simplex (cumulative
    /// curvature 0, i.e. linear losses); ties go to the lowest index.
    pub best_index: Option<usize>,
    /// The best fixed decision `u*`.
    pub best_point: Vec<f64>,
    /// `cumulative − best_fixed`, the regret `max_u R_T(u)`.
    pub regret: f64,
}

impl Regret {
    /// Average regret `regret / T` (docs/theory.md's γ_N); 0 before the first round.
    pub fn average(&self) -> f64 {
        if self.rounds == 0 {
            0.0
        } else {
            self.regret / self.rounds as f64
        }
    }
}

/// Tracks cumulative loss and regret against the best fixed decision (module docs).
///
/// ```
/// use apprentice::online::{Domain, Loss, RegretTracker};
/// let mut t = RegretTracker::new(Domain::simplex(2)?)?;
/// t.record(&[0.5, 0.5], &Loss::Linear(&[1.0, 0.0]))?;
/// t.record(&[1.0, 0.0], &Loss::Linear(&[1.0, 0.0]))?;
/// let r = t.regret();
/// // The learner paid 0.5 + 1 = 1.5; action 1 would have paid 0.
/// assert_eq!((r.cumulative, r.best_fixed, r.best_index, r.regret), (1.5, 0.0, Some(1), 1.5));
/// # Ok::<(), apprentice::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct RegretTracker {
    domain: Domain,
    rounds: usize,
    learner: Sum,
    curvature: Sum,
    linear: Vec<Sum>,
    constant: Sum,
}

impl RegretTracker {
    /// A tracker over `domain` (validated).
    pub fn new(domain: Domain) -> Result<Self> {
        domain.check()?;
        let k = domain.dim();
        Ok(RegretTracker {
            domain,
            rounds: 0,
            learner: Sum::default(),
            curvature: Sum::default(),
            linear: vec![Sum::default(); k],
            constant: Sum::default(),
        })
    }

    /// The decision set.
    pub fn domain(&self) -> &Domain {
        &self.domain
    }

    /// Its dimension.
    pub fn dim(&self) -> usize {
        self.linear.len()
    }

    /// Rounds recorded.
    pub fn rounds(&self) -> usize {
        self.rounds
    }

    /// `Σ_t f_t(x_t)`.
    pub fn cumulative_loss(&self) -> f64 {
        self.learner.value()
    }

    /// `C_i = Σ_t c_{t,i}`: for linear losses, the cumulative loss `L_{T,i}` of action `i`.
    pub fn cumulative_linear(&self, i: usize) -> f64 {
        self.linear[i].value()
    }

    /// The vector `C` (for linear losses, the cumulative losses `L_T` of the actions).
    pub fn cumulative_linear_losses(&self) -> Vec<f64> {
        self.linear.iter().map(Sum::value).collect()
    }

    /// `A = Σ_t α_t`, the curvature of the cumulative model (0 for linear losses).
    pub fn cumulative_curvature(&self) -> f64 {
        self.curvature.value()
    }

    /// Checks a loss for this tracker's dimension (finite, α ≥ 0): [`Loss::check`].
    pub fn check_loss(&self, loss: &Loss<'_>) -> Result<()> {
        loss.check(self.dim(), self.rounds + 1)
    }

    /// Records round `T + 1`: the learner played `played` (a point of the domain, checked to
    /// [`MEMBERSHIP_TOLERANCE`](super::domain::MEMBERSHIP_TOLERANCE)) and received `loss`.
    /// Returns `f(played)`. On error nothing is recorded.
    pub fn record(&mut self, played: &[f64], loss: &Loss<'_>) -> Result<f64> {
        self.domain.check_member(played, "played point")?;
        self.check_loss(loss)?;
        Ok(self.record_unchecked(played, loss))
    }

    /// [`record`](Self::record) for inputs the caller has already validated.
    pub(crate) fn record_unchecked(&mut self, played: &[f64], loss: &Loss<'_>) -> f64 {
        let value = loss.value_at_played(played);
        self.learner.add(value);
        let linear = &mut self.linear;
        let (a, kappa) = loss.model(played, |i, c| linear[i].add(c));
        if a != 0.0 {
            self.curvature.add(a);
        }
        if kappa != 0.0 {
            self.constant.add(kappa);
        }
        self.rounds += 1;
        value
    }

    /// The minimiser of the cumulative model over the domain (the leader, which
    /// Follow-the-Leader plays next), written into `out`; returns `Some(i)` when it is the
    /// vertex `e_i` of the simplex chosen by the linear rule (ties → lowest index).
    pub fn leader(&self, out: &mut [f64]) -> Option<usize> {
        let mut scratch = Vec::new();
        self.leader_with(out, &mut scratch)
    }

    pub(crate) fn leader_with(&self, out: &mut [f64], scratch: &mut Vec<f64>) -> Option<usize> {
        let a = self.curvature.value();
        if a > 0.0 {
            for (o, c) in out.iter_mut().zip(&self.linear) {
                *o = -c.value() / a;
            }
            self.domain.project_with(out, scratch);
            return None;
        }
        match &self.domain {
            Domain::Simplex(_) => {
                let mut best = 0;
                let mut best_v = self.linear[0].value();
                for (i, c) in self.linear.iter().enumerate().skip(1) {
                    let v = c.value();
                    if v < best_v {
                        best = i;
                        best_v = v;
                    }
                }
                out.fill(0.0);
                out[best] = 1.0;
                Some(best)
            }
            Domain::Box { lower, upper } => {
                for (i, o) in out.iter_mut().enumerate() {
                    *o = if self.linear[i].value() >= 0.0 {
                        lower[i]
                    } else {
                        upper[i]
                    };
                }
                None
            }
        }
    }

    /// The cumulative model `F(u) = Σ_t q_t(u)` at `u` (equal to `Σ_t f_t(u)` for linear and
    /// quadratic losses).
    pub fn cumulative_model_at(&self, u: &[f64]) -> f64 {
        let a = self.curvature.value();
        let mut lin = Sum::default();
        let mut sq = 0.0;
        for (c, &x) in self.linear.iter().zip(u) {
            lin.add(c.value() * x);
            sq += x * x;
        }
        if a != 0.0 {
            lin.add(0.5 * a * sq);
        }
        lin.add(self.constant.value());
        lin.value()
    }

    /// The regret so far (module docs).
    pub fn regret(&self) -> Regret {
        let mut best_point = vec![0.0; self.dim()];
        let best_index = self.leader(&mut best_point);
        let best_fixed = match best_index {
            Some(i) => self.linear[i].value() + self.constant.value(),
            None => self.cumulative_model_at(&best_point),
        };
        let cumulative = self.learner.value();
        Regret {
            rounds: self.rounds,
            cumulative,
            best_fixed,
            best_index,
            best_point,
            regret: cumulative - best_fixed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compensated_sum_keeps_small_terms() {
        let mut s = Sum::default();
        s.add(1.0);
        for _ in 0..1000 {
            s.add(1e-17);
        }
        assert!((s.value() - (1.0 + 1e-14)).abs() < 1e-16);
    }

    #[test]
    fn quadratic_best_fixed_is_the_projected_mean() {
        let mut t = RegretTracker::new(Domain::interval(-1.0, 1.0).unwrap()).unwrap();
        for z in [1.0, -1.0, 1.0] {
            t.record(
                &[0.0],
                &Loss::Quadratic {
                    curvature: 2.0,
                    center: &[z],
                },
            )
            .unwrap();
        }
        let r = t.regret();
        // Σ (x − z)² is minimised at the mean 1/3: 2(2/3)² + (4/3)² = 8/3; the learner paid 3.
        assert!((r.best_point[0] - 1.0 / 3.0).abs() < 1e-15);
        assert!((r.best_fixed - 8.0 / 3.0).abs() < 1e-14);
        assert!((r.regret - 1.0 / 3.0).abs() < 1e-14);
    }

    #[test]
    fn record_rejects_bad_points_and_leaves_state() {
        let mut t = RegretTracker::new(Domain::simplex(2).unwrap()).unwrap();
        assert!(t.record(&[0.7, 0.7], &Loss::Linear(&[0.0, 1.0])).is_err());
        assert!(t
            .record(&[0.5, 0.5], &Loss::Linear(&[0.0, f64::NAN]))
            .is_err());
        assert!(t.record(&[0.5, 0.5], &Loss::Linear(&[0.0])).is_err());
        assert_eq!(t.rounds(), 0);
        assert_eq!(t.cumulative_loss(), 0.0);
    }
}
