//! Reporting: one-line failures, progress on a terminal, and where results go.

use std::io::{IsTerminal, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use apprentice::plan::Progress;
use apprentice::Error;

/// A failure to report: one line, already naming the file and the problem.
#[derive(Debug)]
pub struct Failure {
    /// The message (without the `error: ` prefix).
    pub message: String,
}

/// The text of a library error, without the redundant "invalid model: " prefix (the builder's
/// messages already say which row, state and action is wrong).
pub fn describe(e: &Error) -> String {
    match e {
        Error::Model(m) => m.to_string(),
        other => other.to_string(),
    }
}

impl Failure {
    /// A failure while reading `path` (`-`: standard input).
    pub fn reading(path: &Path, e: Error) -> Failure {
        Failure::about(path, "<stdin>", e)
    }

    /// A failure while writing `path` (`-`: standard output).
    pub fn writing(path: &Path, e: Error) -> Failure {
        Failure::about(path, "<stdout>", e)
    }

    fn about(path: &Path, stdio: &str, e: Error) -> Failure {
        // I/O errors already name their file.
        let message = match &e {
            Error::Io { .. } => describe(&e),
            _ if apprentice::io::is_stdio(path) => format!("{stdio}: {}", describe(&e)),
            _ => format!("{}: {}", path.display(), describe(&e)),
        };
        Failure { message }
    }

    /// A failure with its own message.
    pub fn msg(message: impl Into<String>) -> Failure {
        Failure {
            message: message.into(),
        }
    }
}

impl From<Error> for Failure {
    fn from(e: Error) -> Self {
        Failure {
            message: describe(&e),
        }
    }
}

/// A status name from another library (`"AlmostSolved"`, `"Optimal"`) in the kebab-case every
/// enum-like value of our files uses (`"almost-solved"`, `"optimal"`).
pub fn kebab(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 4);
    for (i, c) in name.chars().enumerate() {
        if c.is_uppercase() && i > 0 {
            out.push('-');
        }
        if c == '_' || c == ' ' {
            out.push('-');
        } else {
            out.extend(c.to_lowercase());
        }
    }
    out
}

/// Collapses line breaks so that a report is exactly one line.
///
/// Decimal numbers longer than [`LONG_NUMBER`] characters (a subnormal printed in full
/// decimal has hundreds of digits) are rewritten in the shortest exponent form that reads back
/// as the same `f64` (`{:e}`), so every number in a report stays short whatever code formatted
/// it.
pub fn one_line(s: &str) -> String {
    compact_numbers(
        &s.split(['\n', '\r'])
            .map(str::trim)
            .filter(|p| !p.is_empty())
            .collect::<Vec<_>>()
            .join(" "),
    )
}

/// Decimal numbers up to this many characters are left as written.
pub const LONG_NUMBER: usize = 24;

/// Rewrites every run of digits with one decimal point (optionally signed) longer than
/// [`LONG_NUMBER`] characters as `{:e}` of the `f64` it denotes (Rust's shortest round-trip
/// form, so the value is unchanged); other text is copied.
fn compact_numbers(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut run = String::new();
    let flush = |run: &mut String, out: &mut String| {
        let dots = run.matches('.').count();
        let parsed = (dots == 1 && run.len() > LONG_NUMBER)
            .then(|| run.parse::<f64>().ok())
            .flatten()
            .filter(|x| x.is_finite());
        match parsed {
            Some(x) => out.push_str(&format!("{x:e}")),
            None => out.push_str(run),
        }
        run.clear();
    };
    for c in s.chars() {
        let starts_sign = c == '-' && run.is_empty();
        if c.is_ascii_digit() || c == '.' || starts_sign {
            run.push(c);
        } else {
            flush(&mut run, &mut out);
            out.push(c);
        }
    }
    flush(&mut run, &mut out);
    out
}

/// True when stderr is an interactive terminal.
pub fn stderr_is_terminal() -> bool {
    std::io::stderr().is_terminal()
}

