//! The library's modules stand in layers that follow the method: every `crate::…` path
//! in a module's non-test code names a module of a strictly lower layer, and none
//! reaches up into `lib.rs`'s own items (`crate::GRAVITY` once did, from `simulation`
//! and `identification`: the constant now lives in `geometry`). So the `use` graph
//! between the module folders has no cycle and no upward edge. The command line lives
//! in the binary (`src/main.rs`, `src/cli/`), which the library cannot name.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Each top-level module with its layer: a module may use only lower layers.
const LAYERS: [(&str, u32); 12] = [
    ("geometry", 0),
    ("files", 0),
    ("allocation", 1),
    ("airframe", 2),
    ("isolation", 3),
    ("identification", 3),
    ("simulation", 4),
    ("design", 4),
    ("ftc", 5),
    ("campaign", 6),
    ("proptest", 6),
    ("lib", 7),
];

fn layer(module: &str) -> Option<u32> {
    LAYERS.iter().find(|(m, _)| *m == module).map(|&(_, l)| l)
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).expect("src") {
        let p = e.expect("a directory entry").path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a source file without comments and without its `#[cfg(test)]` modules
/// (tests may use anything).
fn non_test_code(text: &str) -> String {
    let mut code = String::new();
    let mut lines = text.lines().peekable();
    while let Some(line) = lines.next() {
        let t = line.trim_start();
        if t == "#[cfg(test)]" && lines.peek().is_some_and(|n| n.trim_start().starts_with("mod ")) {
            // Skip the module: a declaration (`mod x;`) or its braced body.
            let mut depth = 0i32;
            for body in lines.by_ref() {
                depth += body.matches('{').count() as i32 - body.matches('}').count() as i32;
                if depth <= 0 && (body.contains('}') || body.trim_end().ends_with(';')) {
                    break;
                }
            }
            continue;
        }
        if !t.starts_with("//") {
            code.push_str(line);
            code.push('\n');
        }
    }
    code
}

/// The names `X` of the `crate::X` paths in `code`.
fn crate_paths(code: &str) -> BTreeSet<String> {
    code.match_indices("crate::")
        .filter(|(i, _)| !code[..*i].ends_with(|c: char| c.is_alphanumeric() || c == '_'))
        .map(|(i, m)| code[i + m.len()..].chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect())
        .collect()
}

/// `(from, to)` for every `crate::to` in the non-test code of module `from`.
fn edges() -> BTreeSet<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut out = BTreeSet::new();
    for f in files {
        let rel = f.strip_prefix(&src).expect("under src").to_string_lossy().replace('\\', "/");
        if rel == "main.rs" || rel.starts_with("cli/") {
            continue; // the binary
        }
        let from = rel.split('/').next().expect("a path").trim_end_matches(".rs").to_string();
        let text = std::fs::read_to_string(&f).expect("a source file");
        for to in crate_paths(&non_test_code(&text)) {
            if to != from {
                out.insert((from.clone(), to));
            }
        }
    }
    out
}

#[test]
fn every_module_uses_only_lower_layers() {
    let edges = edges();
    assert!(edges.len() >= 20, "the reader found only {edges:?}");
    let mut wrong = Vec::new();
    for (from, to) in &edges {
        let from_layer = layer(from).unwrap_or_else(|| panic!("module `{from}` has no layer in LAYERS"));
        match layer(to) {
            Some(l) if l < from_layer => {}
            Some(_) => wrong.push(format!("{from} → {to}: not a lower layer")),
            None => wrong.push(format!("{from} → crate::{to}: an item of lib.rs, above every module")),
        }
    }
    assert!(wrong.is_empty(), "upward or sideways edges:\n{}", wrong.join("\n"));
}

/// The reader: comments and test modules do not count, a path is read to its first
/// segment, and an identifier ending in `crate` is not the keyword.
#[test]
fn the_reader_sees_only_non_test_paths() {
    let text = "use crate::allocation::A;\n// crate::ftc in a comment\n#[cfg(test)]\nmod helpers;\nfn f() -> f64 { crate::GRAVITY }\nlet x = mycrate::y;\n#[cfg(test)]\nmod tests {\n    fn g() {\n        crate::simulation::h();\n    }\n}\nuse crate::isolation;\n";
    let paths = crate_paths(&non_test_code(text));
    assert_eq!(paths, ["GRAVITY", "allocation", "isolation"].iter().map(|s| s.to_string()).collect());
}
