//! Follow-the-Regularised-Leader on the simplex (Shalev-Shwartz 2012, §2.3, Thm 2.11).
//!
//! **Update.** `w_t = argmin_{w ∈ Δ_K} R(w) + Σ_{s<t} f_s(w)` with
//! - [`Regulariser::Entropic`]: `R(w) = (1/η) Σ_i w_i ln w_i`. With linear losses
//!   `w_t(i) ∝ exp(−η L_{t−1,i})`: exactly [`Hedge`](super::Hedge) with a fixed η (same log-space
//!   computation). Linear losses only.
//! - [`Regulariser::Euclidean`]: `R(w) = (1/(2η))‖w‖₂²`. On the cumulative model
//!   `(A/2)‖w‖² + ⟨C, w⟩` this is `w_t = Π_Δ(−C/(1/η + A))`, the sort-based projection
//!   (`Π_Δ(−ηL)` for linear losses). Accepts every [`Loss`] (a [`Loss::Gradient`] through its
//!   lower model).
//!
//! **Bound** (docs/theory.md §3.3; `proofs/ftrl.md`). If R is σ-strongly convex w.r.t. a norm ‖·‖ and each
//! f_t is convex and G_t-Lipschitz w.r.t. ‖·‖ on Δ_K (for linear losses G_t = ‖z_t‖_*), then for
//! every u ∈ Δ_K, `R_T(u) ≤ R(u) − min_w R(w) + (1/σ) Σ_t G_t²`. Concretely:
//! - entropic: σ = 1/η w.r.t. ‖·‖₁ (Pinsker), `R(u) − min R ≤ ln K/η`, so
//!   `R_T ≤ ln K/η + η Σ_t ‖z_t‖_∞²` (≤ ln K/η + ηT on `[0, 1]` losses; looser than Hedge's /8 form);
//! - Euclidean: σ = 1/η w.r.t. ‖·‖₂, `R(u) − min R ≤ (1 − 1/K)/(2η)`, so
//!   `R_T ≤ (1 − 1/K)/(2η) + η Σ_t G_t²`, with `G_t² = max_i ‖α_t e_i + c_t‖₂²` for the model
//!   `(α_t, c_t)` (= ‖z_t‖₂² for linear losses; the gradient norm is convex, so its maximum over
//!   Δ_K is at a vertex).
//!
//! [`regret_bound`](OnlineLearner::regret_bound) returns these data-dependent forms.
//! **Cost.** O(K) (entropic) or O(K log K) (Euclidean) per round.
//!
//! ```
//! use apprentice::online::{Ftrl, OnlineLearner};
//! let (k, t) = (3, 500);
//! let eta = ((1.0 - 1.0 / k as f64) / (2.0 * (t * k) as f64)).sqrt();
//! let mut ftrl = Ftrl::euclidean(k, eta)?;
//! for s in 0..t {
//!     let loss = [(s % 2) as f64, 1.0 - (s % 2) as f64, 0.5];
//!     ftrl.update(&loss)?;
//! }
//! let r = ftrl.regret();
//! // ‖z_t‖₂² ≤ K: the bound is ≤ 2√((1 − 1/K)TK/2) = √(2(1 − 1/K)TK).
//! assert!(r.regret <= ftrl.regret_bound() + 1e-9);
//! assert!(ftrl.regret_bound() <= (2.0 * (1.0 - 1.0 / k as f64) * (t * k) as f64).sqrt() + 1e-9);
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::domain::Domain;
use super::hedge::gibbs;
use super::learner::OnlineLearner;
use super::loss::Loss;
use super::regret::RegretTracker;
use crate::error::{Error, Result};
use crate::numeric::Sum;

/// The regulariser of [`Ftrl`] and its scale η > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Regulariser {
    /// `(1/η) Σ w_i ln w_i` (FTRL = Hedge).
    Entropic {
        /// η > 0.
        eta: f64,
    },
    /// `(1/(2η)) ‖w‖₂²` (FTRL = lazy projected gradient descent).
    Euclidean {
        /// η > 0.
        eta: f64,
    },
}

impl Regulariser {
    /// η.
    pub fn eta(&self) -> f64 {
        match *self {
            Regulariser::Entropic { eta } | Regulariser::Euclidean { eta } => eta,
        }
    }
}

