//! Keeps `proofs/README.md` honest: every proof file it names exists, every proof
//! file is in the index, and every test it names is a `#[test]` function (plain or inside
//! `proptest!`) in `src/` or `tests/`: a helper `fn` of the same name does not count.

use std::fs;
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// Rows of the index tables: `| claim | proofs/x.md | `test_a`, `test_b` |`.
fn index_rows(root: &Path) -> Vec<(String, Vec<String>)> {
    let text = fs::read_to_string(root.join("proofs/README.md")).unwrap();
    let mut rows = Vec::new();
    for line in text.lines().filter(|l| l.starts_with('|') && l.contains(".md")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let file = cells.iter().find(|c| c.contains(".md")).unwrap();
        let file = file.trim_matches(|c| c == '[' || c == ']' || c == '`');
        let file = file.split("](").last().unwrap().trim_end_matches(')').to_string();
        let last = cells[cells.len() - 2];
        let tests = last.split('`').skip(1).step_by(2).map(str::to_string).collect();
        rows.push((file, tests));
    }
    rows
}

/// Does `source` define `fn name(` with `#[test]` among the attribute and doc-comment
/// lines directly above it?
fn defines_test(source: &str, name: &str) -> bool {
    let needle = format!("fn {name}(");
    let lines: Vec<&str> = source.lines().collect();
    lines.iter().enumerate().any(|(k, line)| {
        let t = line.trim_start();
        if !(t.starts_with(&needle) || t.starts_with(&format!("pub {needle}"))) {
            return false;
        }
        lines[..k]
            .iter()
            .rev()
            .map(|l| l.trim())
            .take_while(|l| l.starts_with("#[") || l.starts_with("//"))
            .any(|l| l == "#[test]")
    })
}

#[test]
fn the_test_detector_accepts_only_test_functions() {
    let src = "/// doc\n#[test]\n#[ignore]\nfn a_test() {}\nfn helper() {}\n#[test]\n\nfn gap() {}\n";
    assert!(defines_test(src, "a_test"));
    assert!(!defines_test(src, "helper"));
    assert!(!defines_test(src, "gap"));
    assert!(!defines_test(src, "missing"));
}

#[test]
fn every_test_named_in_the_proofs_index_exists() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    rust_files(&root.join("src"), &mut files);
    rust_files(&root.join("tests"), &mut files);
    let sources: Vec<String> = files.iter().map(|f| fs::read_to_string(f).unwrap()).collect();
    let rows = index_rows(root);
    assert!(!rows.is_empty(), "proofs/README.md has no index rows");
    for (file, tests) in rows {
        assert!(root.join("proofs").join(&file).exists() || root.join(&file).exists(), "index names missing {file}");
        assert!(!tests.is_empty(), "{file}: the index names no test");
        for t in tests {
            assert!(
                sources.iter().any(|s| defines_test(s, &t)),
                "{file}: test `{t}` named in proofs/README.md is not a #[test] or proptest function"
            );
        }
    }
}

#[test]
fn every_proof_file_is_in_the_index() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let indexed: Vec<String> = index_rows(root).into_iter().map(|(f, _)| f).collect();
    for entry in fs::read_dir(root.join("proofs")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".md") && name != "README.md" {
            assert!(indexed.iter().any(|f| f.ends_with(&name)), "proofs/{name} is not in proofs/README.md");
        }
    }
}
