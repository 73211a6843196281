//! The theory table: each file of `proofs/` with the tests its "Tests" section names, and
//! whether each named test function exists in the repository's `tests/` or `src/` (read at run
//! time, so the table describes the tree the report runs in). Without a `proofs/` directory
//! the section says so instead of failing.

use std::fs;
use std::path::{Path, PathBuf};

use serde_json::json;

use super::{table, Event, EventObserver, Section, Settings};
use crate::Result;

/// One proof file and its tests.
#[derive(Debug, Clone, PartialEq)]
pub struct ProofEntry {
    /// File name inside `proofs/`.
    pub file: String,
    /// The file's first heading.
    pub title: String,
    /// Test names of its "Tests" section (backticked identifiers), with whether a
    /// `fn NAME` exists under `tests/` or `src/`.
    pub tests: Vec<(String, bool)>,
    /// Other lines of the Tests section (doc examples, notes), shortened.
    pub notes: Vec<String>,
}

/// The repository root: `settings.repository` if given (and only it), else the current
/// directory if it holds `proofs/`, else the source tree the crate was built from if it still
/// exists there.
pub fn repository_root(settings: &Settings) -> Option<PathBuf> {
    let candidates = match &settings.repository {
        Some(p) => vec![Some(p.clone())],
        None => vec![
            std::env::current_dir().ok(),
            Some(PathBuf::from(env!("CARGO_MANIFEST_DIR"))),
        ],
    };
    candidates
        .into_iter()
        .flatten()
        .find(|p| p.join("proofs").is_dir())
}

fn is_identifier(s: &str) -> bool {
    !s.is_empty()
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && s.chars().any(|c| c == '_')
}

/// The backticked snake-case identifiers of a Markdown "Tests" section (lines after a heading
/// `## Tests` up to the next `## ` heading).
pub fn parse_tests(markdown: &str) -> (Vec<String>, Vec<String>) {
    let mut inside = false;
    let mut names = Vec::new();
    let mut notes = Vec::new();
    for line in markdown.lines() {
        let l = line.trim();
        if let Some(heading) = l.strip_prefix("## ") {
            inside = heading.trim().to_ascii_lowercase().starts_with("test");
            continue;
        }
        if !inside || l.is_empty() {
            continue;
        }
        let mut found = false;
        for (i, part) in l.split('`').enumerate() {
            if i % 2 == 1 && is_identifier(part) && !names.iter().any(|n| n == part) {
                names.push(part.to_string());
                found = true;
            }
        }
        if !found {
            let short: String = l.trim_start_matches("- ").chars().take(100).collect();
            notes.push(short);
        }
    }
    (names, notes)
}

fn collect_sources(dir: &Path, out: &mut String) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let mut paths: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
    paths.sort();
    for p in paths {
        if p.is_dir() {
            collect_sources(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs" || e == "md") {
            if let Ok(s) = fs::read_to_string(&p) {
                out.push_str(&s);
                out.push('\n');
            }
        }
    }
}

/// Reads every proof file under `root/proofs` (README excluded), sorted by name.
pub fn read_proofs(root: &Path) -> Result<Vec<ProofEntry>> {
    let dir = root.join("proofs");
    let mut files: Vec<PathBuf> = fs::read_dir(&dir)
        .map_err(|e| crate::Error::Io {
            context: format!("cannot read {}", dir.display()),
            source: e,
        })?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .filter(|p| p.file_name().is_some_and(|n| n != "README.md"))
        .collect();
    files.sort();
    let mut sources = String::new();
    collect_sources(&root.join("tests"), &mut sources);
    collect_sources(&root.join("src"), &mut sources);
    let mut out = Vec::new();
    for f in files {
        let text = fs::read_to_string(&f).unwrap_or_default();
        let title = text
            .lines()
            .find_map(|l| l.strip_prefix("# "))
            .map(|l| l.trim().to_string())
            .unwrap_or_default();
        let (names, notes) = parse_tests(&text);
        let tests = names
            .into_iter()
            .map(|n| {
                let exists = sources.contains(&format!("fn {n}("));
                (n, exists)
            })
            .collect();
        out.push(ProofEntry {
            file: f
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            title,
            tests,
            notes,
        });
    }
    Ok(out)
}

