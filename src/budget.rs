//! One memory budget shared by every reader, solver, learner and command (a leaf module: it
//! imports only the error type, so every layer may use it).
//!
//! When the memory a request needs can be estimated from its parameters before anything is
//! allocated (the arrays a file header declares, horizon × states, episodes × length, ...), the
//! estimate is compared with the budget first and the request is refused with one line naming
//! the parameter, the estimate and the budget ([`BudgetError`]) instead of aborting inside the
//! allocator or taking the machine's memory.
//!
//! The budget is read from the environment variable `APPRENTICE_MEMORY_BUDGET` each time it is
//! needed: a number of bytes with an optional binary suffix `K`, `M`, `G`, `T` (or `KB`/`KiB`,
//! ..., case-insensitive; all mean powers of 1024), e.g. `512M`, `1.5G`, `64G`, `1000000`. When
//! the variable is unset or empty the budget is [`DEFAULT_BUDGET`] (4 GiB). An unparsable value
//! is an error ([`try_memory_budget`], and every [`check_budget`] call reports it), never
//! silently replaced by the default.
//!
//! ```
//! use apprentice::budget::{check_budget_against, parse_budget};
//! assert_eq!(parse_budget("512M")?, 512 << 20);
//! assert_eq!(parse_budget("1.5G")?, 3 << 29);
//! assert!(check_budget_against("the transitions", 1 << 20, 1 << 30).is_ok());
//! let e = check_budget_against("horizon × states", 24 << 30, 4 << 30).unwrap_err();
//! assert_eq!(
//!     e.to_string(),
//!     "horizon × states needs about 24.0 GiB, more than the memory budget of 4.0 GiB \
//!      (raise it with the environment variable APPRENTICE_MEMORY_BUDGET, e.g. \
//!      APPRENTICE_MEMORY_BUDGET=48G)"
//! );
//! # Ok::<(), apprentice::Error>(())
//! ```

use crate::error::{Error, Result};

pub use crate::error::{fmt_bytes, BudgetError, BUDGET_VAR};

/// The budget when [`BUDGET_VAR`] is unset: 4 GiB.
pub const DEFAULT_BUDGET: u64 = 4 << 30;

/// Parses a budget: a non-negative number (integer or decimal) of bytes with an optional
/// suffix `K`, `M`, `G`, `T`, `P` (optionally followed by `B` or `iB`; case-insensitive;
/// powers of 1024). Surrounding whitespace is ignored.
pub fn parse_budget(text: &str) -> Result<u64> {
    let bad = |why: &str| {
        Error::setting(
            BUDGET_VAR,
            format!(
                "cannot read {text:?} as a memory size ({why}; give bytes with an optional \
                 suffix K, M, G or T, e.g. 512M or 8G)"
            ),
        )
    };
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, suffix) = t.split_at(split);
    if number.is_empty() {
        return Err(bad("no number"));
    }
    let suffix = suffix.trim().to_ascii_lowercase();
    let shift = match suffix.as_str() {
        "" | "b" => 0,
        "k" | "kb" | "kib" => 10,
        "m" | "mb" | "mib" => 20,
        "g" | "gb" | "gib" => 30,
        "t" | "tb" | "tib" => 40,
        "p" | "pb" | "pib" => 50,
        _ => return Err(bad("unknown suffix")),
    };
    let scale = (1u64 << shift) as f64;
    let value = if number.contains('.') {
        let x: f64 = number.parse().map_err(|_| bad("not a number"))?;
        x * scale
    } else {
        let x: u64 = number.parse().map_err(|_| bad("too large"))?;
        match x.checked_mul(1u64 << shift) {
            Some(v) => return Ok(v),
            None => return Err(bad("too large")),
        }
    };
    if !value.is_finite() || value >= u64::MAX as f64 {
        return Err(bad("too large"));
    }
    Ok(value.round() as u64)
}

/// The budget from [`BUDGET_VAR`] (default [`DEFAULT_BUDGET`]), or the error for an
/// unparsable value.
pub fn try_memory_budget() -> Result<u64> {
    match std::env::var(BUDGET_VAR) {
        Ok(v) if v.trim().is_empty() => Ok(DEFAULT_BUDGET),
        Ok(v) => parse_budget(&v),
        Err(std::env::VarError::NotPresent) => Ok(DEFAULT_BUDGET),
        Err(std::env::VarError::NotUnicode(v)) => Err(Error::setting(
            BUDGET_VAR,
            format!("{v:?} is not valid text"),
        )),
    }
}

