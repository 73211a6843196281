//! `apprentice report --quick`: the smoke test of the README's main command. Runs the quick
//! report once into a temporary directory and checks the written files: `index.md` references
//! every SVG and every reference exists, each SVG is well-formed XML with an `<svg>` root,
//! `results.json` parses and has every section, and a few of its numbers against closed forms
//! computed here independently.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_apprentice");

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("apprentice-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn svg_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    v.sort();
    v
}

/// The image links `](NAME.svg)` of a Markdown text.
fn svg_links(md: &str) -> Vec<String> {
    let mut v: Vec<String> = md
        .split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next())
        .filter(|l| l.ends_with(".svg"))
        .map(str::to_string)
        .collect();
    v.sort();
    v.dedup();
    v
}

/// The whole quick report: files, links, XML well-formedness, sections, and numbers that have
/// closed forms (docs/theory.md §2.1 and §2.2, evaluated here from the formulas, not from the library).
#[test]
fn quick_report_is_complete_and_well_formed() {
    let dir = temp_dir("quick");
    let out = Command::new(BIN)
        .args(["report", "--quick", "--quiet", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let md = std::fs::read_to_string(dir.join("index.md")).unwrap();
    let files = svg_files(&dir);
    assert!(files.len() >= 6, "figures: {files:?}");
    assert_eq!(svg_links(&md), files, "index.md links vs SVG files written");
    for f in &files {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg", "{f}");
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    assert_eq!(json["quick"], true);
    for key in [
        "apprenticeship",
        "compounding",
        "navigation",
        "objectworld",
        "planning",
        "theory",
    ] {
        assert!(json["sections"][key].is_object(), "section {key} missing");
        assert!(
            md.contains(&format!("<a id=\"{key}\"></a>")),
            "index.md lacks {key}"
        );
    }
    // Compounding: Forward Training on IL3 costs exactly Tε (docs/theory.md §2.2, u = 1); BC on IL2
    // costs T − (1−ε)(1 − (1−ε)^T)/ε (docs/theory.md §2.1). Both at ε = 1e-4.
    let s = &json["sections"]["compounding"];
    let ts: Vec<f64> = s["horizons"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .collect();
    let curve = |label: &str| -> Vec<f64> {
        s["curves"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["curve"] == label)
            .unwrap_or_else(|| panic!("no curve {label}"))["gaps"]
            .as_array()
            .unwrap()
            .iter()
            .map(|g| g.as_f64().unwrap())
            .collect()
    };
    let eps = 1e-4f64;
    for (t, g) in ts.iter().zip(curve("Forward on IL3")) {
        assert!((g - t * eps).abs() <= 1e-12 * t, "T = {t}: {g}");
    }
    for (t, g) in ts.iter().zip(curve("BC on IL2")) {
        let closed = t - (1.0 - eps) * (1.0 - (1.0 - eps).powf(*t)) / eps;
        assert!(
            (g - closed).abs() <= 1e-9 * closed.max(1e-3),
            "T = {t}: {g} vs {closed}"
        );
    }
    // Apprenticeship: normalised performance is finite for every method and size, one entry
    // per size.
    let sizes = json["sections"]["apprenticeship"]["setup"]["sizes"]
        .as_array()
        .unwrap()
        .len();
    for m in json["sections"]["apprenticeship"]["discounted"]
        .as_array()
        .unwrap()
    {
        let mean = m["mean"].as_array().unwrap();
        assert_eq!(mean.len(), sizes);
        assert!(
            mean.iter().all(|x| x.as_f64().is_some_and(f64::is_finite)),
            "{m}"
        );
    }
    // Theory table: one entry per proof file (README excluded), counted here from the tree.
    let proofs = std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("proofs"))
        .unwrap()
        .flatten()
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.ends_with(".md") && n != "README.md"
        })
        .count();
    assert_eq!(
        json["sections"]["theory"]["proofs"]
            .as_array()
            .unwrap()
            .len(),
        proofs
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An unknown section is a usage error of the input kind: status 1, one line naming it.
#[test]
fn unknown_section_is_one_line_error() {
    let dir = temp_dir("bad");
    let out = Command::new(BIN)
        .args([
            "report",
            "--quick",
            "--sections",
            "compounding,nonsense",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("nonsense"), "{err}");
    assert!(!dir.join("index.md").exists());
}

// ---------------------------------------------------------------------------------------------
// Dangling references: every document a file of the repository cites must be in the repository.

/// Directories scanned (with `README.md` at the root) and the file kinds read in them.
const SCAN_DIRS: [&str; 5] = ["src", "tests", "benches", "docs", "proofs"];
const SCAN_EXTENSIONS: [&str; 4] = ["rs", "md", "py", "sh"];
/// Output of `benches/peers/run.sh`, not documentation.
const SKIP_DIRS: [&str; 1] = ["benches/peers/results"];
/// Names of files the programs write (`apprentice report`: `index.md`, `results.json`, the SVG
/// figures; `benches/peers/run.sh`: `LATEST.md`): a mention of one is not a reference.
const GENERATED: [&str; 3] = ["index.md", "LATEST.md", "results.json"];
/// The documents with numbered sections, each with its anchor prefix: in `docs/theory.md`,
/// §1.4 has the anchor `<a id="s1-4">`; in `docs/environments.md`, §3 has `<a id="e3">`.
const SECTIONED: [(&str, char); 3] = [
    ("docs/theory.md", 's'),
    ("docs/environments.md", 'e'),
    ("docs/formats.md", 'f'),
];
/// Authors and works whose own sections may be cited (`Puterman 1994 §6.9`).
const EXTERNAL: [&str; 15] = [
    "Puterman",
    "Vehtari",
    "Gelman",
    "BDA3",
    "Nocedal",
    "Wright",
    "Higham",
    "Knuth",
    "Cesa-Bianchi",
    "Shalev-Shwartz",
    "Ng & Russell",
    "Abbeel & Ng",
    "ICML 2000",
    "seed report",
    "the paper",
];

/// How a line takes part in a paragraph: comment lines of one kind (`//!`, `///`, `//`, `#`)
/// and Markdown prose lines continue a paragraph until a blank line or a change of kind; code
/// lines, Markdown table rows and headings are paragraphs of their own.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum LineKind {
    Inner,
    Outer,
    Comment,
    Hash,
    Prose,
    Alone,
}

/// The kind of a line of a file with extension `ext`, and its text after the comment leader.
fn line_kind<'a>(ext: &str, line: &'a str) -> (LineKind, &'a str) {
    let t = line.trim_start();
    match ext {
        "rs" => {
            if let Some(r) = t.strip_prefix("//!") {
                (LineKind::Inner, r)
            } else if let Some(r) = t.strip_prefix("///") {
                (LineKind::Outer, r)
            } else if let Some(r) = t.strip_prefix("//") {
                (LineKind::Comment, r)
            } else {
                (LineKind::Alone, line)
            }
        }
        "md" => {
            if t.starts_with('|') || t.starts_with('#') {
                (LineKind::Alone, line)
            } else {
                (LineKind::Prose, line)
            }
        }
        _ => match t.strip_prefix('#') {
            Some(r) => (LineKind::Hash, r),
            None => (LineKind::Alone, line),
        },
    }
}

/// Byte offset just past the last occurrence of `needle` in `hay` that does not continue a
/// word on its left.
fn last_mention(hay: &str, needle: &str) -> Option<usize> {
    hay.match_indices(needle)
        .filter(|(i, _)| {
            !hay[..*i]
                .chars()
                .next_back()
                .is_some_and(|c| c.is_alphanumeric() || c == '_')
        })
        .map(|(i, m)| i + m.len())
        .last()
}

/// The section number `1.4` (and a range end) after a `§` at the start of `s`, with the text
/// after it; `None` when no digit follows.
fn section_number(s: &str) -> Option<(String, Option<String>, &str)> {
    fn number(s: &str) -> Option<(String, &str)> {
        let mut end = 0;
        let b = s.as_bytes();
        while end < b.len() && b[end].is_ascii_digit() {
            end += 1;
        }
        if end == 0 {
            return None;
        }
        while end + 1 < b.len() && b[end] == b'.' && b[end + 1].is_ascii_digit() {
            end += 1;
            while end < b.len() && b[end].is_ascii_digit() {
                end += 1;
            }
        }
        Some((s[..end].to_string(), &s[end..]))
    }
    let (first, rest) = number(s.strip_prefix(' ').unwrap_or(s))?;
    for dash in ["–", "-"] {
        if let Some(r) = rest.strip_prefix(dash) {
            if let Some((second, rest)) = number(r.strip_prefix('§').unwrap_or(r)) {
                return Some((first, Some(second), rest));
            }
        }
    }
    Some((first, None, rest))
}

/// The sections of a sectioned document, from its explicit anchors.
fn anchored_sections(text: &str, prefix: char) -> Vec<String> {
    let key = format!("<a id=\"{prefix}");
    text.match_indices(&key)
        .filter_map(|(i, _)| {
            let rest = &text[i + key.len()..];
            let id = &rest[..rest.find('"')?];
            (!id.is_empty() && id.chars().all(|c| c.is_ascii_digit() || c == '-'))
                .then(|| id.replace('-', "."))
        })
        .collect()
}

/// What the checker knows about the repository: its root and the sections of each sectioned
/// document.
struct RefIndex {
    root: PathBuf,
    sections: Vec<(&'static str, Vec<String>)>,
}

impl RefIndex {
    fn load(root: &Path) -> RefIndex {
        let sections = SECTIONED
            .iter()
            .map(|&(doc, prefix)| {
                let text = std::fs::read_to_string(root.join(doc)).unwrap_or_default();
                (doc, anchored_sections(&text, prefix))
            })
            .collect();
        RefIndex {
            root: root.canonicalize().unwrap(),
            sections,
        }
    }

    /// Whether `target` names a file or directory of the repository, relative to the
    /// directory of the mentioning file `rel` or to the root.
    fn resolves(&self, rel: &str, target: &str) -> bool {
        let base = Path::new(rel).parent().unwrap_or(Path::new(""));
        [self.root.join(base).join(target), self.root.join(target)]
            .iter()
            .any(|p| p.canonicalize().is_ok_and(|c| c.starts_with(&self.root)))
    }
}

/// The offenders of one file (`rel` relative to the root), each as `rel:line: text (why)`.
///
/// The rule, exactly:
/// 1. *File mentions.* Every token naming a Markdown file (a path of letters, digits, `_`, `-`,
///    `.`, `/` ending in `.md` and not continued by a letter or digit) must resolve to a file of the
///    repository, relative to the mentioning file's directory or to the root; a path leaving
///    the repository (such as `../elsewhere/...`) fails. The short names of the sectioned
///    documents (`theory.md` for `docs/theory.md`), names of generated files ([`GENERATED`])
///    and parts of URLs are exempt.
/// 2. *Links.* In Markdown files and Rust doc comments (`//!`, `///`), outside inline code,
///    every link target `](TARGET)` that looks like a path (has a `.` or `/`, no `::`, no URL
///    scheme, not a bare `#fragment`) must resolve the same way; a `#fragment` into a sectioned
///    document must be one of its anchors.
/// 3. *Sections.* Every `§` followed by a number (as in `docs/theory.md §1.4`, `§2.3–2.4`,
///    `§1–§3`) names the
///    document mentioned nearest before it in the same paragraph (see [`LineKind`]), among the
///    sectioned documents ([`SECTIONED`], written `docs/theory.md` or `theory.md`) and the
///    external works ([`EXTERNAL`]). A sectioned document must have the section (both ends of a
///    range); an external work is not checked; a `§N of the paper` is external. Without either,
///    a `§` inside `docs/theory.md` or `docs/environments.md` means that document; anywhere else
///    it is an offender.
fn reference_offenders(index: &RefIndex, rel: &str, text: &str) -> Vec<String> {
    let ext = rel.rsplit('.').next().unwrap_or("");
    let own = SECTIONED.iter().map(|s| s.0).find(|d| *d == rel);
    let mut out = Vec::new();
    let mut para = String::new();
    let mut para_kind = LineKind::Alone;
    for (i, line) in text.lines().enumerate() {
        let mut bad = |why: String| out.push(format!("{rel}:{}: {} ({why})", i + 1, line.trim()));
        let (kind, content) = line_kind(ext, line);
        if kind == LineKind::Alone || kind != para_kind || content.trim().is_empty() {
            para.clear();
        }
        para_kind = kind;

        // 1. File mentions.
        for (at, _) in line.match_indices(".md") {
            let after = &line[at + 3..];
            if after
                .chars()
                .next()
                .is_some_and(|c| c.is_alphanumeric() || c == '_')
            {
                continue;
            }
            let start = line[..at]
                .rfind(|c: char| !(c.is_alphanumeric() || "_-./".contains(c)))
                .map_or(0, |j| j + line[j..].chars().next().unwrap().len_utf8());
            let token = &line[start..at + 3];
            let stem = &line[start..at];
            if !stem
                .chars()
                .next_back()
                .is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '-')
                || line[..start].ends_with(':')
            {
                continue;
            }
            let name = token.rsplit('/').next().unwrap();
            let short = SECTIONED
                .iter()
                .any(|(d, _)| d.strip_prefix("docs/") == Some(token));
            if !GENERATED.contains(&name) && !short && !index.resolves(rel, token) {
                bad(format!("`{token}` is not a file of the repository"));
            }
        }

        // 2. Links (prose and doc comments only, inline code removed).
        if matches!(kind, LineKind::Prose | LineKind::Inner | LineKind::Outer) {
            let prose: String = content
                .split('`')
                .enumerate()
                .filter(|(j, _)| j % 2 == 0)
                .map(|(_, s)| s)
                .collect::<Vec<_>>()
                .join(" ");
            for (at, _) in prose.match_indices("](") {
                let rest = &prose[at + 2..];
                let target = rest[..rest.find([')', ' ']).unwrap_or(rest.len())]
                    .trim_start_matches('<')
                    .trim_end_matches('>');
                let (path, fragment) = target.split_once('#').unwrap_or((target, ""));
                let url = ["http:", "https:", "mailto:"]
                    .iter()
                    .any(|s| target.starts_with(s));
                if url
                    || path.is_empty()
                    || path.contains("::")
                    || !(path.contains('.') || path.contains('/'))
                {
                    continue;
                }
                let name = path.rsplit('/').next().unwrap();
                if GENERATED.contains(&name) || name.ends_with(".svg") {
                    continue;
                }
                if !index.resolves(rel, path) {
                    bad(format!(
                        "link target `{path}` is not a file of the repository"
                    ));
                    continue;
                }
                let sectioned = SECTIONED.iter().zip(&index.sections).find(|((doc, _), _)| {
                    let file = doc.rsplit('/').next().unwrap();
                    path == *doc || path.ends_with(&format!("/{file}")) || path == file
                });
                if let (Some(((_, prefix), (_, secs))), false) = (sectioned, fragment.is_empty()) {
                    let ok = fragment
                        .strip_prefix(*prefix)
                        .is_some_and(|n| secs.contains(&n.replace('-', ".")));
                    if !ok {
                        bad(format!("anchor `#{fragment}` is not a section of `{path}`"));
                    }
                }
            }
        }

        // 3. Section references.
        let joined_start = para.len() + 1;
        para.push(' ');
        para.push_str(content);
        for (at, _) in content.match_indices('§') {
            let Some((first, second, after)) = section_number(&content[at + '§'.len_utf8()..])
            else {
                continue;
            };
            if after.starts_with(" of the paper") {
                continue;
            }
            let context = &para[..joined_start + at];
            let nearest = SECTIONED
                .iter()
                .filter_map(|&(d, _)| {
                    let file = d.rsplit('/').next().unwrap();
                    last_mention(context, file).map(|p| (p, Some(d)))
                })
                .chain(
                    EXTERNAL
                        .iter()
                        .filter_map(|e| last_mention(context, e).map(|p| (p, None))),
                )
                .max_by_key(|(p, _)| *p);
            let doc = match nearest {
                Some((_, Some(d))) => d,
                Some((_, None)) => continue,
                None => match own {
                    Some(d) if d != "docs/formats.md" => d,
                    _ => {
                        bad(format!("§{first} names no document"));
                        continue;
                    }
                },
            };
            let secs = &index.sections.iter().find(|(d, _)| *d == doc).unwrap().1;
            for n in std::iter::once(&first).chain(second.as_ref()) {
                if !secs.contains(n) {
                    bad(format!("{doc} has no §{n}"));
                }
            }
        }
    }
    out
}

/// The files the reference check reads, relative to the root, sorted.
fn scanned_files(root: &Path) -> Vec<String> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap().flatten() {
            let p = e.path();
            let rel = p
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            if p.is_dir() {
                if !SKIP_DIRS.contains(&rel.as_str()) {
                    walk(root, &p, out);
                }
            } else if SCAN_EXTENSIONS
                .iter()
                .any(|x| rel.ends_with(&format!(".{x}")))
            {
                out.push(rel);
            }
        }
    }
    let mut out = vec!["README.md".to_string()];
    for d in SCAN_DIRS {
        walk(root, &root.join(d), &mut out);
    }
    out.sort();
    out
}

