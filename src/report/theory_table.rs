//! The theory table: each file of `proofs/` with the tests its "Tests" section names, and
//! whether each named test function exists in the repository's `tests/` or `src/` (read at run
//! time, so the table describes the tree the report runs in), and the Coq theorems its
//! `Machine-checked:` line names, with whether each is a `Theorem`, `Lemma` or `Corollary` of
//! the named file of `proofs/coq/` (a text check; `make -C proofs/coq` checks the proofs).
//! Without a `proofs/` directory the section says so instead of failing.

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
    /// Coq theorems of its `Machine-checked:` line: (file under `proofs/coq/`, theorem, whether
    /// the file states a theorem of that name).
    pub machine_checked: Vec<(String, String, bool)>,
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

fn is_coq_identifier(s: &str) -> bool {
    !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '\'')
}

/// The Coq theorems a proof file names on its `Machine-checked:` line(s): every backticked
/// identifier, as (file, theorem) with the file the last `proofs/coq/NAME.v` mentioned before
/// it on the line (names before any file are ignored).
pub fn parse_machine_checked(markdown: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for line in markdown.lines() {
        let Some(rest) = line.trim().strip_prefix("Machine-checked:") else {
            continue;
        };
        let mut file: Option<String> = None;
        for (i, part) in rest.split('`').enumerate() {
            if i % 2 == 0 {
                if let Some(at) = part.rfind("proofs/coq/") {
                    let name: String = part[at + "proofs/coq/".len()..]
                        .chars()
                        .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == '.')
                        .collect();
                    file = Some(name.trim_end_matches('.').to_string());
                }
            } else if let (true, Some(f)) = (is_coq_identifier(part), &file) {
                out.push((f.clone(), part.to_string()));
            }
        }
    }
    out
}

/// Whether Coq source `source` states `Theorem NAME`, `Lemma NAME` or `Corollary NAME`.
pub fn coq_theorem_exists(source: &str, name: &str) -> bool {
    ["Theorem", "Lemma", "Corollary"].iter().any(|kw| {
        let key = format!("{kw} {name}");
        source.match_indices(&key).any(|(i, _)| {
            let before_ok = !source[..i]
                .chars()
                .next_back()
                .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_');
            let after_ok = !source[i + key.len()..]
                .chars()
                .next()
                .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == '\'');
            before_ok && after_ok
        })
    })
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
        let machine_checked = parse_machine_checked(&text)
            .into_iter()
            .map(|(file, theorem)| {
                let source = fs::read_to_string(root.join("proofs").join("coq").join(&file))
                    .unwrap_or_default();
                let found = coq_theorem_exists(&source, &theorem);
                (file, theorem, found)
            })
            .collect();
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
            machine_checked,
        });
    }
    Ok(out)
}

