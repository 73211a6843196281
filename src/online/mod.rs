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
//! extreme subtracted, reject non-finite or out-of-range losses with a typed [`Error`](crate::Error) (leaving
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
pub mod learner;
pub mod loss;
pub mod multiplicative_weights;
pub mod ogd;
pub mod projection;
pub mod regret;
pub mod spec;

pub use domain::Domain;
pub use ftl::FollowTheLeader;
pub use ftrl::{Ftrl, Regulariser};
pub use hedge::{Hedge, HedgeRate, LOSS_RANGE_TOLERANCE};
pub use learner::OnlineLearner;
pub use loss::Loss;
pub use multiplicative_weights::MultiplicativeWeights;
pub use ogd::{OnlineGradientDescent, StepSize};
pub use projection::{project_onto_simplex, project_onto_simplex_with};
pub use regret::{Regret, RegretTracker};
pub use spec::LearnerSpec;