/// No dangling reference anywhere (issue 18): every mention of a Markdown file, every link and
/// every `§` of `src/`, `tests/`, `benches/`, `docs/`, `proofs/` and `README.md` resolves, by
/// the rule of [`reference_offenders`]. The failure lists every offender as `file:line: text`.
#[test]
fn no_dangling_references() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let index = RefIndex::load(root);
    for (doc, secs) in &index.sections {
        if *doc != "docs/formats.md" {
            assert!(
                secs.len() > 5,
                "{doc}: only {} anchored sections",
                secs.len()
            );
        }
    }
    let files = scanned_files(root);
    assert!(files.len() > 100, "only {} files scanned", files.len());
    let offenders: Vec<String> = files
        .iter()
        .flat_map(|rel| {
            let text = std::fs::read_to_string(root.join(rel)).unwrap();
            reference_offenders(&index, rel, &text)
        })
        .collect();
    assert!(
        offenders.is_empty(),
        "{} dangling references:\n{}",
        offenders.len(),
        offenders.join("\n")
    );
}

/// The checker fails on each kind of dangling reference and accepts the allowed forms. Inputs
/// are written by hand; the `§` and `.` of the inputs are escapes so that this file itself
/// holds no such reference.
#[test]
fn reference_checker_flags_each_kind_of_dangling_reference() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let index = RefIndex::load(root);
    let check = |rel: &str, text: &str| reference_offenders(&index, rel, text).len();
    // Allowed.
    assert_eq!(
        check(
            "src/a.rs",
            "//! See docs/theory.md \u{a7}1.4 and \u{a7}2.5."
        ),
        0
    );
    assert_eq!(
        check(
            "src/a.rs",
            "/// theory.md \u{a7}2.3\u{2013}2.4, then\n/// \u{a7}4.8."
        ),
        0
    );
    assert_eq!(
        check("src/a.rs", "// docs/environments.md \u{a7}1\u{2013}\u{a7}3"),
        0
    );
    assert_eq!(
        check(
            "src/a.rs",
            "// Puterman 1994 \u{a7}6.9; \u{a7}5 of the paper"
        ),
        0
    );
    assert_eq!(check("docs/theory.md", "as in \u{a7}1.4"), 0);
    assert_eq!(
        check(
            "docs/x\x2emd",
            "[t](theory.md#s1-4), [p](../proofs/README\x2emd)"
        ),
        0
    );
    assert_eq!(check("src/a.rs", "let d = dir.join(\"index\x2emd\");"), 0);
    // Dangling.
    assert_eq!(
        check("src/a.rs", "// see \u{a7}1.4"),
        1,
        "no document named"
    );
    assert_eq!(
        check("src/a.rs", "// THEOR\x59 \u{a7}1.4"),
        1,
        "a document outside the repository"
    );
    assert_eq!(
        check("src/a.rs", "// docs/theory.md \u{a7}9.9"),
        1,
        "no such section"
    );
    assert_eq!(
        check("src/a.rs", "// theory.md \u{a7}1.1\u{2013}1.99"),
        1,
        "range end"
    );
    assert_eq!(
        check("src/a.rs", "// environments.md \u{a7}1.4"),
        1,
        "wrong document"
    );
    assert_eq!(
        check("src/a.rs", "// docs/theory.md \u{a7}1.4\n\n// \u{a7}1.5"),
        1,
        "new paragraph"
    );
    assert_eq!(
        check(
            "src/a.rs",
            "/// docs/theory.md \u{a7}1.4\nfn f() {} // \u{a7}1.5"
        ),
        1
    );
    assert_eq!(check("src/a.rs", "//! FORMATS\x2emd"), 1, "missing file");
    assert_eq!(
        check("docs/x\x2emd", "see `../elsewhere/FORMATS\x2emd`"),
        1,
        "outside the repository"
    );
    assert_eq!(
        check("docs/x\x2emd", "[f](../../x/README\x2emd)"),
        2,
        "the mention and the link leave the repository"
    );
    assert_eq!(
        check("docs/x\x2emd", "[t](theory.md#s9-9)"),
        1,
        "missing anchor"
    );
    assert_eq!(
        check("src/a.rs", "/// [l](nowhere/file.txt)"),
        1,
        "missing link target"
    );
}