/// The report section.
pub fn section(settings: &Settings, observer: &mut EventObserver<'_>) -> Result<Section> {
    observer(Event::Step("theory table: reading proofs/"));
    let Some(root) = repository_root(settings) else {
        return Ok(Section {
            key: "theory",
            title: "Theory table: proofs and the tests that check them".into(),
            markdown: "proofs/ not found: run `apprentice report` from the repository root to \
                       list each proof file with the tests that check it.\n"
                .into(),
            json: json!({"found": false, "proofs": []}),
            figures: Vec::new(),
        });
    };
    let proofs = read_proofs(&root)?;
    let rows: Vec<Vec<String>> = proofs
        .iter()
        .map(|p| {
            let tests: Vec<String> = p
                .tests
                .iter()
                .map(|(n, ok)| {
                    if *ok {
                        format!("`{n}`")
                    } else {
                        format!("`{n}` (not found)")
                    }
                })
                .collect();
            vec![
                format!("`{}`", p.file),
                p.title.replace('|', "\\|"),
                if tests.is_empty() {
                    "(none named)".into()
                } else {
                    tests.join(", ")
                },
            ]
        })
        .collect();
    let n_tests: usize = proofs.iter().map(|p| p.tests.len()).sum();
    let missing: Vec<String> = proofs
        .iter()
        .flat_map(|p| {
            p.tests
                .iter()
                .filter(|t| !t.1)
                .map(move |t| format!("{} ({})", t.0, p.file))
        })
        .collect();
    let markdown = format!(
        "Each file of `proofs/` (statement, proof, tight example, numerical check) with the test \
         functions its Tests section names: {np} proofs, {nt} named tests, {nm} not found as a \
         `fn` under `tests/` or `src/`{list}. Doc examples named in a Tests section are not \
         listed. Run them all with `cargo test --release`.\n\n{t}",
        np = proofs.len(),
        nt = n_tests,
        nm = missing.len(),
        list = if missing.is_empty() {
            String::new()
        } else {
            format!(" ({})", missing.join(", "))
        },
        t = table(&["proof", "result", "tests"], &rows),
    );
    Ok(Section {
        key: "theory",
        title: "Theory table: proofs and the tests that check them".into(),
        markdown,
        json: json!({
            "found": true,
            "proofs": proofs.iter().map(|p| json!({"file": p.file, "title": p.title,
                "tests": p.tests.iter().map(|t| json!({"name": t.0, "found": t.1})).collect::<Vec<_>>()})).collect::<Vec<_>>(),
        }),
        figures: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Names come only from the Tests section, once each; prose lines become notes.
    #[test]
    fn parses_the_tests_section_only() {
        let md = "# T\n\n## Proof\n`not_this_one`\n## Tests\n\n- `a_test` (tests/x.rs)\n- `b_test`, `a_test`\n- doc example of `Mdp`\n## Other\n- `c_test`\n";
        let (names, notes) = parse_tests(md);
        assert_eq!(names, vec!["a_test", "b_test"]);
        assert_eq!(notes, vec!["doc example of `Mdp`"]);
    }

    /// A repository without `proofs/` gives a section that says so (no error, no panic).
    #[test]
    fn missing_proofs_directory_is_reported() {
        let dir = std::env::temp_dir().join(format!("apprentice-no-proofs-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let settings = Settings {
            repository: Some(dir.clone()),
            ..Settings::quick()
        };
        let s = section(&settings, &mut |_| {}).unwrap();
        assert!(s.markdown.contains("proofs/ not found"), "{}", s.markdown);
        assert_eq!(s.json["found"], false);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
