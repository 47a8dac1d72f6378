//! The front door and the guide hold together: the README stays within 250 lines, every
//! relative link of the README and of `docs/src/*.md` reaches a file, every guide page
//! is in `docs/src/SUMMARY.md` (the mdBook table of contents) and every entry there
//! exists, and no issue number is left in the crate's text (name the thing itself).
//!
//! Pages and the figure that parallel work adds are named in [`PENDING`]: only they may
//! be linked before they exist.

use std::path::{Component, Path, PathBuf};

/// Written in parallel by other work and filled at the merge: the guide pages of the
/// simulated world, the fault decision, the peer flights, Python, mutation testing and
/// the figures, and the README's picture.
const PENDING: [&str; 7] = [
    "docs/src/world.md",
    "docs/src/decision.md",
    "docs/src/peer-flights.md",
    "docs/src/python.md",
    "docs/src/mutation-testing.md",
    "docs/src/figures.md",
    "docs/figures/case1_position_error.svg",
];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn guide_pages() -> Vec<PathBuf> {
    let mut pages: Vec<PathBuf> = std::fs::read_dir(root().join("docs/src"))
        .expect("docs/src")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    pages.sort();
    pages
}

/// The targets of the Markdown links `[text](target)` and `![alt](target)` outside
/// code blocks and code spans.
fn link_targets(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_fence = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_fence = !in_fence;
            continue;
        }
        if in_fence || line.starts_with("    ") {
            continue;
        }
        let prose: String = line.split('`').step_by(2).collect::<Vec<_>>().join(" ");
        let mut rest = prose.as_str();
        while let Some(i) = rest.find("](") {
            let after = &rest[i + 2..];
            let Some(j) = after.find(')') else { break };
            out.push(after[..j].trim().to_string());
            rest = &after[j + 1..];
        }
    }
    out
}

/// `path` relative to the crate root, with `..` resolved.
fn normalise(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// The broken relative links of one document (a pending target is not broken).
fn broken_links(doc: &Path) -> Vec<String> {
    let dir = doc.parent().expect("a folder");
    let mut broken = Vec::new();
    for target in link_targets(&read(doc)) {
        if target.starts_with("http://")
            || target.starts_with("https://")
            || target.starts_with("mailto:")
            || target.starts_with('#')
        {
            continue;
        }
        let file = target.split('#').next().expect("a path");
        let resolved = normalise(&dir.join(file));
        let relative = resolved.strip_prefix(root()).unwrap_or(&resolved).to_string_lossy().replace('\\', "/");
        if !resolved.exists() && !PENDING.contains(&relative.as_str()) {
            broken.push(format!("{}: ({target}) → {relative}", doc.display()));
        }
    }
    broken
}

#[test]
fn the_readme_is_a_front_door() {
    let lines = read(&root().join("README.md")).lines().count();
    assert!(lines <= 250, "README.md has {lines} lines: the reference material belongs in docs/src/");
    let text = read(&root().join("README.md"));
    assert!(text.contains("## Headline figures"), "the section the integrator updates");
    assert!(text.contains("docs/figures/case1_position_error.svg"), "the picture");
}

#[test]
fn every_relative_link_reaches_a_file() {
    let mut broken = broken_links(&root().join("README.md"));
    for page in guide_pages() {
        broken.extend(broken_links(&page));
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_summary_lists_every_page_and_only_pages() {
    let summary = read(&root().join("docs/src/SUMMARY.md"));
    let listed: Vec<String> = link_targets(&summary);
    for page in guide_pages() {
        let name = page.file_name().expect("a name").to_string_lossy().to_string();
        if name != "SUMMARY.md" {
            assert!(listed.contains(&name), "docs/src/{name} is not in SUMMARY.md");
        }
    }
    for entry in &listed {
        let path = root().join("docs/src").join(entry);
        let relative = format!("docs/src/{entry}");
        assert!(
            path.exists() || PENDING.contains(&relative.as_str()),
            "SUMMARY.md lists {entry}, which does not exist"
        );
    }
    assert!(root().join("docs/book.toml").exists());
}

/// The pending pages are exactly the ones other work writes: a page of this list that
/// now exists is fine, but the list must not grow into a way to hide broken links.
#[test]
fn only_the_named_pages_may_be_pending() {
    assert_eq!(PENDING.len(), 7);
    assert!(PENDING.iter().all(|p| p.starts_with("docs/")));
}

/// The link reader itself.
#[test]
fn links_are_read_outside_code() {
    let text = "See [a](a.md) and ![b](../b.svg#x), not `[c](c.md)`.\n```\n[d](d.md)\n```\n";
    assert_eq!(link_targets(text), vec!["a.md".to_string(), "../b.svg#x".to_string()]);
    let doc = root().join("docs/src/introduction.md");
    assert!(broken_links(&doc).is_empty());
    assert_eq!(normalise(Path::new("/x/docs/src/../campaign/r.md")), PathBuf::from("/x/docs/campaign/r.md"));
}

/// The files that make up the crate and its documentation.
fn crate_text_files() -> Vec<PathBuf> {
    let mut out = vec![root().join("README.md"), root().join("Cargo.toml")];
    let mut stack: Vec<PathBuf> =
        ["src", "tests", "proofs", "benches", "examples", "docs/src", ".ci"].iter().map(|d| root().join(d)).collect();
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else { continue };
        for e in entries {
            let p = e.expect("a directory entry").path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| matches!(x.to_str(), Some("rs" | "md" | "toml" | "py")))
                || p.file_name().is_some_and(|n| n == "run")
            {
                out.push(p);
            }
        }
    }
    out
}

/// "Issue" followed by a number (any case): a number that means nothing to a reader.
fn issue_numbers(text: &str) -> Vec<String> {
    let lower = text.to_ascii_lowercase();
    let word = ["iss", "ue "].concat();
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = lower[from..].find(&word) {
        let at = from + i;
        let after = &lower[at + word.len()..];
        if after.starts_with(|c: char| c.is_ascii_digit()) {
            out.push(text[at..].chars().take(30).collect());
        }
        from = at + word.len();
    }
    out
}

#[test]
fn no_issue_numbers_are_left() {
    let mut found = Vec::new();
    for file in crate_text_files() {
        for hit in issue_numbers(&read(&file)) {
            found.push(format!("{}: {hit}", file.strip_prefix(root()).unwrap_or(&file).display()));
        }
    }
    assert!(found.is_empty(), "name the thing itself, not its issue:\n{}", found.join("\n"));
    let sample = ["see iss", "ue 12 item 5"].concat();
    assert_eq!(issue_numbers(&sample).len(), 1, "the reader finds one");
    assert!(issue_numbers("an issue's text, issues").is_empty());
}
