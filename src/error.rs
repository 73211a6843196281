//! Typed errors. Every error names what is wrong and where (state, action, row, field).

use thiserror::Error;

/// Result alias used across the crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A model that failed validation. Each variant names the first offending entry.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    #[error("the model has no states")]
    NoStates,
    #[error("state {state} has no actions")]
    NoActions { state: usize },
    #[error("`{field}` has length {found}, expected {expected}")]
    Length {
        field: &'static str,
        expected: usize,
        found: usize,
    },
    #[error("row {row} (state {state}, action {action}): next state {next} is out of range 0..{n_states}")]
    NextStateOutOfRange {
        row: usize,
        state: usize,
        action: usize,
        next: u64,
        n_states: usize,
    },
    #[error("row {row} (state {state}, action {action}): probability of next state {next} is {value}, not a finite number in [0, 1]")]
    BadProbability {
        row: usize,
        state: usize,
        action: usize,
        next: usize,
        value: f64,
    },
    #[error("row {row} (state {state}, action {action}): probabilities sum to {sum}, not 1 (tolerance {tolerance:e})")]
    RowSum {
        row: usize,
        state: usize,
        action: usize,
        sum: f64,
        tolerance: f64,
    },
    #[error("row {row} (state {state}, action {action}): reward {value} is not finite")]
    BadReward {
        row: usize,
        state: usize,
        action: usize,
        value: f64,
    },
    #[error("discount {value} is not in [0, 1) (a discount of 1 needs a finite horizon)")]
    BadDiscount { value: f64 },
    #[error("horizon must be a positive integer, got {value}")]
    BadHorizon { value: usize },
    #[error("initial distribution: {reason}")]
    BadInitial { reason: String },
    #[error("features: {reason}")]
    BadFeatures { reason: String },
    #[error("state {state}, action {action} does not exist")]
    NoSuchAction { state: usize, action: usize },
    #[error("transitions for row {row} (state {state}, action {action}) are missing")]
    MissingRow {
        row: usize,
        state: usize,
        action: usize,
    },
    #[error("`{field}` is required")]
    Missing { field: &'static str },
    #[error("the model is too large: {what} = {value} exceeds the u32 index range")]
    TooLarge { what: &'static str, value: usize },
}

/// A policy that does not fit its model.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PolicyError {
    #[error("policy has {found} {what}, the model has {expected}")]
    Length {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    #[error("policy picks action {action} in state {state}, which has only {n_actions} actions")]
    ActionOutOfRange {
        state: usize,
        action: usize,
        n_actions: usize,
    },
    #[error("policy probabilities at state {state} {reason}")]
    BadDistribution { state: usize, reason: String },
    #[error("non-stationary policy has {found} steps, expected {expected}")]
    Steps { expected: usize, found: usize },
}

/// The crate's error type.
#[derive(Debug, Error)]
pub enum Error {
    #[error("invalid model: {0}")]
    Model(#[from] ModelError),
    #[error("invalid policy: {0}")]
    Policy(#[from] PolicyError),
    /// A setting of an algorithm is out of its domain.
    #[error("invalid setting `{name}`: {reason}")]
    Setting { name: &'static str, reason: String },
    /// A computation produced NaN or infinity; never reported as convergence.
    #[error("non-finite value in {context}")]
    NonFinite { context: String },
    /// A solver could not deliver an answer with the promised guarantee.
    #[error("{method}: {reason}")]
    Solver {
        method: &'static str,
        reason: String,
    },
    /// An exact rational certificate could not be computed (see `plan::exact`).
    #[error("exact certificate: {0}")]
    Exact(#[from] crate::plan::exact::ExactError),
    /// The model lacks something the algorithm needs (a horizon, features, ...).
    #[error("{0}")]
    Unsupported(String),
    /// A file or stream could not be read or written in the expected format.
    #[error("{0}")]
    Format(String),
    /// Demonstrations that are malformed or do not fit the model (see `demos`).
    #[error("invalid demonstrations: {0}")]
    Demos(#[from] crate::demos::DemoError),
    /// An argument has the wrong number of entries for the model (metrics, rewards, weights).
    #[error("`{what}` has {found} entries, expected {expected}")]
    Shape {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    /// A request whose estimated memory exceeds the budget (see [`crate::io::budget`]).
    #[error("{0}")]
    Budget(#[from] crate::io::budget::BudgetError),
    #[error("{context}: {source}")]
    Io {
        context: String,
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    /// Shorthand for [`Error::Setting`].
    pub fn setting(name: &'static str, reason: impl Into<String>) -> Self {
        Error::Setting {
            name,
            reason: reason.into(),
        }
    }
}

/// Checks that every entry of `values` is finite; names the first offender.
pub fn ensure_finite(values: &[f64], context: &str) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::NonFinite {
            context: format!("{context} (index {i}: {})", values[i]),
        }),
    }
}
