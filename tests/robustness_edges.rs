//! Nothing lost, nothing silently wrong, round three, through the real binary: messages
//! on a full or closed stderr, a full stdout, outputs that are not regular files, a
//! scenario that cannot fly its first step, repeated sweep values equal as numbers, the
//! run guard over the whole grid, long minimum-snap paths, degenerate airframes in
//! `check`, the override that is to blame, and a tiny axis.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

#[path = "support/cli_runs.rs"]
mod cli_runs;
use cli_runs::{bin, refused, run_in, stderr, stdout, HOVER};

const LOG: &str = "tests/data/hexarotor_rotor2_half.csv";

fn scratch(name: &str) -> PathBuf {
    cli_runs::scratch("robust-edges", name)
}

fn full() -> std::fs::File {
    std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap()
}

/// One bad input per subcommand that writes errors.
const BAD: [&[&str]; 6] = [
    &["check", "nosuch.toml"],
    &["import-px4", "nosuch.px4"],
    &["simulate", "nosuch.toml", "--out", "s"],
    &["campaign", "nosuch.toml", "--onset", "0.2", "--out", "c"],
    &["identify", "paper-hexarotor", "nosuch.csv", "--out", "e.csv"],
    &["campaign-report", "nosuch", "--out", "m"],
];

#[cfg(target_os = "linux")]
#[test]
fn an_error_on_a_full_or_closed_stderr_keeps_exit_status_2() {
    let d = scratch("stderr");
    for args in BAD {
        let o = bin().current_dir(&d).args(args).stdin(Stdio::null()).stderr(full()).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?} with stderr on /dev/full");
        // A reader that has gone before the message is written.
        let mut child = bin().current_dir(&d).args(args).stdin(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
        drop(child.stderr.take());
        assert_eq!(child.wait().unwrap().code(), Some(2), "{args:?} with stderr closed");
    }
    // A usage error (clap's own message) too.
    let o = bin().current_dir(&d).args(["simulate", "--no-such-flag"]).stderr(full()).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&d);
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_an_error_for_simulate_help_and_version_and_a_closed_pipe_is_quiet() {
    let d = scratch("stdout");
    let o = bin().current_dir(&d).args(["simulate", "hover.toml", "--out", "s"]).stdout(full()).output().unwrap();
    refused(&o, &["stdout", "No space left"]);
    assert!(d.join("s/summary.json").exists(), "the files are written before the report");
    for flag in ["--help", "--version"] {
        let o = bin().arg(flag).stdout(full()).output().unwrap();
        refused(&o, &["stdout", "No space left"]);
        let o = bin().arg(flag).output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{flag}: {}", stderr(&o));
        assert!(!stdout(&o).is_empty());
        let mut child = bin().arg(flag).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{flag} into a closed pipe: {}", stderr(&o));
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// What is at `p`, without following a link: (is a symlink, is a FIFO, its target).
#[cfg(unix)]
fn kind(p: &Path) -> (bool, bool, Option<PathBuf>) {
    use std::os::unix::fs::FileTypeExt;
    let t = p.symlink_metadata().unwrap().file_type();
    (t.is_symlink(), t.is_fifo(), std::fs::read_link(p).ok())
}

#[cfg(target_os = "linux")]
#[test]
fn an_output_that_is_a_link_a_fifo_or_a_device_is_never_replaced() {
    let d = scratch("special");
    let log = std::fs::canonicalize(LOG).unwrap();
    let params = "param set-default CA_ROTOR_COUNT 1\nparam set-default CA_ROTOR0_PX 0.2\n";
    std::fs::write(d.join("one.px4"), params).unwrap();
    std::fs::write(d.join("target.csv"), "mine").unwrap();
    std::os::unix::fs::symlink(d.join("target.csv"), d.join("link.csv")).unwrap();
    assert!(Command::new("mkfifo").arg(d.join("fifo.csv")).status().unwrap().success());
    let mut outs = vec![("link.csv", "a symbolic link"), ("fifo.csv", "a FIFO")];
    // A character device of our own (the null device's numbers), when allowed to make one.
    let device = Command::new("mknod").arg(d.join("null.csv")).args(["c", "1", "3"]).status();
    if device.is_ok_and(|s| s.success()) {
        outs.push(("null.csv", "a character device"));
    }
    for (out, what) in outs {
        let before = kind(&d.join(out));
        let o = bin()
            .current_dir(&d)
            .args(["identify", "paper-hexarotor"])
            .arg(&log)
            .args(["--out", out])
            .output()
            .unwrap();
        refused(&o, &[out, what, "not a regular file"]);
        let o = run_in(&d, &["import-px4", "one.px4", "-o", out]);
        refused(&o, &[out, what, "not a regular file"]);
        assert_eq!(kind(&d.join(out)), before, "{out} is left as it was");
    }
    assert_eq!(std::fs::read_to_string(d.join("target.csv")).unwrap(), "mine");
    // Inside an output folder too (`--force` lets a foreign name in, not over a FIFO).
    std::fs::create_dir(d.join("s")).unwrap();
    assert!(Command::new("mkfifo").arg(d.join("s/timeseries.csv")).status().unwrap().success());
    let o = run_in(&d, &["simulate", "hover.toml", "--out", "s", "--force"]);
    refused(&o, &["timeseries.csv", "a FIFO", "not a regular file"]);
    assert!(kind(&d.join("s/timeseries.csv")).1);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_scenario_that_cannot_fly_its_first_step_is_named_and_leaves_nothing() {
    let d = scratch("first-step");
    let set = "mismatch.thrust_coefficient=1e-300";
    let o = run_in(&d, &["simulate", "hover.toml", "--set", set, "--out", "s"]);
    refused(&o, &["first step", "`mismatch.thrust_coefficient`"]);
    assert!(!stderr(&o).contains(".svg") && !stderr(&o).contains(".rotor-ftc-tmp"), "{}", stderr(&o));
    assert!(!d.join("s").exists());
    for extra in [&[][..], &["--keep-runs"][..], &["--resume"][..]] {
        let mut args = vec!["campaign", "hover.toml", "--rotors", "1", "--alpha", "0.5", "--onset", "0.2"];
        args.extend_from_slice(&["--set", "mismatch.thrust_coefficient=0.9,1e-300", "--out", "c"]);
        args.extend_from_slice(extra);
        let o = run_in(&d, &args);
        refused(&o, &[set, "first step", "`mismatch.thrust_coefficient`"]);
        assert!(!d.join("c").exists(), "{extra:?}: no rows, no run folder");
    }
    // The same campaign without that value flies.
    let o = run_in(&d, &["campaign", "hover.toml", "--rotors", "1", "--alpha", "0.5", "--onset", "0.2", "--out", "c"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn sweep_values_equal_as_numbers_are_one_value() {
    let d = scratch("numbers");
    for set in
        ["duration=0.4,0.40", "duration=1,1.0", "noise.velocity=0,0.0", "initial.position=[0,0,-1],[0.0,0.0,-1.0]"]
    {
        let o =
            run_in(&d, &["campaign", "hover.toml", "--rotors", "1", "--alpha", "0.5", "--onset", "0.2", "--set", set]);
        refused(&o, &["given twice"]);
    }
    assert!(!d.join("out").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_run_guard_counts_the_whole_grid_not_the_shard() {
    let d = scratch("guard");
    // 527 seeds × (1 + 6 rotors × 3 α) = 10 013 runs; each shard of two holds ~5 000.
    for shard in ["1/2", "2/2"] {
        let o = run_in(&d, &["campaign", "hover.toml", "--onset", "0.2", "--seeds", "1:527", "--shard", shard]);
        refused(&o, &["10013 runs in the grid", &format!("shard {shard}"), "--yes"]);
    }
    assert!(!d.join("out").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_long_minimum_snap_path_is_refused_at_once() {
    let d = scratch("snap");
    let w: Vec<String> = (0..25).map(|k| format!("[{k}.0, {}.0, -1.0]", k % 3)).collect();
    let text = format!(
        "airframe = \"paper-hexarotor\"\nduration = 1.0\n[trajectory]\nkind = \"minimum-snap\"\nwaypoints = [{}]\ntotal_time = 50.0\n",
        w.join(", ")
    );
    std::fs::write(d.join("snap.toml"), text).unwrap();
    let o = run_in(&d, &["simulate", "snap.toml", "--out", "s"]);
    refused(&o, &["`trajectory.waypoints`", "at most 16 waypoints", "got 25", "segment_times"]);
    let o = run_in(&d, &["simulate", "snap.toml", "--set", "step=1", "--out", "s"]);
    refused(&o, &["`trajectory.waypoints`", "at most 16 waypoints"]);
    let _ = std::fs::remove_dir_all(&d);
}

/// The paper hexarotor's file with `edit` applied to its text.
fn hexarotor(edit: impl Fn(&str) -> String) -> String {
    edit(&std::fs::read_to_string("airframes/paper-hexarotor.toml").unwrap())
}

#[test]
fn check_gives_a_coherent_verdict_for_a_degenerate_thrust_coefficient_or_arms() {
    let d = scratch("degenerate");
    std::fs::write(
        d.join("kt.toml"),
        hexarotor(|t| t.replace("thrust_coefficient = 6.5e-5", "thrust_coefficient = 2.3e-308")),
    )
    .unwrap();
    std::fs::write(
        d.join("arms.toml"),
        hexarotor(|t| {
            t.replace("0.38971143170299744", "0.8660254037844386e-9").replace("0.225", "0.5e-9").replace("0.45", "1e-9")
        }),
    )
    .unwrap();
    for (file, extra) in [("kt.toml", Some("hover is NOT attainable")), ("arms.toml", None)] {
        let o = run_in(&d, &["check", file]);
        let out = stdout(&o);
        assert_eq!(o.status.code(), Some(0), "{file}: {}", stderr(&o));
        assert!(out.contains("rank A = 4 (surjective, eq. 13)  pass"), "{file}: {out}");
        assert!(!out.contains("rank A <= 2"), "{file}: rank 4 and rank <= 2 at once: {out}");
        assert!(out.contains("rank A = 4 only after row equilibration"), "{file}: {out}");
        assert!(!out.contains("inf") && !out.contains("NaN"), "{file}: {out}");
        if let Some(words) = extra {
            assert!(out.contains(words), "{file}: {out}");
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_override_to_blame_is_told_what_the_file_would_be_told() {
    let d = scratch("blame");
    let o = run_in(&d, &["simulate", "hover.toml", "--set", "aero.enabled=true", "--set", "aero.rotor_drag=-1"]);
    refused(&o, &["--set aero.rotor_drag=-1", "`aero.rotor_drag`", ">= 0", "got -1"]);
    assert!(!stderr(&o).contains("only with `enabled = true`"), "{}", stderr(&o));
    // The same two keys in a file.
    std::fs::write(d.join("aero.toml"), format!("{HOVER}[aero]\nenabled = true\nrotor_drag = -1.0\n")).unwrap();
    let o = run_in(&d, &["simulate", "aero.toml"]);
    refused(&o, &["`aero.rotor_drag`", ">= 0"]);
    // Each wrong on its own: the first is named.
    let o = run_in(&d, &["simulate", "hover.toml", "--set", "step=1", "--set", "aero.rotor_drag=-1"]);
    refused(&o, &["--set step=1:", "`step`"]);
    // Fine on its own, wrong after the one before it (a delay longer than the flight):
    // both are named, with the file's error as it then is.
    let o = run_in(&d, &["simulate", "hover.toml", "--set", "delays.velocity=0.3", "--set", "duration=0.2"]);
    refused(&o, &["--set delays.velocity=0.3 --set duration=0.2", "`delays.velocity`", "at most the duration"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_axis_of_tiny_components_is_a_direction() {
    let d = scratch("axis");
    let with_axis =
        |axis: &str| hexarotor(|t| t.replacen("spin = \"ccw\"", &format!("spin = \"ccw\"\naxis = {axis}"), 1));
    std::fs::write(d.join("tiny.toml"), with_axis("[1e-200, 0.0, -1e-200]")).unwrap();
    std::fs::write(d.join("unit.toml"), with_axis("[1.0, 0.0, -1.0]")).unwrap();
    let tiny = run_in(&d, &["check", "tiny.toml"]);
    let unit = run_in(&d, &["check", "unit.toml"]);
    assert!(!stderr(&tiny).contains("zero vector"), "{}", stderr(&tiny));
    assert_eq!(tiny.status.code(), unit.status.code(), "{}", stderr(&tiny));
    assert_eq!(stdout(&tiny).replace("tiny.toml", "unit.toml"), stdout(&unit));
    // The zero vector is still refused as such.
    std::fs::write(d.join("zero.toml"), with_axis("[0.0, 0.0, 0.0]")).unwrap();
    refused(&run_in(&d, &["check", "zero.toml"]), &["rotor 1 `axis`", "zero vector"]);
    let _ = std::fs::remove_dir_all(&d);
}
