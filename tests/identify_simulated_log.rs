//! End to end: `rotor-ftc simulate` writes a flight log (noisy, delayed measurements
//! and commanded speeds), and `rotor-ftc identify` on it recovers the injected fault —
//! and declares nothing on the same flight without the fault.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-e2e-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The X8 hovering for 8 s under §4's noise, delays and mismatch, with `fault` (rotor
/// 1-based, α, time) if given; returns the folder holding `flight_log.csv`.
fn simulate(name: &str, fault: Option<(usize, f64, f64)>) -> PathBuf {
    let dir = scratch(name);
    let mut scenario = String::from(
        "airframe = \"x8-octorotor\"\nduration = 8.0\nseed = 3\n\
         [trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -2.0]\nyaw_deg = 0.0\n",
    );
    if let Some((rotor, alpha, time)) = fault {
        scenario += &format!("[[fault]]\nrotor = {rotor}\nalpha = {alpha}\ntime = {time}\n");
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, scenario).unwrap();
    let o = bin().arg("simulate").arg(&path).arg("--no-ftc").arg("--out").arg(dir.join("out")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    dir.join("out")
}

/// EST rows of `identify` on `log`: (t, fault_rotor, alpha).
fn identify(log: &Path, est: &Path) -> Vec<(f64, usize, Option<f64>)> {
    let o = bin().arg("identify").arg("x8-octorotor").arg(log).arg("--out").arg(est).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(est).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[5].parse().unwrap(), f[6].parse().ok())
        })
        .collect()
}

#[test]
fn identify_recovers_the_fault_from_a_simulated_flight_log() {
    let out = simulate("fault", Some((1, 0.4, 3.0)));
    let rows = identify(&out.join("flight_log.csv"), &out.join("est.csv"));
    assert_eq!(rows.len(), 8000, "one EST row per log row");
    let first = rows.iter().find(|r| r.1 != 0).expect("a fault is declared");
    assert_eq!(first.1, 1, "rotor 1 is the faulty one");
    // Not before the fault; within 1.5 s after it (identifier lag plus the 0.3 s hold).
    assert!(first.0 > 3.0 && first.0 < 4.5, "declared at {} s", first.0);
    let (_, rotor, alpha) = *rows.last().unwrap();
    assert_eq!(rotor, 1);
    let alpha = alpha.expect("a factor once declared");
    assert!((alpha - 0.4).abs() < 0.05, "final factor {alpha}");
}

#[test]
fn identify_declares_nothing_on_the_same_flight_without_a_fault() {
    let out = simulate("healthy", None);
    let rows = identify(&out.join("flight_log.csv"), &out.join("est.csv"));
    assert_eq!(rows.len(), 8000);
    assert!(rows.iter().all(|r| r.1 == 0 && r.2.is_none()), "a fault was declared on a healthy flight");
}