/// Each anchor of a sectioned document sits right before the heading of the section it
/// names (in docs/theory.md, `<a id="s1-4"></a>` then a heading starting `### §1.4`), and no section is anchored
/// twice: the anchors the checker trusts are the sections a reader sees.
#[test]
fn section_anchors_match_headings() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (doc, prefix) in [("docs/theory.md", 's'), ("docs/environments.md", 'e')] {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        let mut seen = Vec::new();
        for (i, l) in lines.iter().enumerate() {
            let key = format!("<a id=\"{prefix}");
            let Some(rest) = l.strip_prefix(&key) else {
                continue;
            };
            let id = &rest[..rest.find('"').unwrap()];
            if !id.chars().all(|c| c.is_ascii_digit() || c == '-') {
                continue;
            }
            let n = id.replace('-', ".");
            let heading = lines.get(i + 1).copied().unwrap_or("");
            let title = heading.trim_start_matches('#').trim_start();
            assert!(
                heading.starts_with('#') && title.starts_with(&format!("\u{a7}{n} ")),
                "{doc}:{}: anchor {id} is followed by {heading:?}",
                i + 1
            );
            assert!(!seen.contains(&n), "{doc}: section {n} anchored twice");
            seen.push(n);
        }
        assert!(seen.len() >= 7, "{doc}: {} anchors", seen.len());
    }
}

