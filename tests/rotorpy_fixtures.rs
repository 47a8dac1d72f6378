//! The RotorPy flight fixtures (`tests/data/rotorpy/`, made as its README.md says) are
//! what they claim to be: logs the crate's reader takes row for row, on the time grid of
//! their truth files, and flown with the stated fault — the wrench RotorPy applied
//! matches the airframe's allocation model (rotor-ftc's rotor numbering and FRD frames)
//! with the stated rotor, α and onset, and does not match it without the fault.
//! What a fault decision makes of them is for the decision's own tests.

#[path = "support/rotorpy.rs"]
mod rotorpy;

use rotor_ftc::airframe::Airframe;
use rotor_ftc::identification::log::{LogReader, Row};

/// Every fixture holds the rows t ∈ [5.3, 8) s of its flight at RotorPy's 1 kHz.
const FIRST_T: f64 = 5.3;
const ROWS: usize = 2700;
const STEP: f64 = 1e-3;
/// RotorPy's largest rotor speed for this airframe (rotorpy_hexa.toml's max_speed), rad/s.
const MAX_SPEED: f64 = 625.0;

/// All rows of a log: (t, ω, commanded effect W̄); panics on a skipped row.
fn rows<R: std::io::Read>(name: &str, mut log: LogReader<R>) -> Vec<(f64, [f64; 3], Vec<f64>)> {
    assert!(log.has_commands(), "{name}: no cmd1..cmd6 columns");
    let mut out = Vec::new();
    while let Some(row) = log.next_row().unwrap_or_else(|e| panic!("{e}")) {
        match row {
            Row::Sample { t, omega, .. } => out.push((t, [omega.x, omega.y, omega.z], log.commanded_effect().to_vec())),
            Row::Missing { t, column } => panic!("{name}: row at t = {t} s skipped: column `{column}`"),
        }
    }
    out
}

#[test]
fn fixtures_parse_row_for_row_on_a_1_khz_grid() {
    for rotorpy::Fixture { name, .. } in rotorpy::FIXTURES {
        let rows = rows(name, rotorpy::log(name));
        assert_eq!(rows.len(), ROWS, "{name}: rows");
        for (k, (t, _, w)) in rows.iter().enumerate() {
            assert!((t - (FIRST_T + k as f64 * STEP)).abs() < 1e-9, "{name}: row {k}: t = {t}");
            assert_eq!(w.len(), 6, "{name}: commands");
            assert!(w.iter().all(|&w| (0.0..=MAX_SPEED * MAX_SPEED).contains(&w)), "{name}: t = {t}: W = {w:?}");
        }
    }
}

#[test]
fn decompressed_fixture_reads_as_the_compressed_one() {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-rotorpy-fixture-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for rotorpy::Fixture { name, .. } in rotorpy::FIXTURES {
        let file = rotorpy::decompress(name, &dir);
        let plain = rows(name, LogReader::open(file.to_str().unwrap(), 6).unwrap());
        assert_eq!(plain, rows(name, rotorpy::log(name)), "{name}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn truth_files_share_the_logs_time_grid() {
    for rotorpy::Fixture { name, .. } in rotorpy::FIXTURES {
        let truth = rotorpy::truth(name);
        let log = rows(name, rotorpy::log(name));
        assert_eq!(truth.len(), log.len(), "{name}");
        for (k, (row, (t, _, _))) in truth.iter().zip(&log).enumerate() {
            assert_eq!(row[0], *t, "{name}: row {k}");
        }
    }
}

/// Mean over `t ∈ [from, to)` of the applied torque minus the model's `A diag(s) W̄`
/// (`s` = 1 but α on `rotor` from `onset` on), N·m.
fn mean_torque_residual(name: &str, fault: Option<(usize, f64, f64)>, from: f64, to: f64) -> [f64; 3] {
    let airframe = Airframe::load(rotorpy::airframe().to_str().unwrap()).unwrap();
    let columns: Vec<[f64; 4]> = airframe.rotors().iter().map(|r| r.allocation_column()).collect();
    let truth = rotorpy::truth(name);
    let log = rows(name, rotorpy::log(name));
    let (mut sum, mut n) = ([0.0; 3], 0.0);
    for (row, (t, _, w)) in truth.iter().zip(&log) {
        if *t < from || *t >= to {
            continue;
        }
        for (axis, s) in sum.iter_mut().enumerate() {
            let model: f64 = (0..6)
                .map(|i| {
                    let scale = match fault {
                        Some((rotor, alpha, onset)) if i + 1 == rotor && *t >= onset => alpha,
                        _ => 1.0,
                    };
                    columns[i][axis] * scale * w[i]
                })
                .sum();
            *s += row[1 + axis] - model;
        }
        n += 1.0;
    }
    sum.map(|s| s / n)
}

fn norm(v: [f64; 3]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// How far the model `A diag(s) W̄` may be from the applied torque, averaged over a window,
/// with the right fault, N·m. In calm air only the motors' lag (τ = 0.02 s) separates them,
/// and it averages out: 0.05 N·m. In wind RotorPy adds aerodynamic moments the model does
/// not have (blade flapping k_flap ωᵢ |v_air| ≈ 0.02 N·m per rotor at 4 m/s of air speed, rotor
/// drag, translational lift on the rotors' thrust): 1 N·m, under half the smallest loss torque
/// here, (1 − α) k_t W̄ᵢ r ≈ 2.2 N·m for α = 0.5.
fn model_error_bound(wind: bool) -> f64 {
    if wind {
        1.0
    } else {
        0.05
    }
}

/// The stated fault explains the applied torque, before and after the onset (from 0.2 s
/// after it: RotorPy's motors lag the commands by τ = 0.02 s while the controller answers
/// the loss with fast changes of the commands); without it, or with the loss put on any other rotor, at least twice
/// the bound is left over.
#[test]
fn applied_torque_matches_the_stated_fault() {
    let end = FIRST_T + ROWS as f64 * STEP;
    for rotorpy::Fixture { name, fault, wind } in rotorpy::FIXTURES {
        let bound = model_error_bound(wind);
        let onset = fault.map_or(7.0, |(_, _, onset)| onset);
        // The whole of each side, and 0.3 s on each side of the onset: an onset stated 0.3 s
        // early or late leaves a loss unexplained for most of one of these windows.
        for (from, to) in [(FIRST_T, onset), (onset - 0.3, onset), (onset + 0.05, onset + 0.35), (onset + 0.2, end)] {
            let residual = mean_torque_residual(name, fault, from, to);
            assert!(norm(residual) < bound, "{name}: t in [{from}, {to}) s, with the stated fault: {residual:?} N m");
        }
        if let Some((rotor, alpha, _)) = fault {
            let healthy = mean_torque_residual(name, None, onset + 0.2, end);
            assert!(norm(healthy) > 2.0 * bound, "{name}: without the fault: {healthy:?} N m");
            for other in (1..=6).filter(|&r| r != rotor) {
                let wrong = mean_torque_residual(name, Some((other, alpha, onset)), onset + 0.2, end);
                assert!(norm(wrong) > 2.0 * bound, "{name}: the fault put on rotor {other}: {wrong:?} N m");
            }
        }
    }
}
