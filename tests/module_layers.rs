//! The library's modules stand in layers that follow the method: every `crate::…` path
//! in a module's non-test code names a module of a strictly lower layer, and none
//! reaches up into `lib.rs`'s own items (`crate::GRAVITY` once did, from `simulation`
//! and `identification`: the constant now lives in `geometry`). So the `use` graph
//! between the module folders has no cycle and no upward edge. The command line lives
//! in the binary (`src/main.rs`, `src/cli/`), which the library cannot name.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Each top-level module with its layer: a module may use only lower layers.
const LAYERS: [(&str, u32); 13] = [
    ("geometry", 0),
    ("files", 0),
    ("text", 0),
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

// ---------------------------------------------------------------------------------------
// The graph between files. Every `use` path and every inline `crate::`/`super::`/`self::`
// path of a file's non-test code is resolved to the file of the longest module prefix it
// names, and each such file is an edge. Two kinds of re-export are not edges: a module's
// `pub use` of its own descendants (a facade that publishes its children: `pub use
// estimator::Identifier` in identification/mod.rs) and a `#[deprecated]` `pub use` (a
// shim that keeps an earlier path working for one release).

/// The module path of a source file below `src/`: `a/b.rs` and `a/b/mod.rs` are `a::b`.
fn module_of(rel: &str) -> Vec<String> {
    let mut parts: Vec<String> = rel.trim_end_matches(".rs").split('/').map(str::to_string).collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
        parts.pop();
    }
    parts
}

/// `code` without the `#[deprecated]` re-exports (each a `pub use …;` right after its
/// attributes).
fn without_deprecated_shims(code: &str) -> String {
    let mut out = String::new();
    let mut deprecated = false;
    let mut skipping = false;
    for line in code.lines() {
        let t = line.trim_start();
        if skipping {
            skipping = !t.contains(';');
            continue;
        }
        if t.starts_with("#[") {
            deprecated |= t.starts_with("#[deprecated");
        } else if deprecated && t.starts_with("pub use ") {
            skipping = !t.contains(';');
            deprecated = false;
            continue;
        } else if !t.is_empty() {
            deprecated = false;
        }
        out.push_str(line);
        out.push('\n');
    }
    out
}

/// `code` with the paths inside its inline modules (`mod writer { … }`) written as the
/// file's own: there `super::` is the file's module, so it becomes `self::` (one level of
/// nesting, the only one the crate has outside its tests).
fn inline_modules_flattened(code: &str) -> String {
    let mut out = String::new();
    let mut inline_depth: Option<i32> = None; // brace depth inside an inline module
    for line in code.lines() {
        let t = line.trim_start();
        let t = t.strip_prefix("pub ").or_else(|| t.strip_prefix("pub(crate) ")).unwrap_or(t);
        let opens = t.starts_with("mod ") && t.trim_end().ends_with('{');
        let mut l = line.to_string();
        if let Some(depth) = inline_depth.as_mut() {
            l = l.replace("super::", "self::");
            *depth += line.matches('{').count() as i32 - line.matches('}').count() as i32;
            if *depth <= 0 {
                inline_depth = None;
            }
        } else if opens {
            inline_depth = Some(1);
        }
        out.push_str(&l);
        out.push('\n');
    }
    out
}

