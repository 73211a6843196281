//! `apprentice report [--out DIR] [--quick] [--sections KEYS]`: runs the report sections of
//! [`apprentice::report`] and writes `DIR/index.md`, `DIR/results.json` and the SVG figures.
//! A progress bar on stderr while it runs (only when stderr is a terminal and `--quiet` is
//! off); one summary line on stderr at the end unless `--quiet`.

use std::path::PathBuf;

use apprentice::report::{write_sections, Event, Settings, SECTIONS};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};

use super::output::Failure;
use super::Global;

/// Arguments of `apprentice report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Output directory (created if missing).
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// Fewer seeds and points (the smoke test; about a minute).
    #[arg(long)]
    pub quick: bool,
    /// Only these sections, comma-separated (apprenticeship, compounding, navigation,
    /// objectworld, planning, theory).
    #[arg(long, value_delimiter = ',')]
    pub sections: Option<Vec<String>>,
}

/// Runs `apprentice report`.
pub fn run(args: ReportArgs, global: Global) -> Result<(), Failure> {
    let settings = if args.quick {
        Settings::quick()
    } else {
        Settings::full()
    };
    let keys: Vec<String> = args
        .sections
        .unwrap_or_else(|| SECTIONS.iter().map(|s| s.0.to_string()).collect());
    let keys: Vec<&str> = keys.iter().map(|s| s.trim()).collect();
    let bar = if global.progress {
        let b = ProgressBar::new(keys.len() as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{elapsed_precise} {bar:30} {pos}/{len} {msg}")
        {
            b.set_style(style);
        }
        b
    } else {
        ProgressBar::hidden()
    };
    let mut observer = |e: Event<'_>| match e {
        Event::Section { index, key, .. } => {
            bar.set_position(index as u64);
            bar.set_message(key.to_string());
        }
        Event::Step(s) => bar.set_message(s.to_string()),
    };
    let summary = write_sections(&args.out, &settings, &keys, &mut observer)
        .map_err(|e| Failure::writing(&args.out, e))?;
    bar.finish_and_clear();
    if !global.quiet {
        eprintln!(
            "report: {} sections, {} figures in {:.1} s → {}",
            summary.sections.len(),
            summary.figures.len(),
            summary.seconds,
            args.out.join("index.md").display()
        );
    }
    Ok(())
}
