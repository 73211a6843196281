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
///
/// In every variant, `row` is the global row index of a state-action pair (rows of state `s`
/// are contiguous, in action order), `state` and `action` the pair it belongs to.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The model has no states.
    #[error("the model has no states")]
    NoStates,
    /// A state has no actions.
    #[error("state {state} has no actions")]
    NoActions {
        /// The state without actions.
        state: usize,
    },
    /// An array has the wrong length.
    #[error("`{field}` has length {found}, expected {expected}")]
    Length {
        /// The array's name.
        field: &'static str,
        /// The length the model needs.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A transition names a next state outside `0..n_states`.
    #[error("row {row} (state {state}, action {action}): next state {next} is out of range 0..{n_states}")]
    NextStateOutOfRange {
        /// Row of the transition.
        row: usize,
        /// State of the row.
        state: usize,
        /// Action of the row.
        action: usize,
        /// The next state given.
        next: u64,
        /// Number of states of the model.
        n_states: usize,
    },
    /// A transition probability is not a finite number in `[0, 1]`.
    #[error("row {row} (state {state}, action {action}): probability of next state {next} is {}, not a finite number in [0, 1]", Num(*value))]
    BadProbability {
        /// Row of the transition.
        row: usize,
        /// State of the row.
        state: usize,
        /// Action of the row.
        action: usize,
        /// The next state whose probability is wrong.
        next: usize,
        /// The probability given.
        value: f64,
    },
    /// A transition row does not sum to 1 within the tolerance.
    #[error("row {row} (state {state}, action {action}): probabilities sum to {}, not 1 (tolerance {tolerance:e})", Num(*sum))]
    RowSum {
        /// The row.
        row: usize,
        /// State of the row.
        state: usize,
        /// Action of the row.
        action: usize,
        /// The row's sum.
        sum: f64,
        /// The accepted distance from 1.
        tolerance: f64,
    },
    /// A reward is not finite.
    #[error("row {row} (state {state}, action {action}): reward {} is not finite", Num(*value))]
    BadReward {
        /// The row.
        row: usize,
        /// State of the row.
        state: usize,
        /// Action of the row.
        action: usize,
        /// The reward given.
        value: f64,
    },
    /// The discount is outside `[0, 1)` (or 1 without a finite horizon).
    #[error("discount {} is not in [0, 1) (a discount of 1 needs a finite horizon)", Num(*value))]
    BadDiscount {
        /// The discount given.
        value: f64,
    },
    /// The horizon is 0.
    #[error("horizon must be a positive integer, got {value}")]
    BadHorizon {
        /// The horizon given.
        value: usize,
    },
    /// The initial distribution is not a probability distribution over the states.
    #[error("initial distribution: {reason}")]
    BadInitial {
        /// What is wrong with it.
        reason: String,
    },
    /// The feature map does not fit the model.
    #[error("features: {reason}")]
    BadFeatures {
        /// What is wrong with it.
        reason: String,
    },
    /// A state-action pair that the model does not have.
    #[error("state {state}, action {action} does not exist")]
    NoSuchAction {
        /// The state.
        state: usize,
        /// The action asked for.
        action: usize,
    },
    /// A row was declared but given no transitions.
    #[error("transitions for row {row} (state {state}, action {action}) are missing")]
    MissingRow {
        /// The row.
        row: usize,
        /// State of the row.
        state: usize,
        /// Action of the row.
        action: usize,
    },
    /// A required part of the model was not given.
    #[error("`{field}` is required")]
    Missing {
        /// The missing part.
        field: &'static str,
    },
    /// A count exceeds the `u32` index range of the storage.
    #[error("the model is too large: {what} = {value} exceeds the u32 index range")]
    TooLarge {
        /// What is counted.
        what: &'static str,
        /// The count.
        value: usize,
    },
}

/// A policy that does not fit its model.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PolicyError {
    /// The policy has the wrong number of states (or rows).
    #[error("policy has {found} {what}, the model has {expected}")]
    Length {
        /// What is counted (`"states"`, `"rows"`).
        what: &'static str,
        /// The model's count.
        expected: usize,
        /// The policy's count.
        found: usize,
    },
    /// A deterministic policy picks an action the state does not have.
    #[error("policy picks action {action} in state {state}, which has only {n_actions} actions")]
    ActionOutOfRange {
        /// The state.
        state: usize,
        /// The action picked.
        action: usize,
        /// Number of actions of the state.
        n_actions: usize,
    },
    /// A stochastic policy's probabilities at a state are not a distribution.
    #[error("policy probabilities at state {state} {reason}")]
    BadDistribution {
        /// The state.
        state: usize,
        /// What is wrong with them.
        reason: String,
    },
    /// A non-stationary policy has the wrong number of steps.
    #[error("non-stationary policy has {found} steps, expected {expected}")]
    Steps {
        /// The horizon.
        expected: usize,
        /// The steps given.
        found: usize,
    },
}