/// The paths of one `use` tree (`a::{b, c::{d, self}}` → `a::b`, `a::c::d`, `a::c`).
fn expand_use_tree(tree: &str, prefix: &str, out: &mut Vec<String>) {
    let tree = tree.trim();
    if let Some(open) = tree.find('{') {
        let head = tree[..open].trim_end_matches("::");
        let close = tree.rfind('}').unwrap_or(tree.len());
        let inner = &tree[open + 1..close];
        let base = if head.is_empty() { prefix.to_string() } else { join(prefix, head) };
        let mut depth = 0;
        let mut start = 0;
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand_use_tree(&inner[start..i], &base, out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        expand_use_tree(&inner[start..], &base, out);
    } else if !tree.is_empty() {
        let (path, alias) = match tree.split_once(" as ") {
            Some((p, a)) => (p.trim(), Some(a.trim())),
            None => (tree, None),
        };
        let path = path.strip_suffix("::self").unwrap_or(path);
        let full = if path == "self" { prefix.to_string() } else { join(prefix, path) };
        out.push(match alias {
            Some(a) => format!("{full} as {a}"),
            None => full,
        });
    }
}

fn join(prefix: &str, path: &str) -> String {
    if prefix.is_empty() {
        path.to_string()
    } else {
        format!("{prefix}::{path}")
    }
}

/// The `use` statements of `code`: `(is pub, expanded paths)`, and the code without them.
fn use_statements(code: &str) -> (Vec<(bool, Vec<String>)>, String) {
    let mut uses = Vec::new();
    let mut rest = String::new();
    let mut statement: Option<(bool, String)> = None;
    for line in code.lines() {
        let t = line.trim_start();
        if statement.is_none() {
            let public =
                t.starts_with("pub use ") || t.starts_with("pub(crate) use ") || t.starts_with("pub(super) use ");
            if public || t.starts_with("use ") {
                let body = &t[t.find("use ").expect("a use keyword") + 4..];
                statement = Some((public, String::new()));
                if let Some((_, text)) = statement.as_mut() {
                    text.push_str(body);
                }
            } else {
                rest.push_str(line);
                rest.push('\n');
                continue;
            }
        } else if let Some((_, text)) = statement.as_mut() {
            text.push(' ');
            text.push_str(t);
        }
        if let Some((public, text)) = statement.take_if(|(_, text)| text.contains(';')) {
            let tree = text[..text.find(';').expect("a semicolon")].to_string();
            let mut paths = Vec::new();
            expand_use_tree(&tree, "", &mut paths);
            uses.push((public, paths));
        }
    }
    (uses, rest)
}

/// The absolute module segments of `path` written in the module `me` (whose file declares
/// the child modules `children`), or `None` for another crate's path.
fn absolute(path: &str, me: &[String], children: &BTreeSet<String>) -> Option<Vec<String>> {
    let mut segs: Vec<&str> = path.split("::").map(str::trim).filter(|s| !s.is_empty()).collect();
    let mut base: Vec<String> = match segs.first().copied() {
        Some("crate") => {
            segs.remove(0);
            Vec::new()
        }
        Some("self") => {
            segs.remove(0);
            me.to_vec()
        }
        Some("super") => {
            let mut b = me.to_vec();
            while segs.first() == Some(&"super") {
                segs.remove(0);
                b.pop();
            }
            b
        }
        Some(first) if children.contains(first) => me.to_vec(),
        _ => return None,
    };
    base.extend(segs.iter().map(|s| s.to_string()));
    Some(base)
}

/// One file's reading: its module, its `use` paths, its inline paths and its facade
/// (the names it re-exports from its own descendants, with their paths; `*` for a glob).
struct FileReading {
    file: String,
    module: Vec<String>,
    paths: Vec<Vec<String>>,
    facade: Vec<(String, Vec<String>)>,
}

fn read_file(src: &Path, file: &str) -> FileReading {
    let me = module_of(file);
    let text = std::fs::read_to_string(src.join(file)).expect("a source file");
    let code = inline_modules_flattened(&without_deprecated_shims(&non_test_code(&text)));
    let children: BTreeSet<String> = code
        .lines()
        .filter_map(|l| {
            let t = l.trim_start();
            let t = t.strip_prefix("pub ").or_else(|| t.strip_prefix("pub(crate) ")).unwrap_or(t);
            t.strip_prefix("mod ").map(|m| m.trim_end_matches(|c| c == ';' || c == '{' || c == ' ').to_string())
        })
        .collect();
    let (uses, rest) = use_statements(&code);
    let mut paths = Vec::new();
    let mut facade = Vec::new();
    for (public, list) in uses {
        for p in list {
            let name = p.rsplit(" as ").next().unwrap_or(&p).rsplit("::").next().unwrap_or(&p).trim().to_string();
            let path = p.split(" as ").next().unwrap_or(&p).to_string();
            if let Some(segs) = absolute(&path, &me, &children) {
                if public && segs.len() > me.len() && segs[..me.len()] == me[..] {
                    facade.push((name, segs));
                } else {
                    paths.push(segs);
                }
            }
        }
    }
    for key in ["crate::", "super::", "self::"] {
        for (i, _) in rest.match_indices(key) {
            if rest[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_' || c == ':') {
                continue; // `mycrate::`, or the tail of a longer path
            }
            let word: String =
                rest[i..].chars().take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':').collect();
            if let Some(segs) = absolute(word.trim_end_matches(':'), &me, &children) {
                paths.push(segs);
            }
        }
    }
    FileReading { file: file.to_string(), module: me, paths, facade }
}