// ---------------------------------------------------------------------------------------------
// Import circles (issue 18: "no import circle between source files").

/// Module path of each library source file (`src/a/b.rs` and `src/a/b/mod.rs` → `["a", "b"]`,
/// `src/lib.rs` → `[]`); the binary's `main.rs` is its own crate root and is left out.
fn module_files(root: &Path) -> std::collections::BTreeMap<Vec<String>, PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let src = root.join("src");
    let mut paths = Vec::new();
    walk(&src, &mut paths);
    let mut out = std::collections::BTreeMap::new();
    for p in paths {
        let rel = p.strip_prefix(&src).unwrap().with_extension("");
        let mut parts: Vec<String> = rel
            .components()
            .map(|c| c.as_os_str().to_string_lossy().into_owned())
            .collect();
        match parts.as_slice() {
            [m] if m == "main" => continue,
            [m] if m == "lib" => parts.clear(),
            _ if parts.last().is_some_and(|m| m == "mod") => {
                parts.pop();
            }
            _ => {}
        }
        out.insert(parts, p);
    }
    out
}

/// The code of a file without comments, string contents and its test module (everything from
/// the first `#[cfg(test)]`): only what the library itself compiles.
fn code_only(text: &str) -> String {
    let text = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let line = match line.find("//") {
            Some(i) => &line[..i],
            None => line,
        };
        let mut in_str = false;
        let mut prev = ' ';
        for ch in line.chars() {
            if ch == '"' && prev != '\\' && prev != '\'' {
                in_str = !in_str;
                out.push('"');
            } else if !in_str {
                out.push(ch);
            }
            prev = ch;
        }
        out.push('\n');
    }
    out
}

