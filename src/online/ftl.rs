//! Follow-the-Leader: play the best decision for the losses seen so far.
//!
//! **Update.** `x_{t+1} = argmin_{x ∈ K} Σ_{s≤t} f_s(x)`, computed exactly on the cumulative
//! quadratic model (see [`Loss`]): for linear losses on the simplex the vertex of the smallest
//! cumulative loss, **ties to the lowest index** (so the learner is deterministic: `x_1 = e_0`);
//! on a box with linear losses each coordinate at the end its cumulative coefficient prefers
//! (lower end on a tie, so `x_1` is the lower corner); with curvature `A > 0`, the projection
//! `Π(−C/A)`, e.g. the running mean of the centres for `(α/2)‖x − z_t‖²`. A [`Loss::Gradient`] is
//! followed through its lower model (FTL on linearised losses when α = 0).
//!
//! **Guarantees** (docs/theory.md §3.2; `proofs/follow_the_leader.md`):
//! - *be-the-leader:* for any losses, `R_T ≤ Σ_t [f_t(x_t) − f_t(x_{t+1})]`;
//!   [`regret_bound`](OnlineLearner::regret_bound) returns this sum (exact up to rounding);
//! - *strongly convex:* if every f_t is α-strongly convex and G-Lipschitz on K,
//!   `R_T ≤ (2G²/α) Σ_{t≤T} 1/t ≤ (2G²/α)(1 + ln T)`; for `f_t = (α/2)(x − z_t)²` on [−1, 1] with
//!   `z_t ∈ {−1, 1}`, G = 2α and the bound is `8α(1 + ln T)`;
//! - *linear losses:* no sublinear guarantee. On `ℓ_1 = (½, 0)` then alternately `(0, 1)`,
//!   `(1, 0)` FTL pays 1 every round after the first and its regret is exactly T/2.
//!   DAgger with FTL (aggregation) on an aliased oscillator fails the same way (docs/theory.md §2.5, IL4).
//!
//! **Cost.** O(K) per round for linear losses on the simplex, O(K log K) with curvature (the
//! projection).
//!
//! ```
//! use apprentice::online::{FollowTheLeader, OnlineLearner};
//! let mut ftl = FollowTheLeader::new(2)?;
//! ftl.update(&[0.5, 0.0])?;
//! for t in 0..99 {
//!     ftl.update(if t % 2 == 0 { &[0.0, 1.0] } else { &[1.0, 0.0] })?;
//! }
//! assert_eq!(ftl.regret().regret, 50.0); // T/2 with T = 100
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::domain::Domain;
use super::learner::OnlineLearner;
use super::loss::Loss;
use super::regret::RegretTracker;
use crate::error::Result;
use crate::numeric::Sum;

/// Follow-the-Leader (module docs).
#[derive(Debug, Clone)]
pub struct FollowTheLeader {
    tracker: RegretTracker,
    x: Vec<f64>,
    next: Vec<f64>,
    scratch: Vec<f64>,
    be_the_leader: Sum,
}

impl FollowTheLeader {
    /// FTL on the simplex over `k ≥ 1` actions.
    pub fn new(k: usize) -> Result<Self> {
        FollowTheLeader::on(Domain::simplex(k)?)
    }

    /// FTL on any [`Domain`] (the simplex or a box).
    pub fn on(domain: Domain) -> Result<Self> {
        let tracker = RegretTracker::new(domain)?;
        let k = tracker.dim();
        let mut ftl = FollowTheLeader {
            tracker,
            x: vec![0.0; k],
            next: vec![0.0; k],
            scratch: Vec::with_capacity(k),
            be_the_leader: Sum::default(),
        };
        ftl.tracker.leader_with(&mut ftl.x, &mut ftl.scratch);
        Ok(ftl)
    }

    /// The be-the-leader bound `Σ_t [f_t(x_t) − f_t(x_{t+1})] ≥ R_T` (for [`Loss::Gradient`],
    /// on the lower models).
    fn bound_value(&self) -> f64 {
        self.be_the_leader.value()
    }

    /// The vertex currently played on the simplex with linear losses (the leader's index),
    /// `None` otherwise.
    pub fn leader_index(&self) -> Option<usize> {
        if self.tracker.domain().is_simplex() && self.tracker.cumulative_curvature() == 0.0 {
            self.x.iter().position(|&p| p == 1.0)
        } else {
            None
        }
    }
}

impl OnlineLearner for FollowTheLeader {
    fn name(&self) -> &'static str {
        "ftl"
    }

    fn play(&self) -> &[f64] {
        &self.x
    }

    fn update_with(&mut self, loss: Loss<'_>) -> Result<()> {
        self.tracker.check_loss(&loss)?;
        let paid = self.tracker.record_unchecked(&self.x, &loss);
        self.tracker.leader_with(&mut self.next, &mut self.scratch);
        let at_next = loss.model_value(&self.x, &self.next);
        self.be_the_leader.add(paid - at_next);
        std::mem::swap(&mut self.x, &mut self.next);
        Ok(())
    }

    fn tracker(&self) -> &RegretTracker {
        &self.tracker
    }

    fn regret_bound(&self) -> f64 {
        self.bound_value()
    }
}