/// `(from, to)` file pairs (paths below `src/`) of the library's non-test code. A path
/// through a facade (`crate::simulation::world::Truth`, re-exported from `world/truth.rs`)
/// is followed to the file that defines the item.
fn file_edges() -> BTreeSet<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let readings: Vec<FileReading> = files
        .iter()
        .map(|f| f.strip_prefix(&src).expect("under src").to_string_lossy().replace('\\', "/"))
        .filter(|r| r != "main.rs" && !r.starts_with("cli/"))
        .map(|r| read_file(&src, &r))
        .collect();
    fn resolve(readings: &[FileReading], segs: &[String], depth: u32) -> Option<String> {
        let (k, r) = (0..=segs.len())
            .rev()
            .find_map(|k| readings.iter().find(|r| r.module.as_slice() == &segs[..k]).map(|r| (k, r)))?;
        if k < segs.len() && depth < 8 {
            let named = r.facade.iter().find(|(n, _)| *n == segs[k]);
            let glob = || r.facade.iter().find(|(n, _)| n == "*");
            if let Some((name, target)) = named.or_else(glob) {
                let mut next = target.clone();
                if name == "*" {
                    next.pop();
                    next.extend_from_slice(&segs[k..]);
                } else {
                    next.extend_from_slice(&segs[k + 1..]);
                }
                return resolve(readings, &next, depth + 1);
            }
        }
        Some(r.file.clone())
    }
    let mut out = BTreeSet::new();
    for r in &readings {
        for segs in &r.paths {
            if let Some(to) = resolve(&readings, segs, 0) {
                if to != r.file {
                    out.insert((r.file.clone(), to));
                }
            }
        }
    }
    out
}