/// Why an exact certificate could not be computed (see `plan::exact`).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ExactError {
    /// The model is above the size limit.
    #[error("the model has {n_states} states; the exact certificate is limited to {max_states} (setting `max_states`)")]
    TooLarge {
        /// States of the model.
        n_states: usize,
        /// The limit (setting `max_states`).
        max_states: usize,
    },
    /// A transition row does not sum to exactly 1 when read as decimals.
    #[error("row {row} (state {state}, action {action}): probabilities read as exact decimals sum to {sum}, not exactly 1")]
    RowSum {
        /// The row.
        row: usize,
        /// State of the row.
        state: usize,
        /// Action of the row.
        action: usize,
        /// The exact sum as a reduced fraction.
        sum: String,
    },
    /// A stochastic policy's probabilities at a state do not sum to exactly 1.
    #[error(
        "policy at state {state}: probabilities read as exact decimals sum to {sum}, not exactly 1"
    )]
    PolicySum {
        /// The state.
        state: usize,
        /// The exact sum as a reduced fraction.
        sum: String,
    },
    /// A number is not finite (cannot be read as a decimal).
    #[error("{what} is {value}, not a finite number")]
    NotFinite {
        /// Where the number is.
        what: String,
        /// The number.
        value: f64,
    },
    /// `I − γP_π` turned out singular (impossible for γ < 1; reported rather than assumed).
    #[error("I − γP_π is singular (zero pivot at index {index})")]
    Singular {
        /// The pivot's index.
        index: usize,
    },
}

/// The environment variable holding the memory budget (see [`crate::budget`]).
pub const BUDGET_VAR: &str = "APPRENTICE_MEMORY_BUDGET";

/// A request refused because its estimated memory exceeds the budget (see [`crate::budget`]).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct BudgetError {
    /// What needs the memory (a parameter or a file's array, e.g. `horizon × states`).
    pub what: String,
    /// The estimated size in bytes.
    pub bytes: u64,
    /// The budget in bytes.
    pub budget: u64,
}

impl fmt::Display for BudgetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // A suggestion comfortably above the estimate, in whole GiB (at least 1G).
        let suggest = self.bytes.saturating_mul(2).div_ceil(1 << 30).max(1);
        write!(
            f,
            "{} needs about {}, more than the memory budget of {} (raise it with the \
             environment variable {BUDGET_VAR}, e.g. {BUDGET_VAR}={suggest}G)",
            self.what,
            fmt_bytes(self.bytes),
            fmt_bytes(self.budget)
        )
    }
}

impl std::error::Error for BudgetError {}

/// A byte count in a compact form: `512 bytes`, `1.5 KiB`, `24.0 GiB`, `2.0 EiB`.
pub fn fmt_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    if bytes < 1024 {
        return format!("{bytes} bytes");
    }
    let mut value = bytes as f64 / 1024.0;
    let mut unit = 0;
    while value >= 1024.0 && unit + 1 < UNITS.len() {
        value /= 1024.0;
        unit += 1;
    }
    format!("{value:.1} {}", UNITS[unit])
}