/// The memory budget in bytes: [`BUDGET_VAR`] if set, else [`DEFAULT_BUDGET`].
///
/// An unparsable value cannot be reported through this signature: it gives the default here,
/// while [`check_budget`] (which every size check goes through) and [`try_memory_budget`]
/// report it as an error, and the command-line tool refuses to start with it.
pub fn memory_budget() -> u64 {
    try_memory_budget().unwrap_or(DEFAULT_BUDGET)
}

/// Refuses `bytes` for `what` when it exceeds the budget of the environment
/// ([`memory_budget`]); an unparsable `APPRENTICE_MEMORY_BUDGET` is an error too.
pub fn check_budget(what: &str, bytes: u64) -> Result<()> {
    check_budget_against(what, bytes, try_memory_budget()?)
}

/// Refuses `bytes` for `what` when it exceeds `budget`.
pub fn check_budget_against(what: &str, bytes: u64, budget: u64) -> Result<()> {
    if bytes > budget {
        return Err(Error::Budget(BudgetError {
            what: what.to_string(),
            bytes,
            budget,
        }));
    }
    Ok(())
}

/// `count` items of `item` bytes each, saturating at `u64::MAX` (for budget estimates).
pub fn bytes_of(count: u64, item: u64) -> u64 {
    count.saturating_mul(item)
}

/// `a·b·c·…` (bytes), saturating: an estimate that overflows `u64` is over every budget.
pub fn product(factors: &[usize]) -> u64 {
    factors
        .iter()
        .fold(1u64, |acc, &f| acc.saturating_mul(f as u64))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Suffixes are powers of 1024 (by definition of the format); decimals are rounded to the
    /// nearest byte; whitespace is ignored.
    #[test]
    fn parses_sizes_with_suffixes() {
        assert_eq!(parse_budget("0").unwrap(), 0);
        assert_eq!(parse_budget("1000000").unwrap(), 1_000_000);
        assert_eq!(parse_budget("4K").unwrap(), 4096);
        assert_eq!(parse_budget("4kb").unwrap(), 4096);
        assert_eq!(parse_budget("3MiB").unwrap(), 3 * 1024 * 1024);
        assert_eq!(parse_budget(" 8G ").unwrap(), 8 * 1024 * 1024 * 1024);
        assert_eq!(parse_budget("2T").unwrap(), 2u64 << 40);
        assert_eq!(parse_budget("0.5K").unwrap(), 512);
        assert_eq!(parse_budget("1.5G").unwrap(), 1_610_612_736);
        assert_eq!(parse_budget("12 M").unwrap(), 12 << 20);
    }

    /// Anything that is not a size is an error naming the variable and the text.
    #[test]
    fn rejects_unparsable_values() {
        for text in [
            "",
            "G",
            "abc",
            "-1",
            "1.2.3G",
            "5X",
            "4 GB extra",
            "1e9",
            "99999999999P",
        ] {
            let e = parse_budget(text).unwrap_err().to_string();
            assert!(
                e.starts_with("invalid setting `APPRENTICE_MEMORY_BUDGET`: cannot read"),
                "{text}: {e}"
            );
        }
        // 2^64 bytes do not fit.
        assert!(parse_budget("16E").is_err());
        assert!(parse_budget("18446744073709551616").is_err());
        assert!(parse_budget("16384P").is_err());
    }

    /// The boundary is inclusive (a request of exactly the budget fits), and the message names
    /// the parameter, both sizes and the variable.
    #[test]
    fn check_names_parameter_sizes_and_variable() {
        assert!(check_budget_against("x", 100, 100).is_ok());
        let e = check_budget_against("`data` (750000000 float64)", 101, 100).unwrap_err();
        let text = e.to_string();
        assert!(text.starts_with("`data` (750000000 float64) needs about 101 bytes"));
        assert!(text.contains("memory budget of 100 bytes"), "{text}");
        assert!(text.contains("APPRENTICE_MEMORY_BUDGET=1G"), "{text}");
        assert!(!text.contains('\n'));
    }

    /// Sizes are printed with one decimal in the largest binary unit below them:
    /// 1536 = 1.5 × 1024; 24 × 2^40 + 2^39 = 24.5 TiB.
    #[test]
    fn formats_sizes_compactly() {
        assert_eq!(fmt_bytes(1023), "1023 bytes");
        assert_eq!(fmt_bytes(1536), "1.5 KiB");
        assert_eq!(fmt_bytes((24 << 40) + (1 << 39)), "24.5 TiB");
        assert_eq!(fmt_bytes(u64::MAX), "16.0 EiB");
    }
}
