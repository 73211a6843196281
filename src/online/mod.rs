//! No-regret online learners over a finite decision set (docs/theory.md §3): what DAgger, AggreVaTe and
//! MWAL rely on.
//!
//! **Protocol.** Each round t = 1, 2, …, the learner [`play`](OnlineLearner::play)s a decision
//! `x_t` (a distribution over K actions, or a point of a box), then receives the round's loss
//! `f_t` through [`update`](OnlineLearner::update) (a linear loss vector `ℓ_t`, paying
//! `⟨ℓ_t, x_t⟩`) or [`update_with`](OnlineLearner::update_with) (any [`Loss`]: linear,
//! quadratic, or convex given by its gradient). Every learner owns a [`RegretTracker`] that sums
//! its losses and finds the best fixed decision in hindsight exactly, so
//! [`regret`](OnlineLearner::regret) is `Σ_t f_t(x_t) − min_u Σ_t f_t(u)`, and
//! [`regret_bound`](OnlineLearner::regret_bound) is the theorem's bound evaluated on the data
//! seen (a caller can assert `regret ≤ bound` directly).
//!
//! | learner | decision set | losses | regret bound | proof |
//! |---|---|---|---|---|
//! | [`Hedge`] (η, tuned, anytime, doubling) | Δ_K | linear in [0, B] | `B√((T/2) ln K)` tuned | `proofs/hedge.md` |
//! | [`MultiplicativeWeights`] (β) | Δ_K | linear in [0, 1] | `(ln(1/β)L* + ln K)/(1−β) − L*` | `proofs/multiplicative_weights.md` |
//! | [`FollowTheLeader`] | Δ_K or box | any | `(2G²/α)(1 + ln T)` if α-strongly convex; linear T/2 failure | `proofs/follow_the_leader.md` |
//! | [`Ftrl`] (entropic, Euclidean) | Δ_K | linear (entropic); any (Euclidean) | `R(u) − min R + (1/σ)Σ‖z_t‖_*²` | `proofs/ftrl.md` |
//! | [`OnlineGradientDescent`] | Δ_K or box | any, ‖g‖ ≤ G | `(3/2)GD√T`; `(G²/2λ)(1 + ln T)` | `proofs/online_gradient_descent.md` |
//!
//! All learners are deterministic (ties → lowest index), compute weights in log space with the
//! extreme subtracted, reject non-finite or out-of-range losses with a typed [`Error`] (leaving
//! their state unchanged), and validate their settings at construction (η > 0, β ∈ (0, 1),
//! K ≥ 1, horizons ≥ 1, G, λ > 0).
//!
//! For DAgger-style use with one learner per observation, build them through
//! [`LearnerSpec::build`] (a `Box<dyn OnlineLearner>` each) and sum their regrets: the best
//! policy in hindsight decomposes over observations, so the total regret is the sum.
//!
//! ```
//! use apprentice::online::{HedgeRate, LearnerSpec, OnlineLearner};
//! let specs = [LearnerSpec::FollowTheLeader, LearnerSpec::Hedge(HedgeRate::Anytime)];
//! let mut learners: Vec<_> = specs
//!     .iter()
//!     .map(|spec| spec.build(2))
//!     .collect::<Result<_, _>>()?;
//! for learner in &mut learners {
//!     learner.update(&[0.5, 0.0])?;
//!     for t in 0..1000 {
//!         learner.update(if t % 2 == 0 { &[0.0, 1.0] } else { &[1.0, 0.0] })?;
//!     }
//! }
//! let (ftl, hedge) = (learners[0].regret(), learners[1].regret());
//! assert!(ftl.average() > 0.49 && hedge.average() < 0.05);
//! # Ok::<(), apprentice::Error>(())
//! ```

pub mod domain;
pub mod ftl;
pub mod ftrl;
pub mod hedge;
pub mod loss;
pub mod multiplicative_weights;
pub mod ogd;
pub mod projection;
pub mod regret;

pub use domain::Domain;
pub use ftl::FollowTheLeader;
pub use ftrl::{Ftrl, Regulariser};
pub use hedge::{Hedge, HedgeRate, LOSS_RANGE_TOLERANCE};
pub use loss::Loss;
pub use multiplicative_weights::MultiplicativeWeights;
pub use ogd::{OnlineGradientDescent, StepSize};
pub use projection::{project_onto_simplex, project_onto_simplex_with};
pub use regret::{Regret, RegretTracker};