/// Expands a use tree (`a::{b, c::{d, e}}`) into its paths (`a::b`, `a::c::d`, `a::c::e`).
fn expand_use_tree(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        let path = tree.split(" as ").next().unwrap().trim();
        return vec![path.to_string()];
    };
    let prefix = tree[..open].trim_end_matches("::").trim();
    let inner = &tree[open + 1..tree.rfind('}').unwrap()];
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, ch) in inner.char_indices() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
        .into_iter()
        .filter(|p| !p.trim().is_empty())
        .flat_map(expand_use_tree)
        .map(|p| match p.as_str() {
            "self" => prefix.to_string(),
            _ => format!("{prefix}::{p}"),
        })
        .collect()
}

/// The paths a file uses (not re-exports: `pub use` only names an item), from its `use`
/// statements and from paths written inline (`crate::x::f()`, `super::y::T`).
fn used_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut i = 0;
    let boundary = |j: usize| {
        j == 0 || !(bytes[j - 1].is_ascii_alphanumeric() || b"_:".contains(&bytes[j - 1]))
    };
    while i < code.len() {
        let rest = &code[i..];
        if rest.starts_with("use ") && boundary(i) {
            let end = rest.find(';').unwrap_or(rest.len());
            let stmt_start = code[..i].rfind([';', '{', '}']).map_or(0, |j| j + 1);
            let head = code[stmt_start..i].trim();
            let head = head.rsplit(']').next().unwrap().trim();
            if !head.starts_with("pub") {
                out.extend(expand_use_tree(&rest[4..end]));
            }
            i += end.max(1);
            continue;
        }
        for key in ["crate::", "super::"] {
            if rest.starts_with(key) && boundary(i) {
                let len = rest
                    .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .unwrap_or(rest.len());
                out.push(rest[..len].trim_end_matches(':').to_string());
            }
        }
        i += rest.chars().next().unwrap().len_utf8();
    }
    out
}

