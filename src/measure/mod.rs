//! Measures of policies on a known model: occupancy measures (discounted and per step), feature
//! expectations, per-episode mixtures and their stationarisation.
//!
//! Conventions (docs/theory.md §0): the occupancy `d^π(s,a) = (1−γ) Σ_t γ^t Pr(s_t = s, a_t = a)` is
//! **normalised** (sums to 1); `x^π = d^π/(1−γ)` is the unnormalised occupancy (the LP dual
//! variable); feature expectations `μ(π) = Σ_s x^π(s) φ(s)` are unnormalised.
//!
//! Metrics of learned rewards and policies, exact given the model: [`metrics`] (EVD, normalised
//! performance, feature-expectation distance, misprediction rate, policy ℓ₁ and reward ℓ₂
//! distances), [`evd_normalised`] (EVD as a fraction of the optimal-over-uniform value),
//! [`feasibility`] (the distance from counts to the occupancy measures), [`epic`] (the EPIC
//! pseudometric) and [`shaping`] (potential-based shaping). [`nearest`] is a metric on
//! observations (graph or Euclidean) with its nearest-labelled search, defined by worlds and used
//! by the imitation learners.

pub mod epic;
pub mod evd_normalised;
pub mod feasibility;
pub mod metrics;
pub mod nearest;
pub mod occupancy;
pub mod shaping;

pub use epic::{epic_distance, CanonicalReward, Epic, EpicDistance, TransitionReward};
pub use evd_normalised::{normalised_evd, NormalisedEvd};
pub use feasibility::{demonstrations_feasibility_gap, feasibility_gap, FeasibilityGap};
pub use metrics::{
    evd_of_policy, exact_feature_expectations, expected_value_difference,
    feature_expectation_distance, linear_rewards, misprediction_rate, normalise,
    normalised_performance, optimal_values, policy_l1_distance, policy_values, reward_l2_distances,
    state_weights, Evd, ExpectedValueDifference, Learner, LearnerPolicy, Performance, PolicyRef,
    RewardDistances, StateWeights, Values,
};
pub use nearest::{NearestLabelled, ObservationMetric};
pub use occupancy::{
    feature_expectations, finite_horizon_occupancy, mixture_feature_expectations,
    mixture_occupancy, occupancy, policy_from_occupancy, stationarise, FiniteHorizonOccupancy,
    Occupancy, OccupancyMeasure,
};
pub use shaping::{check_potential, shaped_rewards};