/// The table cell: the theorems grouped by file (`Bellman.v`: `a`, `b`), or "—".
fn machine_checked_cell(items: &[(String, String, bool)]) -> String {
    if items.is_empty() {
        return "—".into();
    }
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    for (file, theorem, found) in items {
        let name = if *found {
            format!("`{theorem}`")
        } else {
            format!("`{theorem}` (not found)")
        };
        match groups.iter_mut().find(|g| &g.0 == file) {
            Some(g) => g.1.push(name),
            None => groups.push((file.clone(), vec![name])),
        }
    }
    groups
        .iter()
        .map(|(f, names)| format!("`{f}`: {}", names.join(", ")))
        .collect::<Vec<_>>()
        .join("; ")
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
                machine_checked_cell(&p.machine_checked),
            ]
        })
        .collect();
    let n_tests: usize = proofs.iter().map(|p| p.tests.len()).sum();
    let n_formal = proofs
        .iter()
        .filter(|p| !p.machine_checked.is_empty())
        .count();
    let n_theorems: usize = proofs.iter().map(|p| p.machine_checked.len()).sum();
    let unknown: Vec<String> = proofs
        .iter()
        .flat_map(|p| {
            p.machine_checked
                .iter()
                .filter(|m| !m.2)
                .map(move |m| format!("{}: {} ({})", m.0, m.1, p.file))
        })
        .collect();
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
         listed. Run them all with `cargo test --release`. {nf} proofs name machine-checked Coq \
         theorems ({nth} theorems of `proofs/coq/`, {nu} not found there{ulist}); check them with \
         `make -C proofs/coq`.\n\n{t}",
        np = proofs.len(),
        nt = n_tests,
        nm = missing.len(),
        list = if missing.is_empty() {
            String::new()
        } else {
            format!(" ({})", missing.join(", "))
        },
        nf = n_formal,
        nth = n_theorems,
        nu = unknown.len(),
        ulist = if unknown.is_empty() {
            String::new()
        } else {
            format!(": {}", unknown.join(", "))
        },
        t = table(&["proof", "result", "tests", "machine-checked"], &rows),
    );
    Ok(Section {
        key: "theory",
        title: "Theory table: proofs and the tests that check them".into(),
        markdown,
        json: json!({
            "found": true,
            "proofs": proofs.iter().map(|p| json!({"file": p.file, "title": p.title,
                "tests": p.tests.iter().map(|t| json!({"name": t.0, "found": t.1})).collect::<Vec<_>>(),
                "machine_checked": p.machine_checked.iter().map(|m| json!({"file": m.0, "theorem": m.1, "found": m.2})).collect::<Vec<_>>()})).collect::<Vec<_>>(),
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

    /// The `Machine-checked:` line: each backticked name belongs to the last `proofs/coq/` file
    /// before it; other lines are ignored; the existence check matches whole names only.
    #[test]
    fn parses_the_machine_checked_line() {
        let md = "# T\n\nMachine-checked: proofs/coq/A.v, theorems `t1`, `t2'`; proofs/coq/B.v, \
                  theorem `t3`.\nFormal scope: `not_this_one`.\n## Tests\n- `a_test`\n";
        let got = parse_machine_checked(md);
        let want: Vec<(String, String)> = [("A.v", "t1"), ("A.v", "t2'"), ("B.v", "t3")]
            .iter()
            .map(|(f, t)| (f.to_string(), t.to_string()))
            .collect();
        assert_eq!(got, want);
        let src = "Lemma t10 : True.\nTheorem t1 : True.\nDefinition t3 := 0.";
        assert!(coq_theorem_exists(src, "t1"));
        assert!(!coq_theorem_exists(src, "t"));
        assert!(!coq_theorem_exists(src, "t3"));
        assert_eq!(machine_checked_cell(&[]), "—");
    }

    /// Every Coq theorem that a file of `proofs/` names on its `Machine-checked:` line is a
    /// `Theorem`, `Lemma` or `Corollary` of the named file of `proofs/coq/` (issue 16: the
    /// prose, the report's column and the Coq development name the same theorems; that they are
    /// proved is `make -C proofs/coq`'s job), and the eight results of issue 16 have one.
    #[test]
    fn every_named_coq_theorem_exists() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let proofs = read_proofs(root).unwrap();
        let missing: Vec<String> = proofs
            .iter()
            .flat_map(|p| {
                p.machine_checked
                    .iter()
                    .filter(|m| !m.2)
                    .map(move |m| format!("{}: {} {}", p.file, m.0, m.1))
            })
            .collect();
        assert!(missing.is_empty(), "{missing:?}");
        for f in [
            "proofs/bellman_contraction.md",
            "proofs/value_iteration_error.md",
            "proofs/greedy_policy_loss.md",
            "proofs/macqueen_bounds.md",
            "proofs/policy_evaluation.md",
            "proofs/performance_difference.md",
            "proofs/behaviour_cloning.md",
            "proofs/forward_training.md",
        ] {
            assert!(
                proofs
                    .iter()
                    .any(|p| format!("proofs/{}", p.file) == f && !p.machine_checked.is_empty()),
                "{f} names no Coq theorem"
            );
        }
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