/// The file-level import graph: an edge `a → b` when file `a` uses an item of file `b` (a path
/// is resolved to the deepest module that is a file; an item a `mod.rs` re-exports from its
/// child `c` with `pub use c::…` is resolved to `c`).
fn import_graph(
    root: &Path,
) -> std::collections::BTreeMap<Vec<String>, std::collections::BTreeSet<Vec<String>>> {
    let files = module_files(root);
    let codes: std::collections::BTreeMap<_, _> = files
        .iter()
        .map(|(m, p)| (m.clone(), code_only(&std::fs::read_to_string(p).unwrap())))
        .collect();
    let mut graph = std::collections::BTreeMap::new();
    for (module, code) in &codes {
        let mut targets = std::collections::BTreeSet::new();
        for path in used_paths(code) {
            let mut segs: Vec<&str> = path.split("::").collect();
            let mut full: Vec<String> = match segs.first() {
                Some(&"crate") => {
                    segs.remove(0);
                    Vec::new()
                }
                Some(&"super") => {
                    let mut base = module.clone();
                    while segs.first() == Some(&"super") {
                        base.pop();
                        segs.remove(0);
                    }
                    base
                }
                Some(&"self") => {
                    segs.remove(0);
                    module.clone()
                }
                _ => continue,
            };
            full.extend(segs.iter().map(|s| s.to_string()));
            let Some(k) = (0..=full.len())
                .rev()
                .find(|&k| files.contains_key(&full[..k]))
            else {
                continue;
            };
            let mut target = full[..k].to_vec();
            if let Some(name) = full.get(k) {
                let reexport = codes[&target]
                    .split(';')
                    .filter_map(|stmt| {
                        let stmt = stmt.trim();
                        let tree = stmt
                            .strip_prefix("pub use ")
                            .or_else(|| stmt.strip_prefix("pub(crate) use "))?;
                        let child = tree.split("::").next()?.trim().to_string();
                        let names = expand_use_tree(tree);
                        names
                            .iter()
                            .any(|p| p.rsplit("::").next() == Some(name.as_str()))
                            .then_some(child)
                    })
                    .find(|child| {
                        let mut c = target.clone();
                        c.push(child.clone());
                        files.contains_key(&c)
                    });
                if let Some(child) = reexport {
                    target.push(child);
                }
            }
            if &target != module {
                targets.insert(target);
            }
        }
        graph.insert(module.clone(), targets);
    }
    graph
}

