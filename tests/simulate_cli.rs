//! `rotor-ftc simulate`: the built-in cases write every file; bad scenario files exit 2
//! with a message naming the file and the field.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-simulate-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const FILES: [&str; 7] = [
    "timeseries.csv",
    "flight_log.csv",
    "summary.json",
    "path_3d.svg",
    "position.svg",
    "fault_factors.svg",
    "rotor_speeds.svg",
];

fn check_outputs(dir: &Path, rotors: usize) -> serde_json::Value {
    for f in FILES {
        let p = dir.join(f);
        let len = std::fs::metadata(&p).unwrap_or_else(|_| panic!("{} missing", p.display())).len();
        assert!(len > 100, "{} is nearly empty", p.display());
    }
    let log = std::fs::read_to_string(dir.join("flight_log.csv")).unwrap();
    let header = log.lines().next().unwrap();
    let mut expected: Vec<String> = ["t", "wx", "wy", "wz", "vx", "vy", "vz"].iter().map(|s| s.to_string()).collect();
    for i in 1..=3 {
        for j in 1..=3 {
            expected.push(format!("r{i}{j}"));
        }
    }
    expected.extend((1..=rotors).map(|i| format!("cmd{i}")));
    expected.extend(["ax", "ay", "az"].iter().map(|s| s.to_string()));
    assert_eq!(header, expected.join(","));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "steps",
        "sim_time_s",
        "wall_time_s",
        "fault_time_s",
        "isolated_rotor",
        "alpha_hat",
        "detection_time_s",
        "pos_rmse_m",
        "pos_rmse_after_fault_m",
        "max_pos_err_after_fault_m",
        "diverged",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    // One flight-log row per step.
    assert_eq!(log.lines().count() as u64 - 1, summary["steps"].as_u64().unwrap());
    summary
}

/// Case 1 without FTC: every file is written; the hexarotor diverges after the fault
/// (exit 1, the run stops and says so).
#[test]
fn paper_case1_no_ftc_writes_all_files() {
    let dir = temp_dir("case1");
    let out = bin().args(["simulate", "paper-case1", "--no-ftc", "--out"]).arg(&dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "stderr: {stderr}");
    assert!(stderr.contains("diverged at t ="), "{stderr}");
    let s = check_outputs(&dir, 6);
    assert_eq!(s["diverged"], true);
    assert_eq!(s["fault_time_s"], 10.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Case 2 without FTC: the full 40 s run completes (the baseline survives the fault,
/// as the paper says of Figure 9) and writes every file.
#[test]
fn paper_case2_no_ftc_writes_all_files() {
    let dir = temp_dir("case2");
    let out = bin().args(["simulate", "paper-case2", "--no-ftc", "--out"]).arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let s = check_outputs(&dir, 8);
    assert_eq!(s["diverged"], false);
    assert_eq!(s["steps"], 40_000);
    assert!(s["pos_rmse_after_fault_m"].as_f64().unwrap() > 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// With `[ftc] enabled = true` and no `--no-ftc`, the fault-tolerant loop runs: case 1
/// completes (exit 0) and the summary names rotor 1 and a detection time after the fault.
#[test]
fn ftc_enabled_runs_the_fault_tolerant_loop() {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-sim-ftc-{}", std::process::id()));
    let out = bin().args(["simulate", "paper-case1", "--out"]).arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["ftc"], true);
    assert_eq!(s["isolated_rotor"], 1);
    assert!(s["detection_time_s"].as_f64().unwrap() > 10.0);
    let _ = std::fs::remove_dir_all(&dir);
}

const GOOD: &str =
    "airframe = \"paper-hexarotor\"\nduration = 1.0\n[trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -1.0]\n";

/// Each malformed file: exit 2 and a one-line message naming the file and the field.
#[test]
fn malformed_scenarios_exit_2_naming_the_field() {
    let dir = temp_dir("bad");
    let cases: [(&str, String, &str); 12] = [
        ("unknown-key", format!("{GOOD}durration = 3.0\n"), "durration"),
        ("unknown-table-key", format!("{GOOD}[noise]\npositon = 0.1\n"), "positon"),
        ("negative-step", GOOD.replace("duration = 1.0", "duration = 1.0\nstep = -0.001"), "`step`"),
        ("wrong-type", GOOD.replace("duration = 1.0", "duration = \"long\""), "duration"),
        ("missing-duration", GOOD.replace("duration = 1.0\n", ""), "duration"),
        ("bad-kind", GOOD.replace("\"hover\"", "\"spiral\""), "trajectory.kind"),
        ("field-of-other-kind", format!("{GOOD}radius = 3.0\n"), "trajectory.radius"),
        ("fault-rotor", format!("{GOOD}[[fault]]\nrotor = 7\nalpha = 0.3\ntime = 1.0\n"), "fault[1].rotor"),
        ("fault-alpha", format!("{GOOD}[[fault]]\nrotor = 1\nalpha = 1.5\ntime = 1.0\n"), "fault[1].alpha"),
        ("negative-noise", format!("{GOOD}[noise]\nposition = -0.1\n"), "noise.position"),
        ("bad-airframe", GOOD.replace("paper-hexarotor", "no-such-frame"), "airframe"),
        (
            "not-a-rotation",
            format!("{GOOD}[initial]\nrotation = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]]\n"),
            "initial.rotation",
        ),
    ];
    for (name, text, field) in cases {
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = bin().args(["simulate"]).arg(&path).arg("--out").arg(dir.join("out")).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.starts_with("error: "), "{name}: {stderr}");
        assert!(stderr.contains(&path.display().to_string()), "{name}: message does not name the file: {stderr}");
        assert!(stderr.contains(field), "{name}: message does not name `{field}`: {stderr}");
    }
    // A name that is neither a file nor a built-in scenario.
    let out = bin().args(["simulate", "paper-case9"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("paper-case1, paper-case2"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `scenarios/example.toml`, the scenario format of `docs/src/simulation.md` with every key, runs and completes.
#[test]
fn example_scenario_with_every_key_runs() {
    let dir = temp_dir("example");
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/example.toml");
    let out = bin().arg("simulate").arg(&example).arg("--out").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let s = check_outputs(&dir, 6);
    assert_eq!(s["scenario"], "example");
    assert_eq!(s["steps"], 16_000);
    assert!(s["pos_rmse_m"].as_f64().unwrap() < 1.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--set` with a number that overflows f64 names the key and says so (it used to
/// report "invalid type: string"); exit 2, nothing written.
#[test]
fn an_overflowing_set_value_is_named_as_a_number_out_of_range() {
    let dir = temp_dir("overflow");
    let out_dir = dir.join("out");
    let out =
        bin().args(["simulate", "paper-case1", "--set", "duration=1e400", "--out"]).arg(&out_dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("`duration`") && stderr.contains("within the range of f64"), "{stderr}");
    assert!(!stderr.contains("invalid type"), "{stderr}");
    assert!(!out_dir.exists());
}
