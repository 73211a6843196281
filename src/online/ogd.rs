//! Projected online gradient descent (Zinkevich 2003; Hazan, Agarwal & Kale 2007).
//!
//! **Update.** `x_1` = the domain's centre (uniform distribution on the simplex);
//! `x_{t+1} = Π_K(x_t − η_t g_t)` with `g_t` the gradient of f_t at `x_t` (ℓ_t for a linear
//! loss, `α(x_t − z)` for a quadratic, the given subgradient for [`Loss::Gradient`]) and `Π_K`
//! the Euclidean projection (sort-based on the simplex, clamping on a box).
//!
//! **Step sizes and bounds** (docs/theory.md §3.4; `proofs/online_gradient_descent.md`; D = diameter of
//! K, `‖g_t‖₂ ≤ G`):
//!
//! | [`StepSize`] | η_t | regret after T rounds |
//! |---|---|---|
//! | `Zinkevich { lipschitz: G }` | `D/(G√t)` | `≤ D²/(2η_T) + Σ_t η_t‖g_t‖²/2 ≤ (3/2)GD√T` |
//! | `Constant(η)` ([`OnlineGradientDescent::tuned`]: η = D/(G√T)) | η | `≤ D²/(2η) + Σ_t η‖g_t‖²/2 ≤ GD√T` at T |
//! | `StronglyConvex { modulus: λ }` | `1/(λt)` | `≤ Σ_t ‖g_t‖²/(2λt) ≤ (G²/(2λ))(1 + ln T)` |
//!
//! [`regret_bound`](OnlineLearner::regret_bound) returns the middle (data-dependent) forms. The
//! strongly convex rate requires every loss to be λ-strongly convex: a linear loss, or a
//! quadratic/gradient loss with curvature < λ, is rejected.
//!
//! **Simplex gradients.** On Δ_K the component of g along 𝟙 neither moves the iterate
//! (`Π_Δ(v + c𝟙) = Π_Δ(v)`) nor changes `⟨g, x − u⟩` (both points sum to 1), so every norm
//! above is that of the *centred* gradient `g − ḡ𝟙`, and G may bound that: for linear losses in
//! `[0, 1]^K`, `‖ℓ − ℓ̄𝟙‖₂ ≤ √K/2`. A declared G is checked every round (to a relative 1e−12);
//! a gradient above it is an error.
//!
//! **Cost.** O(K log K) per round on the simplex, O(K) on a box.
//!
//! ```
//! use apprentice::online::{Domain, Loss, OnlineGradientDescent, OnlineLearner};
//! // |x − z_t| on [−1, 1] with z_t = ±1 alternating: G = 1, D = 2.
//! let t = 1000;
//! let mut ogd = OnlineGradientDescent::convex(Domain::interval(-1.0, 1.0)?, 1.0)?;
//! let mut true_loss = 0.0;
//! for s in 0..t {
//!     let z = if s % 2 == 0 { 1.0 } else { -1.0 };
//!     let x = ogd.play()[0];
//!     let g = if x > z { 1.0 } else { -1.0 };
//!     true_loss += (x - z).abs();
//!     ogd.update_with(Loss::Gradient { value: (x - z).abs(), gradient: &[g], curvature: 0.0 })?;
//! }
//! // Every u ∈ [−1, 1] pays Σ|u − z_t| = T: the regret is true_loss − T.
//! assert!(true_loss - t as f64 <= 1.5 * 2.0 * (t as f64).sqrt());
//! # Ok::<(), apprentice::Error>(())
//! ```

use super::domain::Domain;
use super::learner::OnlineLearner;
use super::loss::Loss;
use super::regret::RegretTracker;
use crate::error::{Error, Result};
use crate::numeric::Sum;

/// Relative slack on a declared Lipschitz bound G.
const LIPSCHITZ_TOLERANCE: f64 = 1e-12;

/// Step-size rule of [`OnlineGradientDescent`] (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepSize {
    /// η_t = D/(G√t); the gradients are checked against G.
    Zinkevich {
        /// G > 0.
        lipschitz: f64,
    },
    /// A constant η > 0.
    Constant(f64),
    /// η_t = 1/(λt) for λ-strongly convex losses.
    StronglyConvex {
        /// λ > 0.
        modulus: f64,
    },
}

/// Projected online gradient descent (module docs).
#[derive(Debug, Clone)]
pub struct OnlineGradientDescent {
    step: StepSize,
    lipschitz: Option<f64>,
    diameter: f64,
    tracker: RegretTracker,
    x: Vec<f64>,
    g: Vec<f64>,
    scratch: Vec<f64>,
    /// Σ_t η_t ‖g_t‖² (centred on the simplex).
    step_sq: Sum,
    last_eta: f64,
}

impl OnlineGradientDescent {
    /// OGD on `domain` with the given step-size rule.
    pub fn new(domain: Domain, step: StepSize) -> Result<Self> {
        let (name, value) = match step {
            StepSize::Zinkevich { lipschitz } => ("lipschitz", lipschitz),
            StepSize::Constant(eta) => ("eta", eta),
            StepSize::StronglyConvex { modulus } => ("modulus", modulus),
        };
        if !(value.is_finite() && value > 0.0) {
            return Err(Error::setting(
                name,
                format!("must be a finite number > 0, got {value}"),
            ));
        }
        let tracker = RegretTracker::new(domain)?;
        let k = tracker.dim();
        let x = tracker.domain().center();
        Ok(OnlineGradientDescent {
            step,
            lipschitz: match step {
                StepSize::Zinkevich { lipschitz } => Some(lipschitz),
                _ => None,
            },
            diameter: tracker.domain().diameter(),
            tracker,
            x,
            g: vec![0.0; k],
            scratch: Vec::with_capacity(k),
            step_sq: Sum::default(),
            last_eta: 0.0,
        })
    }