/// The strongly connected components with more than one file (Tarjan's algorithm).
fn import_circles(
    graph: &std::collections::BTreeMap<Vec<String>, std::collections::BTreeSet<Vec<String>>>,
) -> Vec<Vec<String>> {
    struct State<'g> {
        graph: &'g std::collections::BTreeMap<Vec<String>, std::collections::BTreeSet<Vec<String>>>,
        index: std::collections::HashMap<&'g [String], (usize, usize)>,
        stack: Vec<&'g [String]>,
        on: std::collections::HashSet<&'g [String]>,
        next: usize,
        out: Vec<Vec<String>>,
    }
    fn visit<'g>(st: &mut State<'g>, v: &'g [String]) {
        st.index.insert(v, (st.next, st.next));
        st.next += 1;
        st.stack.push(v);
        st.on.insert(v);
        for w in st.graph.get(v).into_iter().flatten() {
            let w: &'g [String] = w;
            if !st.index.contains_key(w) {
                visit(st, w);
                let lw = st.index[w].1;
                let e = st.index.get_mut(v).unwrap();
                e.1 = e.1.min(lw);
            } else if st.on.contains(w) {
                let iw = st.index[w].0;
                let e = st.index.get_mut(v).unwrap();
                e.1 = e.1.min(iw);
            }
        }
        let (i, low) = st.index[v];
        if i == low {
            let mut comp = Vec::new();
            loop {
                let w = st.stack.pop().unwrap();
                st.on.remove(w);
                comp.push(if w.is_empty() {
                    "lib".to_string()
                } else {
                    w.join("/")
                });
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                st.out.push(comp);
            }
        }
    }
    let mut st = State {
        graph,
        index: Default::default(),
        stack: Vec::new(),
        on: Default::default(),
        next: 0,
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !st.index.contains_key(v.as_slice()) {
            visit(&mut st, v);
        }
    }
    st.out
}

