//! `apprentice report`: the project's seed experiments, reproduced on built-in defaults and
//! written as `index.md` (tables, embedded SVG plots, each section's setup), `results.json`
//! (every number of the tables) and one SVG file per figure.
//!
//! Each section lives in its own file and returns a [`Section`]; [`SECTIONS`] lists them in
//! report order. Sections that compare methods keep their methods in a list of their own (an
//! enum with a `METHODS` table), so a new method is one more entry. [`Settings::quick`] runs
//! fewer seeds and points (the CI smoke test); the full report is the one to read.
//!
//! ```no_run
//! use apprentice::report::{write_report, Settings};
//! let summary = write_report(std::path::Path::new("report"), &Settings::quick(), &mut |_| {})?;
//! assert!(summary.figures.iter().all(|f| f.ends_with(".svg")));
//! # Ok::<(), apprentice::Error>(())
//! ```

pub mod apprenticeship;
pub mod bandwidth;
pub mod compounding;
pub mod navigation;
pub mod objectworld;
pub mod planning;
pub mod plot;
pub mod stats;
pub mod theory_table;

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{json, Value};

use crate::io::write_atomic;
use crate::{Error, Result};

/// How much work the report does.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Settings {
    /// Fewer seeds, sizes and points: the smoke-test report (default false).
    pub quick: bool,
    /// Where to look for `proofs/` and `tests/` (default: the current directory, then the
    /// source tree the binary was built from).
    pub repository: Option<PathBuf>,
}

impl Settings {
    /// The full report.
    pub fn full() -> Self {
        Self::default()
    }
    /// The quick report.
    pub fn quick() -> Self {
        Settings {
            quick: true,
            ..Self::default()
        }
    }
}

/// One figure of a section: a file name (`*.svg`) and its SVG text.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File name inside the report directory.
    pub file: String,
    /// The SVG document.
    pub svg: String,
}

/// What a section produces.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Key in `results.json`.
    pub key: &'static str,
    /// Heading in `index.md`.
    pub title: String,
    /// Markdown body (setup, tables, figure links, reading notes).
    pub markdown: String,
    /// Every number of the tables, machine-readable.
    pub json: Value,
    /// The figures the Markdown embeds.
    pub figures: Vec<Figure>,
}

/// Progress events, for a progress bar.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event<'a> {
    /// Section `index` of `total` starts.
    Section {
        /// 0-based index.
        index: usize,
        /// Number of sections in this run.
        total: usize,
        /// The section's key.
        key: &'a str,
    },
    /// A step inside the running section.
    Step(&'a str),
}

/// The progress callback every section receives.
pub type EventObserver<'a> = dyn FnMut(Event<'_>) + 'a;

/// A section's entry point.
pub type SectionFn = fn(&Settings, &mut EventObserver<'_>) -> Result<Section>;

/// The sections in report order: key and entry point.
pub const SECTIONS: &[(&str, SectionFn)] = &[
    ("apprenticeship", apprenticeship::section),
    ("compounding", compounding::section),
    ("navigation", navigation::section),
    ("objectworld", objectworld::section),
    ("planning", planning::section),
    ("theory", theory_table::section),
];

/// What [`write_report`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Section keys, in order.
    pub sections: Vec<String>,
    /// SVG files written.
    pub figures: Vec<String>,
    /// Wall time of the whole run.
    pub seconds: f64,
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| {
        w.write_all(bytes).map_err(|e| Error::Io {
            context: format!("cannot write {}", path.display()),
            source: e,
        })
    })
}

/// Runs every section of [`SECTIONS`] and writes the report into `dir` (created if missing).
pub fn write_report(
    dir: &Path,
    settings: &Settings,
    observer: &mut EventObserver<'_>,
) -> Result<Summary> {
    let all: Vec<&str> = SECTIONS.iter().map(|s| s.0).collect();
    write_sections(dir, settings, &all, observer)
}