/// Progress on stderr: on a terminal one line redrawn at most every 200 ms; off a terminal (with
/// `--progress`) one plain line every [`ProgressLine::LINE_PERIOD`]; nothing when disabled.
pub struct ProgressLine {
    enabled: bool,
    lines: bool,
    last: Option<Instant>,
    drawn: bool,
}

impl ProgressLine {
    /// How often a plain progress line is printed off a terminal.
    pub const LINE_PERIOD: Duration = Duration::from_secs(5);

    /// Progress as the global switches ask for it.
    pub fn new(global: super::Global) -> Self {
        ProgressLine {
            enabled: global.progress,
            lines: global.progress_lines,
            last: None,
            drawn: false,
        }
    }

    /// A free-form progress message (e.g. `round 3 of 40`) under the same rate limits.
    pub fn message(&mut self, text: &str) {
        if !self.due() {
            return;
        }
        let mut e = std::io::stderr().lock();
        if self.lines {
            let _ = writeln!(e, "{text}");
        } else {
            self.drawn = true;
            let _ = write!(e, "\r{text:72}");
        }
        let _ = e.flush();
    }

    fn due(&mut self) -> bool {
        if !self.enabled {
            return false;
        }
        let period = if self.lines {
            Self::LINE_PERIOD
        } else {
            Duration::from_millis(200)
        };
        let now = Instant::now();
        if self.last.is_some_and(|t| now.duration_since(t) < period) {
            return false;
        }
        self.last = Some(now);
        true
    }

    /// Reports one iteration of `method`.
    pub fn update(&mut self, method: &str, p: &Progress) {
        let text = format!(
            "{method}: iteration {}, residual {:.3e}, bound {:.3e}",
            p.iteration, p.residual, p.bound
        );
        self.message(&text);
    }

    /// Clears the line if anything was drawn.
    pub fn finish(&mut self) {
        if self.drawn {
            let mut e = std::io::stderr().lock();
            let _ = write!(e, "\r{:72}\r", "");
            let _ = e.flush();
            self.drawn = false;
        }
    }
}

impl Drop for ProgressLine {
    fn drop(&mut self) {
        self.finish();
    }
}

/// Warnings of one command: conditions under which the result was still produced but may not be
/// what the user wants (a fit stopped at its iteration limit, a cross-validated parameter at the
/// edge of its grid, a Markov chain too short for its estimate).
///
/// The rule, the same for every command: each warning is printed at once on stderr as one line
/// `warning: ...` (unless `--quiet`), recorded in the output file under `"warnings"` (a list of
/// strings, empty when there were none), and under `--strict` turned into the command's error:
/// [`Warnings::check`] is called before anything is written, so a strict run that warns exits 1
/// with that line and leaves no file behind.
#[derive(Debug, Default)]
#[allow(dead_code)] // adopted command by command (issue 11); remove once every command uses it
pub struct Warnings {
    quiet: bool,
    strict: bool,
    list: Vec<String>,
}

#[allow(dead_code)]
impl Warnings {
    /// An empty list obeying `--quiet` and `--strict`.
    pub fn new(global: super::Global) -> Self {
        Warnings {
            quiet: global.quiet,
            strict: global.strict,
            list: Vec::new(),
        }
    }

    /// Records one warning (one line; line breaks are collapsed) and prints it unless quiet.
    pub fn push(&mut self, message: impl Into<String>) {
        let message = one_line(&message.into());
        if !self.quiet && !self.strict {
            eprintln!("warning: {message}");
        }
        self.list.push(message);
    }

    /// The warnings so far, in order.
    pub fn as_slice(&self) -> &[String] {
        &self.list
    }

    /// True when nothing was recorded.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// Under `--strict`, the first warning as a failure (call before writing any output).
    pub fn check(&self) -> Result<(), Failure> {
        match (self.strict, self.list.first()) {
            (true, Some(first)) => {
                let more = match self.list.len() {
                    1 => String::new(),
                    n => format!(
                        " (and {} more warning{})",
                        n - 1,
                        if n == 2 { "" } else { "s" }
                    ),
                };
                Err(Failure::msg(format!("{first}{more} [--strict]")))
            }
            _ => Ok(()),
        }
    }

