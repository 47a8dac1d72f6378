//! The RotorPy flight fixtures of `tests/data/rotorpy/` (how each was made: its
//! README.md): gzip-compressed rotor-ftc logs of the paper's hexarotor flown in RotorPy
//! 3.0, each with the wrench RotorPy applied (`NAME.truth.csv.gz`). Include with
//! `#[path = "support/rotorpy.rs"] mod rotorpy;`.
#![allow(dead_code)]

use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

use flate2::read::GzDecoder;
use rotor_ftc::identification::log::LogReader;

/// One fixture, as its README.md describes it.
#[derive(Debug, Clone, Copy)]
pub struct Fixture {
    /// `NAME` of `NAME.csv.gz` and `NAME.truth.csv.gz`.
    pub name: &'static str,
    /// The fault: rotor (1-based), α, onset (s); `None`: fault-free.
    pub fault: Option<(usize, f64, f64)>,
    /// Flown with RotorPy's aerodynamics in 3 m/s of wind and 1 m/s of turbulence (else calm air).
    pub wind: bool,
}

/// The fixtures.
pub const FIXTURES: [Fixture; 3] = [
    Fixture { name: "wind_fault", fault: Some((2, 0.5, 7.0)), wind: true },
    Fixture { name: "wind_fault_free", fault: None, wind: true },
    Fixture { name: "calm_fault", fault: Some((4, 0.3, 7.0)), wind: false },
];

/// The airframe the fixtures were flown with (`rotorpy_hexa.toml` of ../shared/peer/).
pub fn airframe() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rotorpy/airframe.toml")
}

/// `tests/data/rotorpy/FILE`.
pub fn path(file: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rotorpy").join(file)
}

/// A decompressing reader of `tests/data/rotorpy/FILE` (a `.gz`).
pub fn gunzip(file: &str) -> GzDecoder<BufReader<File>> {
    let p = path(file);
    let f = File::open(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    GzDecoder::new(BufReader::new(f))
}

/// The log reader of fixture `name` (6 rotors), straight from the compressed file.
pub fn log(name: &str) -> LogReader<GzDecoder<BufReader<File>>> {
    let file = format!("{name}.csv.gz");
    LogReader::new(&file, gunzip(&file), 6).unwrap_or_else(|e| panic!("{e}"))
}

/// Fixture `name` decompressed to `dir/NAME.csv` (for the command line); its path.
pub fn decompress(name: &str, dir: &Path) -> PathBuf {
    let mut text = String::new();
    gunzip(&format!("{name}.csv.gz")).read_to_string(&mut text).unwrap_or_else(|e| panic!("{name}: {e}"));
    let out = dir.join(format!("{name}.csv"));
    std::fs::write(&out, text).unwrap_or_else(|e| panic!("{}: {e}", out.display()));
    out
}

/// The truth of fixture `name`: rows `[t, tau_x, tau_y, tau_z, thrust]` (FRD, N·m and N;
/// the thrust along body −z, positive).
pub fn truth(name: &str) -> Vec<[f64; 5]> {
    let mut text = String::new();
    gunzip(&format!("{name}.truth.csv.gz")).read_to_string(&mut text).unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,tau_x,tau_y,tau_z,thrust"), "{name}.truth.csv.gz: header");
    lines
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap_or_else(|e| panic!("{name}: {l}: {e}"))).collect();
            [v[0], v[1], v[2], v[3], v[4]]
        })
        .collect()
}
