//! Imitation-learning reductions with their guarantees (docs/theory.md §2): behaviour cloning,
//! forward training, SMILe, SEARN, DAgger and AggreVaTe, on a known finite-horizon model.
//!
//! **Conventions** (docs/theory.md §0, finite horizon). Steps `t = 1..T` in the theorems are indices
//! `0..T` in arrays. Costs `C(s, a) ∈ [0, 1]` are minimised and stored in the model as rewards
//! `r = −C` with discount 1 ([`ImitationProblem`] checks both); `J(π) = E[Σ_t C(s_t, a_t)]`.
//! `J` is a cost (lower is better), minus the model's finite-horizon return; the command line
//! and its files use the same sign (docs/formats.md, "Solutions"). `d^t_π` is the state
//! distribution at step `t` and `d_π = (1/T) Σ_t d^t_π`. The expert `E`
//! ([`Expert`]: any `(t, s) → action distribution`) is deterministic in the theorems; its
//! cost-to-go is `Q^E_t`, `V^E_t`, `A^E_t = Q^E_t − V^E_t` ([`ExpertValues`]). The 0-1 loss is
//! `e_π(s) = 1 − π(π*(s)|s)` (for a stochastic expert, `1 − Σ_a E(a|s) π(a|s)`).
//!
//! **Per-step versus per-episode mixtures.** "`βπ* + (1 − β)π̂`" (DAgger's `π_i`, SMILe, SEARN)
//! is a *per-step* mixture: the expert acts with probability `β` at every step, independently —
//! a Markov policy, evaluated exactly as one. The "uniform mixture of the iterates" returned by
//! DAgger and AggreVaTe is a *per-episode* mixture: one iterate is drawn at `t = 1` and kept;
//! it is not Markov, and its `J` (and `d^t`) is the average of the iterates'. The two are never
//! confused: per-step mixtures are [`crate::mdp::Policy`] values, per-episode mixtures are
//! reported only through their average costs.
//!
//! **Learner class.** Stationary stochastic policies over observations `π(a|o)`
//! ([`ObservationPolicy`], the one type every algorithm returns its policy in; `lift()` gives the
//! crate's [`Policy`](crate::Policy)) with an observation map `o(s)` ([`ObservationMap`]); aliasing
//! `o(s_A) = o(s_B)` makes the best-in-class error positive (IL4, IL5). Forward training learns
//! one such policy per step.
//!
//! **Verbs.** Behaviour cloning *fits* (`fit`, or `fit_demonstrations` on a user's data) on
//! data fixed before it starts; Forward Training, SMILe, SEARN, DAgger and AggreVaTe *run*
//! (`run`, and `run_observed` with a progress callback): they query the expert while they learn.
//! Settings are `Type::default()` with `with_*` setters and one `check()`; every iterative
//! method runs exactly `max_iterations` rounds (no early stop).
//!
//! **Exactness.** Every algorithm has an exact variant (distributions by forward DP with
//! [`crate::measure::occupancy::finite_horizon_occupancy`], costs-to-go by backward DP with
//! [`crate::plan::finite_horizon`]) and a seeded sampled variant ([`Data::Sampled`], `m`
//! trajectories per iteration); every reported `J` is exact.
//!
//! Proofs: `proofs/behaviour_cloning.md`, `proofs/forward_training.md`, `proofs/smile_searn.md`,
//! `proofs/dagger.md`, `proofs/aggrevate.md`; checks: `tests/theory_imitation.rs`.

pub mod aggregation;
pub mod aggrevate;
pub mod behaviour_cloning;
pub mod class_learner;
pub mod common;
pub mod dagger;
pub mod expert;
pub mod forward_training;
pub mod interactive;
pub mod learner;
pub mod problem;
pub mod sampling;
pub mod searn;
pub mod smile;

pub use crate::measure::nearest::{NearestLabelled, ObservationMetric};
pub use aggregation::{
    DataAggregation, LearnerFactory, LinearLoss, PerObservation, PolicyLearner, Seeded,
};
pub use aggrevate::{Aggrevate, AggrevateIterate, AggrevateOutcome, Exploration};
pub use behaviour_cloning::{BcOutcome, BehaviourCloning};
pub use class_learner::{ClassFit, ClassLearner, ClassUpdate, PolicyClass, Prediction, Surrogate};
pub use common::{Data, LabelCost, MixingOutcome};
pub use dagger::{mixing_term, Dagger, DaggerIterate, DaggerOutcome};
pub use expert::{
    non_stationary_expert, policy_expert, DeterministicExpert, Expert, ExpertTable, ExpertValues,
    NonStationaryExpert, PolicyExpert,
};
pub use forward_training::{ForwardOutcome, ForwardTraining};
pub use interactive::{BetaSchedule, FinalPolicy};
pub use learner::{
    Classifier, ControlledError, LabelledData, ObservationPolicy, TabularClassifier, Unlabelled,
};
pub use problem::{average_l1_distance, ImitationProblem, ObservationMap};
pub use searn::Searn;
pub use smile::Smile;