    /// The warnings as a JSON array, for the output file's `"warnings"` key.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::Value::Array(
            self.list
                .iter()
                .map(|w| serde_json::Value::String(w.clone()))
                .collect(),
        )
    }
}

/// Whether one of the long flags `names` (e.g. `["--l2"]`) was given on this process's
/// command line (as `--flag value` or `--flag=value`, before any `--`): for options whose
/// default cannot be told apart from an explicit value after parsing.
pub fn flag_given(names: &[&str]) -> bool {
    std::env::args_os()
        .skip(1)
        .take_while(|a| a != "--")
        .any(|a| {
            let a = a.to_string_lossy();
            names
                .iter()
                .any(|n| a == *n || a.strip_prefix(n).is_some_and(|rest| rest.starts_with('=')))
        })
}

/// Says on stderr what a long command will run (method, limits, sizes), where progress is shown
/// (on a terminal unless `--quiet`, or with `--progress`), so that off a terminal an error stays
/// the only line a script sees.
pub fn announce(global: super::Global, text: &str) {
    if global.progress {
        eprintln!("{text}");
    }
}

/// Writes a JSON result to `out` (standard output when absent or `-`), atomically for files.
pub fn write_result(
    out: Option<&Path>,
    write: impl FnOnce(&mut dyn Write) -> apprentice::Result<()>,
) -> Result<(), Failure> {
    let path = out.unwrap_or(Path::new("-"));
    if apprentice::io::FileKind::of(path).ok() == Some(apprentice::io::FileKind::Npz) {
        return Err(Failure::writing(
            path,
            Error::Format("this result is a JSON document: use a .json extension or -".into()),
        ));
    }
    // Test hook: pause after the result is written but before the file is renamed into
    // place, so that tests can interrupt a write in progress (tests/cli.rs).
    let pause = std::env::var("APPRENTICE_TEST_WRITE_PAUSE_MS")
        .ok()
        .and_then(|v| v.parse::<u64>().ok());
    apprentice::io::write_output(path, |w| {
        write(w)?;
        if let Some(ms) = pause {
            let _ = w.flush();
            std::thread::sleep(Duration::from_millis(ms));
        }
        Ok(())
    })
    .map_err(|e| Failure::writing(path, e))
}

#[cfg(test)]
mod tests {
    use super::{compact_numbers, kebab, one_line};

    /// By hand: camel case and snake case become kebab case.
    #[test]
    fn kebab_case_of_foreign_names() {
        assert_eq!(kebab("AlmostSolved"), "almost-solved");
        assert_eq!(kebab("Optimal"), "optimal");
        assert_eq!(kebab("max_iterations"), "max-iterations");
    }

    /// The smallest subnormal, 2⁻¹⁰⁷⁴, prints in plain decimal as `0.` followed by 323 zeros and
    /// a 5 (`format!("{}", 5e-324)`, Rust's shortest round-trip digits without an exponent); in a
    /// report it becomes `5e-324`, which reads back as the same number. Short numbers (`1.000000001820636`, 17 characters), integers, versions and
    /// sentence-ending dots are left alone.
    #[test]
    fn long_decimals_are_compacted_and_round_trip() {
        let tiny = f64::from_bits(1);
        let long = format!("row 3 sums to {tiny}, not 1");
        assert_eq!(long.len(), "row 3 sums to , not 1".len() + 2 + 323 + 1);
        let short = one_line(&long);
        assert_eq!(short, "row 3 sums to 5e-324, not 1");
        assert_eq!("5e-324".parse::<f64>().unwrap(), tiny);
        let x = -1.0 / 3.0 * 1e-30;
        let full = format!("{x}");
        assert!(full.len() > 24);
        assert_eq!(compact_numbers(&full).parse::<f64>().unwrap(), x);
        for kept in [
            "sums to 1.000000001820636.",
            "state 12345678901234567890123456 of 3",
            "version 1.2.3",
            "-",
        ] {
            assert_eq!(compact_numbers(kept), kept);
        }
    }
}