    /// Zinkevich's η_t = D/(G√t) for G-Lipschitz convex losses.
    pub fn convex(domain: Domain, lipschitz: f64) -> Result<Self> {
        OnlineGradientDescent::new(domain, StepSize::Zinkevich { lipschitz })
    }

    /// Constant η = D/(G√T) for a known horizon T (regret ≤ GD√T at T); gradients are checked
    /// against G.
    pub fn tuned(domain: Domain, lipschitz: f64, horizon: usize) -> Result<Self> {
        if horizon == 0 {
            return Err(Error::setting("horizon", "must be at least 1"));
        }
        if !(lipschitz.is_finite() && lipschitz > 0.0) {
            return Err(Error::setting(
                "lipschitz",
                format!("must be a finite number > 0, got {lipschitz}"),
            ));
        }
        domain.check()?;
        let d = domain.diameter();
        let eta = if d > 0.0 {
            d / (lipschitz * (horizon as f64).sqrt())
        } else {
            1.0 // a single point: the step is irrelevant
        };
        OnlineGradientDescent::new(domain, StepSize::Constant(eta))?.with_lipschitz(lipschitz)
    }

    /// η_t = 1/(λt) for λ-strongly convex losses (Hazan, Agarwal & Kale 2007).
    pub fn strongly_convex(domain: Domain, modulus: f64) -> Result<Self> {
        OnlineGradientDescent::new(domain, StepSize::StronglyConvex { modulus })
    }

    /// Declares a Lipschitz bound G, checked on every gradient (centred on the simplex).
    pub fn with_lipschitz(mut self, lipschitz: f64) -> Result<Self> {
        if !(lipschitz.is_finite() && lipschitz > 0.0) {
            return Err(Error::setting(
                "lipschitz",
                format!("must be a finite number > 0, got {lipschitz}"),
            ));
        }
        self.lipschitz = Some(lipschitz);
        Ok(self)
    }

    /// The step-size rule.
    pub fn step(&self) -> StepSize {
        self.step
    }

    /// η_t for round t ≥ 1.
    pub fn step_size(&self, t: usize) -> f64 {
        let t = t.max(1) as f64;
        match self.step {
            StepSize::Zinkevich { lipschitz } => self.diameter / (lipschitz * t.sqrt()),
            StepSize::Constant(eta) => eta,
            StepSize::StronglyConvex { modulus } => 1.0 / (modulus * t),
        }
    }

    /// The proven regret bound so far in data-dependent form (module docs):
    /// `D²/(2η_T) + Σ_t η_t‖g_t‖²/2` (convex rates), `Σ_t η_t‖g_t‖²/2` (strongly convex).
    fn bound_value(&self) -> f64 {
        let sum = 0.5 * self.step_sq.value();
        match self.step {
            StepSize::StronglyConvex { .. } => sum,
            _ => {
                if self.tracker.rounds() == 0 || self.diameter == 0.0 {
                    sum
                } else {
                    self.diameter * self.diameter / (2.0 * self.last_eta) + sum
                }
            }
        }
    }
}

impl OnlineLearner for OnlineGradientDescent {
    fn name(&self) -> &'static str {
        "ogd"
    }

    fn play(&self) -> &[f64] {
        &self.x
    }

    fn update_with(&mut self, loss: Loss<'_>) -> Result<()> {
        let round = self.tracker.rounds() + 1;
        self.tracker.check_loss(&loss)?;
        if let StepSize::StronglyConvex { modulus } = self.step {
            if loss.curvature() < modulus {
                return Err(Error::setting(
                    "loss",
                    format!(
                        "round {round}: the strongly convex step 1/(λt) needs λ-strongly convex \
                         losses (λ = {modulus}), got a {} loss with curvature {}",
                        loss.kind(),
                        loss.curvature()
                    ),
                ));
            }
        }
        loss.gradient_at_played(&self.x, &mut self.g);
        if self.tracker.domain().is_simplex() {
            let mean = self.g.iter().sum::<f64>() / self.g.len() as f64;
            for v in &mut self.g {
                *v -= mean;
            }
        }
        let norm_sq: f64 = self.g.iter().map(|v| v * v).sum();
        if !norm_sq.is_finite() {
            return Err(Error::NonFinite {
                context: format!("OGD gradient, round {round}"),
            });
        }
        if let Some(lip) = self.lipschitz {
            if norm_sq.sqrt() > lip * (1.0 + LIPSCHITZ_TOLERANCE) {
                return Err(Error::setting(
                    "loss",
                    format!(
                        "round {round}: gradient norm {} exceeds the declared Lipschitz bound {lip}{}",
                        norm_sq.sqrt(),
                        if self.tracker.domain().is_simplex() { " (centred gradient)" } else { "" }
                    ),
                ));
            }
        }
        self.tracker.record_unchecked(&self.x, &loss);
        let eta = self.step_size(round);
        self.last_eta = eta;
        self.step_sq.add(eta * norm_sq);
        for (x, g) in self.x.iter_mut().zip(&self.g) {
            *x -= eta * g;
        }
        self.tracker
            .domain()
            .project_with(&mut self.x, &mut self.scratch);
        Ok(())
    }

    fn tracker(&self) -> &RegretTracker {
        &self.tracker
    }

    fn regret_bound(&self) -> f64 {
        self.bound_value()
    }
}