/// No two source files of the library import each other, directly or through others
/// (docs/design.md: a piece two files share lives in a third). The failure lists each circle
/// and its edges.
#[test]
fn no_import_circles() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let graph = import_graph(root);
    assert!(graph.len() > 100, "only {} files", graph.len());
    let circles = import_circles(&graph);
    let described: Vec<String> = circles
        .iter()
        .map(|c| {
            let edges: Vec<String> = graph
                .iter()
                .filter(|(v, _)| c.contains(&v.join("/")))
                .flat_map(|(v, ws)| {
                    ws.iter()
                        .filter(|w| c.contains(&w.join("/")))
                        .map(move |w| format!("{} -> {}", v.join("/"), w.join("/")))
                })
                .collect();
            format!("{c:?}: {}", edges.join(", "))
        })
        .collect();
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        described.join("\n")
    );
}

/// The checker finds what it must: a use tree expands to every path, `pub use` is not a use,
/// and a two-file circle written by hand is one component (inputs by hand; expected by
/// reading them).
#[test]
fn import_checker_sees_circles() {
    assert_eq!(
        expand_use_tree("crate::a::{b, c::{d, e as f}, self}"),
        [
            "crate::a::b",
            "crate::a::c::d",
            "crate::a::c::e",
            "crate::a"
        ]
    );
    let code = code_only(
        "use super::x::T;\npub use crate::y::U;\nfn f() { crate::z::g(); } // crate::w\n",
    );
    assert_eq!(used_paths(&code), ["super::x::T", "crate::z::g"]);
    let m = |s: &str| s.split('/').map(String::from).collect::<Vec<_>>();
    let mut g = std::collections::BTreeMap::new();
    g.insert(m("a/b"), [m("a/c")].into_iter().collect());
    g.insert(m("a/c"), [m("a/d")].into_iter().collect());
    g.insert(m("a/d"), [m("a/b")].into_iter().collect());
    g.insert(m("e"), [m("a/b")].into_iter().collect());
    assert_eq!(import_circles(&g), vec![vec!["a/b", "a/c", "a/d"]]);
}