/// Follow-the-Regularised-Leader on Δ_K (module docs).
#[derive(Debug, Clone)]
pub struct Ftrl {
    regulariser: Regulariser,
    tracker: RegretTracker,
    w: Vec<f64>,
    scratch: Vec<f64>,
    /// Σ_t G_t² (dual norms of the losses).
    dual_sq: Sum,
}

impl Ftrl {
    /// FTRL over `k ≥ 1` actions.
    pub fn new(k: usize, regulariser: Regulariser) -> Result<Self> {
        let eta = regulariser.eta();
        if !(eta.is_finite() && eta > 0.0) {
            return Err(Error::setting(
                "eta",
                format!("must be a finite number > 0, got {eta}"),
            ));
        }
        let tracker = RegretTracker::new(Domain::simplex(k)?)?;
        Ok(Ftrl {
            regulariser,
            tracker,
            w: vec![1.0 / k as f64; k],
            scratch: Vec::with_capacity(k),
            dual_sq: Sum::default(),
        })
    }

    /// Entropic FTRL (= Hedge with constant η).
    pub fn entropic(k: usize, eta: f64) -> Result<Self> {
        Ftrl::new(k, Regulariser::Entropic { eta })
    }

    /// Euclidean FTRL.
    pub fn euclidean(k: usize, eta: f64) -> Result<Self> {
        Ftrl::new(k, Regulariser::Euclidean { eta })
    }

    /// The regulariser.
    pub fn regulariser(&self) -> Regulariser {
        self.regulariser
    }

    /// Shalev-Shwartz's Thm 2.11 bound in data-dependent form (module docs).
    fn bound_value(&self) -> f64 {
        let k = self.tracker.dim() as f64;
        match self.regulariser {
            Regulariser::Entropic { eta } => k.ln() / eta + eta * self.dual_sq.value(),
            Regulariser::Euclidean { eta } => {
                (1.0 - 1.0 / k) / (2.0 * eta) + eta * self.dual_sq.value()
            }
        }
    }
}

impl OnlineLearner for Ftrl {
    fn name(&self) -> &'static str {
        match self.regulariser {
            Regulariser::Entropic { .. } => "ftrl-entropic",
            Regulariser::Euclidean { .. } => "ftrl-euclidean",
        }
    }

    fn play(&self) -> &[f64] {
        &self.w
    }

    fn update_with(&mut self, loss: Loss<'_>) -> Result<()> {
        let round = self.tracker.rounds() + 1;
        self.tracker.check_loss(&loss)?;
        match self.regulariser {
            Regulariser::Entropic { eta } => {
                let Loss::Linear(l) = loss else {
                    return Err(Error::Unsupported(format!(
                        "entropic FTRL takes linear losses only, got a {} loss (round {round})",
                        loss.kind()
                    )));
                };
                let sup = l.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                self.tracker.record_unchecked(&self.w, &loss);
                self.dual_sq.add(sup * sup);
                let tr = &self.tracker;
                gibbs(
                    eta,
                    (0..tr.dim()).map(|i| tr.cumulative_linear(i)),
                    &mut self.w,
                );
            }
            Regulariser::Euclidean { eta } => {
                // G_t² = ‖c‖² + α² + 2α max_i c_i for the model (α, c) at the played point.
                let mut c_sq = 0.0;
                let mut c_max = f64::NEG_INFINITY;
                let (alpha, _) = loss.model(&self.w, |_, c| {
                    c_sq += c * c;
                    c_max = c_max.max(c);
                });
                let g_sq = if alpha > 0.0 {
                    c_sq + alpha * alpha + 2.0 * alpha * c_max
                } else {
                    c_sq
                };
                self.tracker.record_unchecked(&self.w, &loss);
                self.dual_sq.add(g_sq);
                let scale = 1.0 / eta + self.tracker.cumulative_curvature();
                for (i, x) in self.w.iter_mut().enumerate() {
                    *x = -self.tracker.cumulative_linear(i) / scale;
                }
                self.tracker
                    .domain()
                    .project_with(&mut self.w, &mut self.scratch);
            }
        }
        Ok(())
    }

    fn tracker(&self) -> &RegretTracker {
        &self.tracker
    }

    fn regret_bound(&self) -> f64 {
        self.bound_value()
    }
}
