//! The declared `rust-version` is the true minimum of what the build pulls in: the
//! highest `rust-version` among the locked packages that building the library and the
//! binary needs (normal and build dependencies, for this platform), read from the
//! registry metadata of exactly the versions in `Cargo.lock` (`cargo metadata`). Checked
//! for the core (`--no-default-features`), the default features, and every feature
//! (`proptest`'s own floor is higher; `docs/src/library.md` says so).
//!
//! No other toolchain can be installed here, so this checks the dependencies' floors,
//! not that this crate's own code compiles on the declared version (a use of a newer
//! standard-library function would only show on an older toolchain).

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

/// The floor with `--all-features`: `proptest` 1.x (feature `proptest`) declares 1.88.
/// `docs/src/library.md` states it.
const ALL_FEATURES_FLOOR: &str = "1.88";

/// The floor of this crate's own code: `std::fs::File::try_lock` (stable since 1.89),
/// the output folder's lock in `rotor_ftc::files`.
const OWN_CODE_FLOOR: &str = "1.89";

type Version = (u64, u64, u64);

fn parse(v: &str) -> Version {
    let mut parts = v.split('.').map(|p| p.parse::<u64>().unwrap_or_else(|_| panic!("bad rust-version {v:?}")));
    (parts.next().unwrap_or(0), parts.next().unwrap_or(0), parts.next().unwrap_or(0))
}

fn cargo(args: &[&str]) -> String {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo).args(args).current_dir(env!("CARGO_MANIFEST_DIR")).output().expect("cargo runs");
    assert!(out.status.success(), "cargo {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("UTF-8")
}

fn host() -> String {
    let v = cargo(&["-vV"]);
    v.lines().find_map(|l| l.strip_prefix("host: ")).expect("rustc host").to_string()
}

/// `(name, version) → rust-version` of every locked package (registry metadata).
fn rust_versions(host: &str) -> (BTreeMap<(String, String), Option<String>>, String) {
    let json = cargo(&["metadata", "--format-version", "1", "--locked", "--offline", "--filter-platform", host]);
    let meta: serde_json::Value = serde_json::from_str(&json).expect("cargo metadata JSON");
    let mut out = BTreeMap::new();
    let mut own = None;
    for p in meta["packages"].as_array().expect("packages") {
        let name = p["name"].as_str().expect("name").to_string();
        let version = p["version"].as_str().expect("version").to_string();
        let rv = p["rust_version"].as_str().map(str::to_string);
        if name == "rotor-ftc" {
            own = rv.clone();
        }
        out.insert((name, version), rv);
    }
    (out, own.expect("rotor-ftc declares a rust-version"))
}

/// The packages building the library and binary with `features` needs on `host`.
fn packages(host: &str, features: &[&str]) -> BTreeSet<(String, String)> {
    let mut args = vec!["tree", "--locked", "--offline", "-e", "normal,build", "--prefix", "none", "--target", host];
    args.extend_from_slice(features);
    let tree = cargo(&args);
    tree.lines()
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            let name = w.next()?.to_string();
            let version = w.next()?.strip_prefix('v')?.to_string();
            Some((name, version))
        })
        .filter(|(n, _)| n != "rotor-ftc")
        .collect()
}

/// The highest floor among `set`, and who sets it.
fn floor(set: &BTreeSet<(String, String)>, versions: &BTreeMap<(String, String), Option<String>>) -> (Version, String) {
    let mut best = ((0, 0, 0), String::from("nobody"));
    for key in set {
        let rv = versions.get(key).unwrap_or_else(|| panic!("{key:?} in cargo tree but not in cargo metadata"));
        if let Some(rv) = rv {
            let v = parse(rv);
            if v > best.0 {
                best = (v, format!("{} {} (rust-version {rv})", key.0, key.1));
            }
        }
    }
    best
}

#[test]
fn declared_rust_version_is_the_floor_of_the_locked_dependencies() {
    let host = host();
    let (versions, declared) = rust_versions(&host);
    let declared_v = parse(&declared);

    let core = packages(&host, &["--no-default-features"]);
    let default = packages(&host, &[]);
    let all = packages(&host, &["--all-features"]);
    assert!(core.len() < default.len() && default.len() < all.len(), "feature sets nest");

    let (core_floor, core_who) = floor(&core, &versions);
    assert!(core_floor <= declared_v, "the core needs {core_who}, newer than the declared rust-version {declared}");

    let (default_floor, default_who) = floor(&default, &versions);
    assert!(
        default_floor <= declared_v,
        "the default build needs {default_who}, newer than the declared rust-version {declared}"
    );
    let own = parse(OWN_CODE_FLOOR);
    assert!(
        default_floor <= own,
        "the dependencies ({default_who}) now need more than the own code's {OWN_CODE_FLOOR}"
    );
    assert_eq!(
        default_floor.max(own),
        declared_v,
        "rust-version {declared} is not max(what the default build needs ({default_who}), the own code's {OWN_CODE_FLOOR}): declare the true minimum"
    );

    let (all_floor, all_who) = floor(&all, &versions);
    assert_eq!(
        all_floor,
        parse(ALL_FEATURES_FLOOR),
        "with every feature the floor is {all_who}; update ALL_FEATURES_FLOOR and docs/src/library.md"
    );
}

#[test]
fn version_parsing() {
    assert_eq!(parse("1.87"), (1, 87, 0));
    assert_eq!(parse("1.85.1"), (1, 85, 1));
    assert!(parse("1.88") > parse("1.87.9"));
}
