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
/// closed forms (THEORY §2.1 and §2.2, evaluated here from the formulas, not from the library).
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
    // Compounding: Forward Training on IL3 costs exactly Tε (THEORY §2.2, u = 1); BC on IL2
    // costs T − (1−ε)(1 − (1−ε)^T)/ε (THEORY §2.1). Both at ε = 1e-4.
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
