//! The `apprentice` command-line tool: parses flags, calls the library, reports one line on
//! failure. See `src/cli/` and docs/formats.md ("Command line").

mod cli;

fn main() {
    std::process::exit(cli::run());
}