/// The crate's error type.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum Error {
    /// The model failed validation.
    #[error("invalid model: {0}")]
    Model(#[from] ModelError),
    /// A policy does not fit its model.
    #[error("invalid policy: {0}")]
    Policy(#[from] PolicyError),
    /// A setting of an algorithm is out of its domain.
    #[error("invalid setting `{name}`: {reason}")]
    Setting {
        /// The setting's field name.
        name: &'static str,
        /// What is wrong with its value.
        reason: String,
    },
    /// A computation produced NaN or infinity; never reported as convergence.
    #[error("non-finite value in {context}")]
    NonFinite {
        /// Where (computation, index, value).
        context: String,
    },
    /// A solver could not deliver an answer with the promised guarantee.
    #[error("{method}: {reason}")]
    Solver {
        /// The method's name.
        method: &'static str,
        /// Why it failed.
        reason: String,
    },
    /// An exact rational certificate could not be computed (see `plan::exact`).
    #[error("exact certificate: {0}")]
    Exact(#[from] ExactError),
    /// The model lacks something the algorithm needs (a horizon, features, ...).
    #[error("{0}")]
    Unsupported(String),
    /// A file or stream could not be read or written in the expected format.
    #[error("{0}")]
    Format(String),
    /// Demonstrations that are malformed or do not fit the model (see `demos`).
    #[error("invalid demonstrations: {0}")]
    Demos(#[from] DemoError),
    /// An argument has the wrong number of entries for the model (metrics, rewards, weights).
    #[error("`{what}` has {found} entries, expected {expected}")]
    Shape {
        /// The argument's name.
        what: &'static str,
        /// The count the model needs.
        expected: usize,
        /// The count given.
        found: usize,
    },
    /// A request whose estimated memory exceeds the budget (see [`crate::budget`]).
    #[error("{0}")]
    Budget(#[from] BudgetError),
    /// Reading or writing a file or stream failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being read or written.
        context: String,
        /// The operating system's error.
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

/// Checks a setting that must be a positive finite number; the error names the field.
pub(crate) fn check_positive_finite(name: &'static str, x: f64) -> Result<()> {
    if !(x.is_finite() && x > 0.0) {
        return Err(Error::setting(
            name,
            format!("must be a positive finite number, got {}", Num(x)),
        ));
    }
    Ok(())
}

/// Checks a setting that must be a finite number `≥ 0`; the error names the field.
pub(crate) fn check_non_negative_finite(name: &'static str, x: f64) -> Result<()> {
    if !(x.is_finite() && x >= 0.0) {
        return Err(Error::setting(
            name,
            format!("must be finite and non-negative, got {}", Num(x)),
        ));
    }
    Ok(())
}

/// Checks an optional iteration limit: `None` (unlimited) or at least 1.
pub(crate) fn check_limit(name: &'static str, limit: Option<usize>) -> Result<()> {
    if limit == Some(0) {
        return Err(Error::setting(name, "must be at least 1"));
    }
    Ok(())
}

/// Checks optional starting values: every entry finite (the settings part; the length is
/// checked against a model by [`check_values_length`]).
pub(crate) fn check_values_finite(values: Option<&[f64]>, context: &str) -> Result<()> {
    match values {
        Some(v) => ensure_finite(v, context),
        None => Ok(()),
    }
}

/// Checks that optional starting values (setting `name`) have one entry per state.
pub(crate) fn check_values_length(
    name: &'static str,
    values: Option<&[f64]>,
    n_states: usize,
) -> Result<()> {
    match values {
        Some(v) if v.len() != n_states => Err(Error::setting(
            name,
            format!("has length {}, the model has {n_states} states", v.len()),
        )),
        _ => Ok(()),
    }
}

/// Demonstrations that are malformed or do not fit a model. Every variant names the trajectory
/// (0-based, in file order) and, where it applies, the step and the offending value.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[non_exhaustive]
pub enum DemoError {
    /// No trajectories at all.
    #[error("there are no trajectories (at least one is needed)")]
    Empty,
    /// A trajectory without states.
    #[error("{}has no states", at(*.trajectory))]
    EmptyTrajectory {
        /// Trajectory index, when known.
        trajectory: Option<usize>,
    },
    /// `len(states)` is neither `len(actions)` nor `len(actions) + 1`.
    #[error("{}has {states} states and {actions} actions (expected as many states as actions, or one more)", at(*.trajectory))]
    Lengths {
        /// Trajectory index, when known.
        trajectory: Option<usize>,
        /// Number of states given.
        states: usize,
        /// Number of actions given.
        actions: usize,
    },
    /// A state index outside `0..n_states`.
    #[error("trajectory {trajectory}, step {step}: state {state} is out of range 0..{n_states}")]
    StateOutOfRange {
        /// Trajectory index (0-based, in file order).
        trajectory: usize,
        /// Step within the trajectory.
        step: usize,
        /// The state given.
        state: u32,
        /// Number of states of the model.
        n_states: usize,
    },
    /// An action index outside the actions of its state.
    #[error("trajectory {trajectory}, step {step}: action {action} does not exist in state {state}, which has {n_actions} actions")]
    ActionOutOfRange {
        /// Trajectory index (0-based, in file order).
        trajectory: usize,
        /// Step within the trajectory.
        step: usize,
        /// The state at that step.
        state: u32,
        /// The action given.
        action: u32,
        /// Number of actions of the state.
        n_actions: usize,
    },
    /// A transition the model gives probability 0.
    #[error("trajectory {trajectory}, step {step}: state {state}, action {action} cannot lead to state {next} (probability 0 in the model)")]
    ImpossibleTransition {
        /// Trajectory index (0-based, in file order).
        trajectory: usize,
        /// Step within the trajectory.
        step: usize,
        /// The state at that step.
        state: u32,
        /// The action taken.
        action: u32,
        /// The next state recorded.
        next: u32,
    },
}

fn at(trajectory: Option<usize>) -> String {
    match trajectory {
        Some(i) => format!("trajectory {i} "),
        None => "a trajectory ".into(),
    }
}

impl DemoError {
    /// The same error, labelled with the index of the trajectory it concerns.
    pub(crate) fn in_trajectory(self, index: usize) -> DemoError {
        match self {
            DemoError::EmptyTrajectory { .. } => DemoError::EmptyTrajectory {
                trajectory: Some(index),
            },
            DemoError::Lengths {
                states, actions, ..
            } => DemoError::Lengths {
                trajectory: Some(index),
                states,
                actions,
            },
            other => other,
        }
    }
}
