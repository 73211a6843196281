//! Command-line interface (clap derive). Each subcommand lives in its own file; this file holds
//! the top-level parser, the exit-status policy and the error reporting.
//!
//! Exit status: 0 success; 1 invalid input or a failed solve, with exactly one line on stderr
//! (`error: FILE: what is wrong`); 2 wrong usage (clap's own report). A panic is a bug: as a
//! last-resort safety net the panic hook prints one `error: internal error ...` line and exits
//! with status 1 (no backtrace).

mod certify;
mod compare;
mod convert;
mod env;
mod evaluate;
mod imitate;
mod irl;
mod irl_bayes;
mod irl_common;
mod irl_entropy;
mod output;
mod report;
mod sample;
mod solve;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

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

/// The subcommands. Each one's first doc line is its entry in the top-level `--help`, which
/// therefore names every method (tests/cli.rs checks it).
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Plan on a known model (apprentice.solution/1): vi, gs, pi, mpi, lp, soft, backward; --reward R solves under a learned reward.
    Solve(solve::SolveArgs),
    /// Evaluate exactly any file that holds a policy: solutions, imitation outputs, reward files (their policy or mixture).
    Evaluate(evaluate::EvaluateArgs),
    /// Prove how far any solver's values (.npy, JSON, our solutions) are from optimal, and a policy's loss: exit 0 when within --tolerance.
    Certify(certify::CertifyArgs),
    /// Convert models between .json, .npz and PETSc binary files (madupite's layout), and values to a PETSc Vec.
    Convert(convert::ConvertArgs),
    /// Generate a benchmark world as an MDP file: garnet, gridworlds, objectworld, navigation, seals worlds, imitation families.
    Env(env::EnvArgs),
    /// Generate a Garnet model and solve it with every available method, printing a table.
    Compare(compare::CompareArgs),
    /// Inverse RL (apprentice.reward/1): ng-russell, projection, max-margin, mwal, maxent, mce, mlirl, birl.
    Irl(irl::IrlArgs),
    /// Imitation learning (apprentice.solution/1): bc, forward, smile, searn, dagger, aggrevate.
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

/// Whether standard output was closed when the process started. The Rust runtime reopens a
/// closed standard descriptor on `/dev/null` before `main` (so output would vanish with
/// success); this probe runs earlier, from the ELF `.init_array` like any C constructor.
#[cfg(target_os = "linux")]
mod stdout_probe {
    use std::sync::atomic::{AtomicBool, Ordering};

    pub static CLOSED: AtomicBool = AtomicBool::new(false);

    extern "C" fn probe() {
        // SAFETY: fcntl(1, F_GETFD) only queries the descriptor flags of descriptor 1 (an
        // integer; -1 with EBADF when it is closed) and touches no memory of this process. It
        // runs once, before main, while the process has a single thread.
        if unsafe { libc::fcntl(1, libc::F_GETFD) } == -1 {
            CLOSED.store(true, Ordering::SeqCst);
        }
    }

    #[used]
    #[link_section = ".init_array"]
    static PROBE: extern "C" fn() = probe;
}

/// Lets every single-valued numeric option of every (sub)command take a value starting with
/// `-` (`--tolerance -inf`, `--fail -0.1`, `--seed -1`): clap would otherwise read it as a flag
/// and report a usage error, whereas the command's own range check gives the precise one-line
/// error (exit 1). Options with several values per occurrence are left alone (a hyphen value
/// there would swallow the next flag).
fn negative_numbers_are_values(cmd: clap::Command) -> clap::Command {
    use std::any::TypeId;
    let numeric = [
        TypeId::of::<f64>(),
        TypeId::of::<f32>(),
        TypeId::of::<i64>(),
        TypeId::of::<i32>(),
        TypeId::of::<isize>(),
        TypeId::of::<u64>(),
        TypeId::of::<u32>(),
        TypeId::of::<u16>(),
        TypeId::of::<u8>(),
        TypeId::of::<usize>(),
    ];
    cmd.mut_args(|a| {
        let t = a.get_value_parser().type_id();
        let single = a.get_num_args().is_none_or(|r| r.max_values() <= 1);
        if !a.is_positional()
            && a.get_action().takes_values()
            && single
            && numeric.iter().any(|id| t == *id)
        {
            a.allow_hyphen_values(true)
        } else {
            a
        }
    })
    .mut_subcommands(negative_numbers_are_values)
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
    let matches = negative_numbers_are_values(Cli::command()).get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    #[cfg(target_os = "linux")]
    if stdout_probe::CLOSED.load(std::sync::atomic::Ordering::SeqCst) {
        apprentice::io::atomic::standard_output_was_closed();
    }
    // A run stopped by SIGINT/SIGTERM/SIGHUP removes the temporary of a write in progress.
    apprentice::io::atomic::remove_temporaries_on_signals();
    // An unparsable memory budget is refused at once rather than replaced by the default.
    if let Err(e) = apprentice::budget::try_memory_budget() {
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
        Command::Certify(a) => certify::run(a, global),
        Command::Convert(a) => convert::run(a, global),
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
        super::negative_numbers_are_values(super::Cli::command()).debug_assert();
    }
}
