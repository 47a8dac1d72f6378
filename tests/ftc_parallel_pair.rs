//! A parallel pair through the real binary (`proofs/detector_parallel_pair.md`): on the
//! printed paper octorotor (columns 6 and 8 equal) a loss of rotor 6 or of rotor 8 is
//! declared as the pair (`6|8` in `runs.csv`, both rotors in `summary.json`), and the
//! loop compensates: the flight survives. A short campaign of case 2 (20 s, the loss at
//! 14 s).

use std::path::PathBuf;
use std::process::Command;

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-parallel-pair-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn rotor_ftc(args: &[&str]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_rotor-ftc")).args(args).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

#[test]
fn paper_octorotor_survives_a_loss_of_rotor_6_or_8() {
    let dir = temp_dir("campaign");
    let out = dir.join("c");
    let out_s = out.to_str().unwrap();
    rotor_ftc(&[
        "campaign",
        "paper-case2",
        "--set",
        "airframe=paper-octorotor",
        "--set",
        "duration=20",
        "--rotors",
        "6,8",
        "--alpha",
        "0.3,0",
        "--seeds",
        "5:5",
        "--jobs",
        "2",
        "--out",
        out_s,
    ]);
    let text = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let mut faulty = 0;
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        if f[col("rotor")] == "0" {
            assert_eq!(f[col("declarations")], "0", "fault-free run declared: {line}");
            continue;
        }
        faulty += 1;
        assert_eq!(f[col("isolated_rotor")], "6|8", "{line}");
        assert_eq!(f[col("wrong_declarations")], "0", "{line}");
        assert_eq!(f[col("diverged")], "false", "{line}");
        let latency: f64 = f[col("latency_s")].parse().unwrap();
        assert!(latency < 0.1, "{line}");
        let max_err: f64 = f[col("max_err_m")].parse().unwrap();
        assert!(max_err < 1.0, "{line}");
        // The faulty rotor's factor with the partner taken healthy (a single-rotor fault).
        let alpha: f64 = f[col("alpha")].parse().unwrap();
        let alpha_hat: f64 = f[col("alpha_hat")].parse().unwrap();
        assert!((alpha_hat - alpha).abs() <= 0.05, "{line}");
    }
    assert_eq!(faulty, 4);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let accuracy = summary["groups"][0]["accuracy"].as_array().unwrap();
    let rotors: Vec<u64> = accuracy.iter().map(|a| a["rotor"].as_u64().unwrap()).collect();
    assert!(rotors.contains(&6) && rotors.contains(&8), "{rotors:?}");
    assert!(accuracy.iter().all(|a| a["correct"]["rate"] == 1.0), "{accuracy:?}");
}

#[test]
fn simulate_names_both_rotors_of_the_pair_in_summary_json() {
    let dir = temp_dir("simulate");
    let out = dir.join("s");
    rotor_ftc(&[
        "simulate",
        "paper-case2",
        "--set",
        "airframe=paper-octorotor",
        "--set",
        "duration=16",
        "--set",
        "fault=[{rotor = 8, alpha = 0.3, time = 14.0}]",
        "--out",
        out.to_str().unwrap(),
    ]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["isolated_rotor"], 6, "{summary}");
    assert_eq!(summary["isolated_rotors"], serde_json::json!([6, 8]), "{summary}");
    assert_eq!(summary["diverged"], false, "{summary}");
}