/// Runs the named sections (keys of [`SECTIONS`], in report order whatever the order given)
/// and writes the report into `dir`. An unknown key is an error naming it.
pub fn write_sections(
    dir: &Path,
    settings: &Settings,
    keys: &[&str],
    observer: &mut EventObserver<'_>,
) -> Result<Summary> {
    for k in keys {
        if !SECTIONS.iter().any(|s| s.0 == *k) {
            let known: Vec<&str> = SECTIONS.iter().map(|s| s.0).collect();
            return Err(Error::setting(
                "sections",
                format!("unknown section `{k}` (known: {})", known.join(", ")),
            ));
        }
    }
    let chosen: Vec<&(&str, SectionFn)> = SECTIONS.iter().filter(|s| keys.contains(&s.0)).collect();
    std::fs::create_dir_all(dir).map_err(|e| Error::Io {
        context: format!("cannot create {}", dir.display()),
        source: e,
    })?;
    let start = Instant::now();
    let mut sections = Vec::new();
    let mut seconds = Vec::new();
    for (i, (key, run)) in chosen.iter().enumerate() {
        observer(Event::Section {
            index: i,
            total: chosen.len(),
            key,
        });
        let t = Instant::now();
        sections.push(run(settings, observer)?);
        seconds.push(t.elapsed().as_secs_f64());
    }
    let mut md = String::new();
    let mode = if settings.quick { "quick" } else { "full" };
    let _ = writeln!(md, "# apprentice report\n");
    let _ = writeln!(
        md,
        "Written by `apprentice report{}` (apprentice {}). Every number below is also in \
         [`results.json`](results.json); how to read each section: `docs/reading-the-report.md`. \
         This is the **{mode}** report{}.\n",
        if settings.quick { " --quick" } else { "" },
        env!("CARGO_PKG_VERSION"),
        if settings.quick {
            " (fewer seeds and points than the full one: the smoke test, not the figures to quote)"
        } else {
            ""
        }
    );
    for (s, secs) in sections.iter().zip(&seconds) {
        let _ = writeln!(md, "- [{}](#{}) ({secs:.1} s)", s.title, s.key);
    }
    let mut figures = Vec::new();
    let mut results = serde_json::Map::new();
    for (s, secs) in sections.iter().zip(&seconds) {
        let _ = writeln!(
            md,
            "\n<a id=\"{}\"></a>\n\n## {}\n\n{}",
            s.key,
            s.title,
            s.markdown.trim_end()
        );
        for f in &s.figures {
            write_file(&dir.join(&f.file), f.svg.as_bytes())?;
            figures.push(f.file.clone());
        }
        let mut v = s.json.clone();
        if let Value::Object(m) = &mut v {
            m.insert("seconds".into(), json!(secs));
        }
        results.insert(s.key.into(), v);
    }
    let total = start.elapsed().as_secs_f64();
    let _ = writeln!(md, "\n---\nTotal time {total:.1} s.");
    let doc = json!({
        "format": "apprentice.report/1",
        "quick": settings.quick,
        "version": env!("CARGO_PKG_VERSION"),
        "seconds": total,
        "sections": Value::Object(results),
    });
    let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::Format(e.to_string()))?;
    write_file(&dir.join("results.json"), text.as_bytes())?;
    write_file(&dir.join("index.md"), md.as_bytes())?;
    Ok(Summary {
        sections: sections.iter().map(|s| s.key.to_string()).collect(),
        figures,
        seconds: total,
    })
}

/// A Markdown table from a header and rows.
pub(crate) fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let mut s = format!(
        "| {} |\n|{}\n",
        header.join(" | "),
        "---|".repeat(header.len())
    );
    for r in rows {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    s
}

/// JSON for a float, `null` for NaN or infinity.
pub(crate) fn num(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

/// JSON array of floats (`null` for non-finite entries).
pub(crate) fn nums(x: &[f64]) -> Value {
    Value::Array(x.iter().map(|&v| num(v)).collect())
}

/// Curves over sizes, `perf[method][size][seed]`, as a Markdown table of `mean ± s.e.` (one row
/// per size, one column per method).
pub(crate) fn mean_table(
    first: &str,
    names: &[&str],
    sizes: &[usize],
    perf: &[Vec<Vec<f64>>],
) -> String {
    let mut header = vec![first];
    header.extend(names);
    let rows: Vec<Vec<String>> = sizes
        .iter()
        .enumerate()
        .map(|(j, n)| {
            let mut r = vec![n.to_string()];
            r.extend(perf.iter().map(|p| {
                let (mu, se) = stats::mean_se(&p[j]);
                stats::pm(mu, se, 3)
            }));
            r
        })
        .collect();
    table(&header, &rows)
}

/// The same curves as plot series with standard-error bars.
pub(crate) fn mean_series(
    names: &[&str],
    sizes: &[usize],
    perf: &[Vec<Vec<f64>>],
) -> Vec<plot::Series> {
    names
        .iter()
        .zip(perf)
        .map(|(name, p)| {
            let (pts, se): (Vec<(f64, f64)>, Vec<f64>) = sizes
                .iter()
                .zip(p)
                .map(|(&n, x)| {
                    let (mu, se) = stats::mean_se(x);
                    ((n as f64, mu), se)
                })
                .unzip();
            plot::Series::new(*name, pts).with_errors(se)
        })
        .collect()
}

/// The same curves as JSON: per method its `mean`, `se` and per-seed values.
pub(crate) fn mean_json(names: &[&str], perf: &[Vec<Vec<f64>>]) -> Vec<Value> {
    names
        .iter()
        .zip(perf)
        .map(|(name, p)| {
            let (mean, se): (Vec<f64>, Vec<f64>) = p.iter().map(|x| stats::mean_se(x)).unzip();
            json!({"method": name, "mean": nums(&mean), "se": nums(&se),
                   "per_seed": p.iter().map(|x| nums(x)).collect::<Vec<_>>()})
        })
        .collect()
}