/// A circle of the graph, if any (depth-first search with colours).
fn find_circle(edges: &BTreeSet<(String, String)>) -> Option<Vec<String>> {
    use std::collections::BTreeMap;
    let mut next: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (a, b) in edges {
        next.entry(a).or_default().push(b);
    }
    fn visit<'a>(
        v: &'a str,
        next: &BTreeMap<&'a str, Vec<&'a str>>,
        state: &mut BTreeMap<&'a str, u8>,
        stack: &mut Vec<&'a str>,
    ) -> Option<Vec<String>> {
        state.insert(v, 1);
        stack.push(v);
        for &w in next.get(v).map(Vec::as_slice).unwrap_or(&[]) {
            match state.get(w).copied().unwrap_or(0) {
                1 => {
                    let from = stack.iter().position(|&s| s == w).expect("on the stack");
                    return Some(stack[from..].iter().map(|s| s.to_string()).chain([w.to_string()]).collect());
                }
                0 => {
                    if let Some(c) = visit(w, next, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(v, 2);
        None
    }
    let mut state = BTreeMap::new();
    let starts: Vec<&str> = next.keys().copied().collect();
    for v in starts {
        if state.get(v).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(v, &next, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn the_use_graph_between_files_has_no_circle() {
    let edges = file_edges();
    assert!(edges.len() >= 150, "the reader found only {} edges", edges.len());
    // The reader sees the edges it must: a grouped `use`, an inline path, a `super::`.
    for (from, to) in [
        ("simulation/scenario/build.rs", "simulation/world/truth.rs"),
        ("simulation/scenario/build.rs", "simulation/flight/belief.rs"),
        ("simulation/runner.rs", "simulation/world/plant.rs"),
        ("simulation/world/sensors.rs", "simulation/world/draws.rs"),
        ("simulation/flight/controller.rs", "simulation/signals.rs"),
    ] {
        assert!(edges.contains(&(from.to_string(), to.to_string())), "{from} → {to} not seen");
    }
    if let Some(circle) = find_circle(&edges) {
        panic!("a circle in the use graph between files: {}", circle.join(" → "));
    }
}

/// The parts of the simulator with their layers: the signals between the vehicle and its
/// flight computer, then the world and the flight computer side by side (neither names
/// the other), the loop that joins them, the scenario that builds a loop, the outputs.
const SIMULATION_PARTS: [(&str, u32); 6] =
    [("signals", 0), ("world", 1), ("flight", 1), ("runner", 2), ("scenario", 3), ("output", 4)];

fn simulation_part(file: &str) -> Option<(&'static str, u32)> {
    let rest = file.strip_prefix("simulation/")?;
    let name = rest.split('/').next()?.trim_end_matches(".rs");
    SIMULATION_PARTS.iter().copied().find(|(p, _)| *p == name)
}

#[test]
fn the_simulator_parts_stand_in_layers_and_the_flight_computer_names_nothing_of_the_world() {
    let edges = file_edges();
    let mut wrong = Vec::new();
    let mut seen = BTreeSet::new();
    for (from, to) in &edges {
        if from == "simulation/mod.rs" {
            continue;
        }
        let Some((pf, lf)) = simulation_part(from) else {
            if from.starts_with("simulation/") {
                wrong.push(format!("{from}: a file of no part"));
            }
            continue;
        };
        if to == "simulation/mod.rs" {
            wrong.push(format!("{from} → {to}: the parts' parent"));
            continue;
        }
        let Some((pt, lt)) = simulation_part(to) else { continue };
        if pf != pt {
            seen.insert((pf, pt));
            if lt >= lf {
                wrong.push(format!("{from} → {to}: {pf} may not use {pt}"));
            }
        }
    }
    assert!(seen.contains(&("runner", "world")) && seen.contains(&("runner", "flight")), "{seen:?}");
    assert!(seen.contains(&("world", "signals")) && seen.contains(&("flight", "signals")), "{seen:?}");
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// The file reader's rules on a small text: grouped uses expand, a facade and a
/// deprecated shim are not edges, a child module's bare path resolves.
#[test]
fn the_file_reader_expands_groups_and_skips_facades_and_shims() {
    let mut paths = Vec::new();
    expand_use_tree("crate::a::{b, c::{d as e, self}}", "", &mut paths);
    assert_eq!(paths, ["crate::a::b", "crate::a::c::d as e", "crate::a::c"]);
    let code = "mod child;\npub use child::X;\n#[deprecated(note = \"moved\")]\npub use crate::far::Y;\nuse crate::near::{\n    Z,\n};\n";
    let cleaned = without_deprecated_shims(code);
    assert!(!cleaned.contains("far"), "{cleaned}");
    let (uses, _) = use_statements(&cleaned);
    assert_eq!(uses, vec![(true, vec!["child::X".to_string()]), (false, vec!["crate::near::Z".to_string()])]);
    let me = vec!["m".to_string()];
    let children: BTreeSet<String> = ["child".to_string()].into();
    assert_eq!(absolute("child::X", &me, &children), Some(vec!["m".into(), "child".into(), "X".into()]));
    assert_eq!(absolute("super::y", &me, &children), Some(vec!["y".into()]));
    assert_eq!(absolute("nalgebra::Vector3", &me, &children), None);
    let flat = inline_modules_flattened(
        "use super::a;\nmod inner {\n    use super::B;\n    fn f() { g(); }\n}\nuse super::c;\n",
    );
    assert_eq!(flat, "use super::a;\nmod inner {\n    use self::B;\n    fn f() { g(); }\n}\nuse super::c;\n");
}
