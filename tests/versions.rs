//! One version for the crate and the Python package, recorded in the changelog: the
//! crate's `Cargo.toml`, `python/Cargo.toml` and `python/pyproject.toml` name the same
//! version, and `CHANGELOG.md` (Keep a Changelog) has a section for it, the newest one
//! below `Unreleased`.

fn read(rel: &str) -> String {
    let path = format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// The `version = "…"` of the `[section]` table of a TOML file (line-based: the three
/// files write it on one line).
fn version_in(rel: &str, section: &str) -> String {
    let text = read(rel);
    let mut in_section = false;
    for line in text.lines() {
        let line = line.trim();
        if line.starts_with('[') {
            in_section = line == section;
        } else if in_section {
            if let Some(v) = line.strip_prefix("version") {
                let v = v.trim_start().strip_prefix('=').expect("version = …").trim();
                return v.trim_matches(['"', '\'']).to_string();
            }
        }
    }
    panic!("{rel}: no version in {section}")
}

#[test]
fn the_crate_and_the_python_package_have_one_version() {
    let crate_version = version_in("Cargo.toml", "[package]");
    assert_eq!(crate_version, env!("CARGO_PKG_VERSION"));
    assert_eq!(version_in("python/Cargo.toml", "[package]"), crate_version, "python/Cargo.toml");
    assert_eq!(version_in("python/pyproject.toml", "[project]"), crate_version, "python/pyproject.toml");
}

/// The `## [x.y.z]` headings of the changelog, newest first (`Unreleased` left out).
fn released_sections(changelog: &str) -> Vec<String> {
    changelog
        .lines()
        .filter_map(|l| l.strip_prefix("## ["))
        .filter_map(|l| l.split_once(']').map(|(v, _)| v.to_string()))
        .filter(|v| v != "Unreleased")
        .collect()
}

#[test]
fn the_changelog_has_a_section_for_the_current_version() {
    let changelog = read("CHANGELOG.md");
    assert!(changelog.starts_with("# Changelog"), "CHANGELOG.md: the Keep a Changelog title");
    assert!(changelog.contains("https://keepachangelog.com/"), "CHANGELOG.md: names its layout");
    assert!(changelog.contains("\n## [Unreleased]\n"), "CHANGELOG.md: an Unreleased section on top");
    let sections = released_sections(&changelog);
    assert_eq!(sections.first().map(String::as_str), Some(env!("CARGO_PKG_VERSION")), "newest section: {sections:?}");
    // Versions descend, and each section's heading has a date or says it is unreleased.
    let parse = |v: &str| v.split('.').map(|p| p.parse::<u64>().expect("x.y.z")).collect::<Vec<_>>();
    for pair in sections.windows(2) {
        assert!(parse(&pair[0]) > parse(&pair[1]), "CHANGELOG.md: {} listed above {}", pair[0], pair[1]);
    }
    for line in changelog.lines().filter(|l| l.starts_with("## [") && !l.starts_with("## [Unreleased]")) {
        let date = line.rsplit(" - ").next().unwrap_or("");
        let ok = date.len() == 10
            && date.chars().enumerate().all(|(i, c)| if i == 4 || i == 7 { c == '-' } else { c.is_ascii_digit() });
        assert!(ok, "CHANGELOG.md: `{line}` needs ` - YYYY-MM-DD`");
    }
}

#[test]
fn the_section_reader_reads_headings_in_order() {
    let text = "# Changelog\n\n## [Unreleased]\n\n## [0.2.0] - 2026-12-24\n### Changed\n## [0.1.0] - 2026-12-01\n";
    assert_eq!(released_sections(text), vec!["0.2.0", "0.1.0"]);
}
