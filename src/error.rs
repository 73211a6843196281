//! Typed errors. Every error names what is wrong and where (state, action, row, field).

use std::fmt;

use thiserror::Error;

/// A number formatted compactly for messages: the shortest text that reads back to the same
/// `f64`, as a plain decimal when `1e-5 ≤ |x| < 1e16` (or `x = 0`), else in exponent form, so a
/// subnormal prints as `5e-324` instead of 300 zeros. Every error message formats its numbers
/// through this (`{}` of an `f64` is the full decimal expansion).
///
/// ```
/// use apprentice::error::Num;
/// assert_eq!(Num(0.9).to_string(), "0.9");
/// assert_eq!(Num(1.000000001820636).to_string(), "1.000000001820636");
/// assert_eq!(Num(5e-324).to_string(), "5e-324");
/// assert_eq!(Num(-2.5e20).to_string(), "-2.5e20");
/// assert_eq!(Num(f64::NAN).to_string(), "NaN");
/// assert_eq!(Num(f64::NEG_INFINITY).to_string(), "-inf");
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if !x.is_finite() || x == 0.0 || (1e-5..1e16).contains(&a) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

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
    #[error("row {row} (state {state}, action {action}): probability of next state {next} is {}, not a finite number in [0, 1]", Num(*value))]
    BadProbability {
        row: usize,
        state: usize,
        action: usize,
        next: usize,
        value: f64,
    },
    #[error("row {row} (state {state}, action {action}): probabilities sum to {}, not 1 (tolerance {tolerance:e})", Num(*sum))]
    RowSum {
        row: usize,
        state: usize,
        action: usize,
        sum: f64,
        tolerance: f64,
    },
    #[error("row {row} (state {state}, action {action}): reward {} is not finite", Num(*value))]
    BadReward {
        row: usize,
        state: usize,
        action: usize,
        value: f64,
    },
    #[error("discount {} is not in [0, 1) (a discount of 1 needs a finite horizon)", Num(*value))]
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
    /// A request whose estimated memory exceeds the budget (see [`crate::budget`]).
    #[error("{0}")]
    Budget(#[from] crate::budget::BudgetError),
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
            context: format!("{context} (index {i}: {})", Num(values[i])),
        }),
    }
}
