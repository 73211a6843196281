//! Command-line interface (clap derive). Each subcommand lives in its own file; this file holds
//! the top-level parser, the exit-status policy and the error reporting.
//!
//! Exit status: 0 success; 1 invalid input or a failed solve, with exactly one line on stderr
//! (`error: FILE: what is wrong`); 2 wrong usage (clap's own report). A panic is a bug: as a
//! last-resort safety net the panic hook prints one `error: internal error ...` line and exits
//! with status 1 (no backtrace).

mod compare;
mod env;
mod evaluate;
mod imitate;
mod irl;
mod irl_bayes;
mod irl_entropy;
mod output;
mod report;
mod sample;
mod solve;

use clap::{Parser, Subcommand};

use output::Failure;

/// Exact tabular methods for MDPs: planning with certified bounds, IRL, imitation learning.
#[derive(Debug, Parser)]
#[command(name = "apprentice", version, about)]
pub struct Cli {
    /// Silence progress output and warnings on stderr (errors are still reported).
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Treat every warning (a fit stopped at its iteration limit, a chosen parameter at the edge
    /// of its grid, a Markov chain too short for its estimate, ...) as an error: exit 1 with the
    /// warning as the error line, and write no output file.
    #[arg(long, global = true)]
    pub strict: bool,
    /// Report progress of long runs on stderr even when it is not a terminal: one line every few
    /// seconds (on a terminal, progress is shown anyway unless `--quiet`).
    #[arg(long, global = true, conflicts_with = "quiet")]
    pub progress: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Solve a model and write its solution (apprentice.solution/1).
    Solve(solve::SolveArgs),
    /// Evaluate a stored policy exactly on a model (apprentice.evaluation/1).
    Evaluate(evaluate::EvaluateArgs),
    /// Generate a benchmark world and write it as an MDP file.
    Env(env::EnvArgs),
    /// Generate a Garnet model and solve it with every available method, printing a table.
    Compare(compare::CompareArgs),
    /// Inverse RL by optimisation: ng-russell, projection, max-margin, mwal (apprentice.reward/1).
    Irl(irl::IrlArgs),
    /// Imitation learning: bc, forward, smile, searn, dagger, aggrevate (apprentice.solution/1).
    Imitate(imitate::ImitateArgs),
    /// Sample seeded demonstrations from a stored policy (apprentice.demos/1, JSON Lines).
    Sample(sample::SampleArgs),
    /// Reproduce the seed experiments: DIR/index.md, DIR/results.json and SVG plots.
    Report(report::ReportArgs),
}

/// Shared switches passed to every subcommand.
#[derive(Debug, Clone, Copy)]
pub struct Global {
    /// Show progress on stderr (when it is a terminal and `--quiet` is off, or with `--progress`).
    pub progress: bool,
    /// Progress off a terminal was asked for (`--progress`): plain lines every few seconds
    /// instead of a redrawn line.
    pub progress_lines: bool,
    /// `--quiet` was given (no reports or warnings on stderr).
    pub quiet: bool,
    /// `--strict` was given: a warning is an error (see [`output::Warnings`]).
    #[allow(dead_code)] // read through output::Warnings as commands adopt it
    pub strict: bool,
}

fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        let place = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!(
            "error: internal error{place}: {} (this is a bug; please report it)",
            output::one_line(&msg)
        );
        std::process::exit(1);
    }));
}

/// Runs the tool and returns the process exit status.
pub fn run() -> i32 {
    install_panic_hook();
    if std::env::var_os("APPRENTICE_TEST_PANIC").is_some() {
        // Test hook: proves that the safety net turns a panic into one line and status 1.
        panic!("panic requested by APPRENTICE_TEST_PANIC");
    }
    let cli = Cli::parse();
    // An unparsable memory budget is refused at once rather than replaced by the default.
    if let Err(e) = apprentice::io::budget::try_memory_budget() {
        eprintln!("error: {}", output::one_line(&output::describe(&e)));
        return 1;
    }
    let terminal = output::stderr_is_terminal();
    let global = Global {
        progress: cli.progress || (!cli.quiet && terminal),
        progress_lines: cli.progress && !terminal,
        quiet: cli.quiet,
        strict: cli.strict,
    };
    let result: Result<(), Failure> = match cli.command {
        Command::Solve(a) => solve::run(a, global),
        Command::Evaluate(a) => evaluate::run(a, global),
        Command::Env(a) => env::run(a, global),
        Command::Compare(a) => compare::run(a, global),
        Command::Sample(a) => sample::run(a, global),
        Command::Irl(a) => irl::run(a, global),
        Command::Imitate(a) => imitate::run(a, global),
        Command::Report(a) => report::run(a, global),
    };
    match result {
        Ok(()) => 0,
        Err(f) => {
            eprintln!("error: {}", output::one_line(&f.message));
            1
        }
    }
}

#[cfg(test)]
mod tests {
    /// clap's own consistency checks over every subcommand: duplicate flag names (e.g. two
    /// flattened option groups both defining `--horizon`), conflicting short options and
    /// dangling `conflicts_with` references fail here instead of misbehaving at run time.
    #[test]
    fn command_line_definition_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
