//! `rotor-ftc identify --detector glr` on two RotorPy 3.0 flights this project did not
//! make (`tests/data/rotorpy/README.md`: another simulator's controller, first-order
//! motors, gyro noise 0.005 rad/s, no sensor delay), told only the airframe and the
//! gyro delay 0 — not the noise: the goals on flights from another simulator, shortened
//! (the right rotor and no other, |α̂ − α| ≤ 0.05, latency ≤ 0.15 s; the fault-free
//! flight quiet).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/rotorpy");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-rotorpy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Decompress `NAME.csv.gz` into the scratch folder; its path.
fn flight(name: &str) -> PathBuf {
    let gz = std::fs::File::open(Path::new(DATA).join(format!("{name}.csv.gz"))).unwrap();
    let mut text = String::new();
    flate2::read::GzDecoder::new(gz).read_to_string(&mut text).unwrap();
    let path = scratch(&format!("{name}.csv"));
    std::fs::write(&path, text).unwrap();
    path
}

/// The declarations `identify` prints: (1-based rotor, time, factor).
fn identify(name: &str) -> (Vec<(usize, f64, f64)>, String) {
    let log = flight(name);
    let o = Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
        .arg("identify")
        .arg(Path::new(DATA).join("airframe.toml"))
        .arg(&log)
        .arg("--out")
        .arg(scratch(&format!("{name}.est.csv")))
        .args(["--detector", "glr", "--gyro-delay", "0"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{stdout}{}", String::from_utf8_lossy(&o.stderr));
    let declared = stdout
        .lines()
        .filter_map(|l| l.strip_prefix("fault: rotor "))
        .map(|l| {
            let (rotor, rest) = l.split_once(" declared at t = ").unwrap();
            let (t, rest) = rest.split_once(" s").unwrap();
            let factor = rest.rsplit_once("= ").unwrap().1;
            (rotor.parse().unwrap(), t.parse().unwrap(), factor.trim().parse().unwrap())
        })
        .collect();
    (declared, stdout)
}

#[test]
fn a_rotorpy_loss_is_declared_on_the_right_rotor_only_fast_and_with_its_factor() {
    let (declared, stdout) = identify("A03");
    // Truth: rotor 6 at α = 0.452 from t = 7.612 s.
    assert_eq!(declared.len(), 1, "{stdout}");
    let (rotor, t, factor) = declared[0];
    assert_eq!(rotor, 6, "{stdout}");
    assert!(t >= 7.612 && t - 7.612 <= 0.15, "latency {} s\n{stdout}", t - 7.612);
    assert!((factor - 0.452).abs() <= 0.05, "factor {factor}\n{stdout}");
    assert!(!stdout.contains("withdrawn"), "{stdout}");
}

#[test]
fn a_fault_free_rotorpy_flight_is_quiet() {
    let (declared, stdout) = identify("A09");
    assert!(declared.is_empty(), "{stdout}");
    assert!(stdout.contains("fault: none declared"), "{stdout}");
}
