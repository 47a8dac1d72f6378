//! Helpers for the tests that run the `rotor-ftc` binary on small hover scenarios in a
//! scratch folder (included with `#[path = "support/cli_runs.rs"] mod cli_runs;`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// Half a second of hover: a campaign of 2 runs per rotor and α flies in milliseconds.
pub const HOVER: &str =
    "airframe = \"paper-hexarotor\"\nduration = 0.5\n[trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -1.0]\n";

pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

/// A new empty folder `rotor-ftc-<suite>-<pid>-<name>` under the temporary folder, with
/// `hover.toml` ([`HOVER`]) in it.
pub fn scratch(suite: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-{suite}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("hover.toml"), HOVER).unwrap();
    d
}

/// The binary run in `dir` with `args`, no standard input.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin().current_dir(dir).args(args).stdin(Stdio::null()).output().unwrap()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Exit status 2, a message holding every one of `words`, and no panic.
pub fn refused(o: &Output, words: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    for w in words {
        assert!(e.contains(w), "expected `{w}` in: {e}");
    }
}