use crate::error::{Error, Result};

/// An online learner: play, receive a loss, repeat (module docs).
pub trait OnlineLearner: std::fmt::Debug {
    /// Short name ("ftl", "hedge", "ogd", …).
    fn name(&self) -> &'static str;

    /// The decision for the current round: a distribution on Δ_K, or a point of the box.
    fn play(&self) -> &[f64];

    /// Receives the current round's loss, pays `f(play())`, and moves to the next round. On
    /// error (wrong length, non-finite, out of the learner's range, unsupported kind) nothing
    /// changes.
    fn update_with(&mut self, loss: Loss<'_>) -> Result<()>;

    /// [`update_with`](Self::update_with) for a linear loss vector `ℓ_t` (pays `⟨ℓ_t, x_t⟩`).
    fn update(&mut self, loss: &[f64]) -> Result<()> {
        self.update_with(Loss::Linear(loss))
    }

    /// The tracker of losses and regret.
    fn tracker(&self) -> &RegretTracker;

    /// The proven bound on [`regret`](Self::regret) after the rounds played, in the
    /// data-dependent form of the learner's theorem (see each learner's module docs), so that
    /// `regret().regret ≤ regret_bound()` up to rounding (≈ T·K·u). For FTL, which has no
    /// sublinear guarantee on linear losses, it is the be-the-leader sum
    /// `Σ_t [f_t(x_t) − f_t(x_{t+1})]`.
    fn regret_bound(&self) -> f64;

    /// Dimension K.
    fn dim(&self) -> usize {
        self.tracker().dim()
    }

    /// Rounds played.
    fn rounds(&self) -> usize {
        self.tracker().rounds()
    }

    /// `Σ_t f_t(x_t)`.
    fn cumulative_loss(&self) -> f64 {
        self.tracker().cumulative_loss()
    }

    /// Regret against the best fixed decision in hindsight.
    fn regret(&self) -> Regret {
        self.tracker().regret()
    }
}

/// A learner kind with its settings, to build one learner per observation (DAgger) or from a
/// command-line choice. Learners are built on the simplex Δ_K.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LearnerSpec {
    /// [`FollowTheLeader`].
    FollowTheLeader,
    /// [`Hedge`] with the given rate, losses in [0, 1].
    Hedge(HedgeRate),
    /// [`MultiplicativeWeights`] with the given β.
    MultiplicativeWeights {
        /// β ∈ (0, 1).
        beta: f64,
    },
    /// [`Ftrl`].
    Ftrl(Regulariser),
    /// [`OnlineGradientDescent`] on the simplex.
    Ogd(StepSize),
}

impl LearnerSpec {
    /// Builds the learner over `k ≥ 1` actions (settings validated here).
    pub fn build(&self, k: usize) -> Result<Box<dyn OnlineLearner + Send + Sync>> {
        Ok(match *self {
            LearnerSpec::FollowTheLeader => Box::new(FollowTheLeader::new(k)?),
            LearnerSpec::Hedge(rate) => Box::new(Hedge::new(k, rate)?),
            LearnerSpec::MultiplicativeWeights { beta } => {
                Box::new(MultiplicativeWeights::new(k, beta)?)
            }
            LearnerSpec::Ftrl(r) => Box::new(Ftrl::new(k, r)?),
            LearnerSpec::Ogd(step) => {
                Box::new(OnlineGradientDescent::new(Domain::simplex(k)?, step)?)
            }
        })
    }

    /// Parses a short name: `ftl`, `hedge` (anytime rate), `ogd` (Zinkevich steps with
    /// G = √K/2, the centred-gradient bound for losses in [0, 1]^K; see
    /// [`OnlineGradientDescent`]).
    pub fn build_named(name: &str, k: usize) -> Result<Box<dyn OnlineLearner + Send + Sync>> {
        match name {
            "ftl" => LearnerSpec::FollowTheLeader.build(k),
            "hedge" => LearnerSpec::Hedge(HedgeRate::Anytime).build(k),
            "ogd" => LearnerSpec::Ogd(StepSize::Zinkevich {
                lipschitz: (k.max(1) as f64).sqrt() / 2.0,
            })
            .build(k),
            other => Err(Error::setting(
                "learner",
                format!("unknown learner `{other}` (expected ftl, hedge or ogd)"),
            )),
        }
    }
}
