//! `rotor-ftc identify` through the binary: the committed hand-made log, generated
//! logs (quadrotor, a non-isolable octorotor), and bad logs.
//!
//! The committed log `tests/data/hexarotor_rotor2_half.csv` comes from
//! [`generate_committed_log`] (run it with `cargo test --release --test identify_cli --
//! --ignored`): the paper's hexarotor holding level attitude under a PD attitude
//! controller, rotor 2 losing half its effectiveness (α = 0.5) at t = 2.5 s, logged at
//! 100 Hz for 6 s with noise σ = 1e-3 rad/s on ω and 1e-2 m/s on v (seed 7), and three
//! rows with a NaN.

mod identification_support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use identification_support::Plant;
use nalgebra::{Vector3, Vector4};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rotor_ftc::airframe::{presets, Airframe};
use rotor_ftc::identification::GRAVITY;

const COMMITTED: &str = "tests/data/hexarotor_rotor2_half.csv";

#[path = "support/quadrotor.rs"]
mod quadrotor;
use quadrotor::quad_toml;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-identify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// A fault: 0-based rotor, factor α, onset time.
type Fault = (usize, f64, f64);

/// Fly `airframe` under a PD attitude controller with vertical-speed damping and
/// write a log in the `identify` format (module docs). Deterministic for a seed.
fn fly(airframe: &Airframe, fault: Option<Fault>, seconds: f64, rate: f64, seed: u64, nan_rows: &[usize]) -> String {
    let a = airframe.allocation_matrix();
    let pinv = a.factorize().unwrap().pseudo_inverse_rows();
    let n = airframe.rotor_count();
    let m = airframe.mass().unwrap();
    let j = airframe.inertia().unwrap();
    let max_w =
        airframe.rotors().iter().map(|r| r.max_speed.expect("the preset has speed limits").powi(2)).collect::<Vec<_>>();
    let mut plant = Plant::new(m, j);
    plant.rotation = rotor_ftc::geometry::exp_so3(&Vector3::new(0.05, -0.04, 0.0));
    let mut rng = StdRng::seed_from_u64(seed);
    let (nw, nv) = (Normal::new(0.0, 1e-3).unwrap(), Normal::new(0.0, 1e-2).unwrap());
    let dt = 1.0 / rate;
    let mut header = String::from("t,wx,wy,wz,vx,vy,vz,r11,r12,r13,r21,r22,r23,r31,r32,r33");
    for i in 1..=n {
        header += &format!(",cmd{i}");
    }
    let mut text = header + "\n";
    let steps = (seconds * rate).round() as usize;
    for k in 0..=steps {
        let t = k as f64 * dt;
        // Controller on the true state: τ̄ = −k_R e_R − k_Ω ω + ω × Mω, T̄ = m (g + 2 v_z) / R₃₃.
        let r = plant.rotation;
        let skew = r - r.transpose();
        let e_r = Vector3::new(skew[(2, 1)], skew[(0, 2)], skew[(1, 0)]) * 0.5;
        let w = plant.omega;
        let tau = -(j * e_r) * 80.0 - (j * w) * 16.0 + w.cross(&(j * w));
        let thrust = m * (GRAVITY + 2.0 * plant.velocity.z) / r[(2, 2)].max(0.5);
        let wrench = [tau.x, tau.y, tau.z, thrust];
        let commanded: Vec<f64> =
            (0..n).map(|i| (0..4).map(|c| pinv[i][c] * wrench[c]).sum::<f64>().clamp(0.0, max_w[i])).collect();
        // Log the sample at t (noisy measurement, commanded speeds).
        // Digits: well below the noise (ω, v) or the checks (R orthonormal to 1e-3).
        let mut row = vec![format!("{t:.4}")];
        for (i, x) in [w.x, w.y, w.z].iter().enumerate() {
            let v = x + nw.sample(&mut rng);
            row.push(if i == 0 && nan_rows.contains(&k) { "NaN".into() } else { format!("{v:.6}") });
        }
        for x in plant.velocity.iter() {
            row.push(format!("{:.5}", x + nv.sample(&mut rng)));
        }
        for i in 0..3 {
            for c in 0..3 {
                row.push(format!("{:.8}", r[(i, c)]));
            }
        }
        for wi in &commanded {
            row.push(format!("{:.4}", wi.sqrt()));
        }
        text += &(row.join(",") + "\n");
        // The true wrench A Λ W̄ drives the plant until the next sample.
        let factors: Vec<f64> = (0..n)
            .map(|i| match fault {
                Some((rotor, alpha, onset)) if rotor == i && t >= onset => alpha,
                _ => 1.0,
            })
            .collect();
        let effect: Vec<f64> = commanded.iter().zip(&factors).map(|(w, f)| w * f).collect();
        plant.advance(dt, &Vector4::from(a.wrench(&effect)), 10);
    }
    text
}

fn committed_log_text() -> String {
    fly(&presets::paper_hexarotor(), Some((1, 0.5, 2.5)), 6.0, 100.0, 7, &[100, 350, 501])
}

#[test]
#[ignore = "writes tests/data/hexarotor_rotor2_half.csv; run once, commit the file"]
fn generate_committed_log() {
    std::fs::write(COMMITTED, committed_log_text()).unwrap();
}

#[test]
fn committed_log_is_what_the_generator_writes() {
    let on_disk = std::fs::read_to_string(COMMITTED).unwrap();
    assert!(on_disk == committed_log_text(), "regenerate with --ignored generate_committed_log");
}

fn identify(airframe: &str, log: &Path, out: &Path, extra: &[&str]) -> Output {
    bin().arg("identify").arg(airframe).arg(log).arg("--out").arg(out).args(extra).output().unwrap()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// EST rows as (t, wrench fields, fault_rotor, alpha).
fn read_est(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t,tau_x,tau_y,tau_z,thrust,fault_rotor,alpha"));
    lines.map(|l| l.split(',').map(str::to_string).collect()).collect()
}

#[test]
fn committed_hexarotor_log_recovers_the_injected_fault() {
    // With the default smoothing of the monitor's inputs (0.1 s) and without it.
    for smooth in [None, Some("0")] {
        let out = scratch("hex_est.csv");
        // The paper's decision rule (the logs of this file are made without the motor
        // lag that `--detector glr` models; `ftc_detector.rs` replays simulated logs with it).
        let mut extra = vec!["--detector", "paper"];
        extra.extend(smooth.map(|s| vec!["--smooth", s]).unwrap_or_default());
        let o = identify("paper-hexarotor", Path::new(COMMITTED), &out, &extra);
        let text = stdout(&o);
        eprintln!("{text}{}", stderr(&o));
        assert!(o.status.success());
        assert!(text.contains("598 rows used, 3 skipped"), "{text}");
        let est = read_est(&out);
        assert_eq!(est.len(), 601, "one EST row per log row");
        // Skipped rows carry no estimate.
        assert_eq!(est[100][1], "");
        // No declaration before the fault; rotor 2 afterwards, with α̂ near 0.5.
        let first = est.iter().find(|r| r[5] != "0").expect("a fault is declared");
        let t_detect: f64 = first[0].parse().unwrap();
        assert_eq!(first[5], "2", "rotor 2 is the faulty one");
        assert!(t_detect > 2.5 && t_detect < 4.0, "declared at {t_detect} s");
        let last = est.last().unwrap();
        assert_eq!(last[5], "2");
        let alpha: f64 = last[6].parse().unwrap();
        assert!((alpha - 0.5).abs() < 0.05, "final alpha {alpha}");
        assert!(text.contains("fault: rotor 2 declared at t = "), "{text}");
    }
}

#[test]
fn skipped_rows_leave_the_estimate_as_if_they_were_not_in_the_log() {
    // The committed log with its NaN rows, and the same log with those rows deleted:
    // every other EST row is identical.
    let text = std::fs::read_to_string(COMMITTED).unwrap();
    let without: String = text.lines().filter(|l| !l.contains("NaN")).map(|l| l.to_string() + "\n").collect();
    assert_eq!(text.lines().count() - without.lines().count(), 3);
    let log = scratch("without_nan.csv");
    std::fs::write(&log, without).unwrap();
    let (a, b) = (scratch("with_est.csv"), scratch("without_est.csv"));
    assert!(identify("paper-hexarotor", Path::new(COMMITTED), &a, &[]).status.success());
    assert!(identify("paper-hexarotor", &log, &b, &[]).status.success());
    let kept: Vec<Vec<String>> = read_est(&a).into_iter().filter(|r| !r[1].is_empty()).collect();
    assert_eq!(kept, read_est(&b));
}

#[test]
fn quadrotor_goes_through_the_same_path() {
    let af_path = scratch("quad.toml");
    std::fs::write(&af_path, quad_toml()).unwrap();
    let quad = Airframe::load(af_path.to_str().unwrap()).unwrap();
    let log = scratch("quad.csv");
    std::fs::write(&log, fly(&quad, Some((0, 0.7, 2.0)), 5.0, 250.0, 3, &[])).unwrap();
    let out = scratch("quad_est.csv");
    let o = identify(af_path.to_str().unwrap(), &log, &out, &["--detector", "paper"]);
    let text = stdout(&o);
    assert!(o.status.success(), "{text}{}", stderr(&o));
    assert!(text.contains("fault: rotor 1 declared"), "{text}");
    let last = read_est(&out).pop().unwrap();
    let alpha: f64 = last[6].parse().unwrap();
    assert!((alpha - 0.7).abs() < 0.05, "final alpha {alpha}");
}

#[test]
fn non_isolable_airframe_gets_its_wrench_and_says_why_no_rotor_is_named() {
    let oct = presets::paper_octorotor_as_printed();
    let log = scratch("oct.csv");
    std::fs::write(&log, fly(&oct, Some((5, 0.5, 2.0)), 4.0, 200.0, 5, &[])).unwrap();
    let out = scratch("oct_est.csv");
    let o = identify("paper-octorotor", &log, &out, &["--detector", "paper"]);
    let text = stdout(&o);
    assert!(o.status.success(), "{text}{}", stderr(&o));
    assert!(text.contains("isolation: no rotor can be named on this airframe: "), "{text}");
    let est = read_est(&out);
    assert!(est.iter().all(|r| r[5] == "0" && r[6].is_empty()));
    // The wrench is identified all the same: thrust near m g in hover before the fault.
    let hover: f64 = est[300][4].parse().unwrap();
    assert!((hover - 6.05 * GRAVITY).abs() < 0.5, "thrust {hover}");
}

#[test]
fn log_without_commands_identifies_the_wrench_only() {
    let text = committed_log_text();
    let stripped: String = text.lines().map(|l| l.split(',').take(16).collect::<Vec<_>>().join(",") + "\n").collect();
    let log = scratch("nocmd.csv");
    std::fs::write(&log, stripped).unwrap();
    let out = scratch("nocmd_est.csv");
    let o = identify("paper-hexarotor", &log, &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("isolation: off (the log has no cmd1..cmd6 columns)"), "{}", stdout(&o));
}

/// Run on a modified copy of the committed log; expect exit 2 and `needles` in stderr.
fn expect_bad(name: &str, edit: impl Fn(&str) -> String, airframe: &str, needles: &[&str]) -> PathBuf {
    let log = scratch(name);
    std::fs::write(&log, edit(&committed_log_text())).unwrap();
    let out = scratch(&format!("{name}.est"));
    let o = identify(airframe, &log, &out, &[]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{name}: {err}");
    assert!(err.contains(log.to_str().unwrap()), "{name}: message names the file: {err}");
    for n in needles {
        assert!(err.contains(n), "{name}: expected `{n}` in: {err}");
    }
    out
}

#[test]
fn bad_logs_exit_2_naming_file_place_and_expectation() {
    expect_bad("missing.csv", |t| t.replacen(",vz,", ",speed_z,", 1), "paper-hexarotor", &["column `vz` is missing"]);
    expect_bad(
        "degrees.csv",
        |t| t.replacen(",wy,", ",wy_deg,", 1),
        "paper-hexarotor",
        &["column `wy_deg`: unknown unit; expected column `wy` in rad/s"],
    );
    expect_bad(
        "rotors.csv",
        |t| t.to_string(),
        "x8-octorotor",
        &["columns cmd1..cmd6: expected cmd1..cmd8, one per rotor of the airframe"],
    );
    // Non-increasing time at data row 501 (line 502): rows before it are kept in EST.
    let out = expect_bad(
        "time.csv",
        |t| {
            let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
            let prev = lines[500].clone();
            lines[501] = prev;
            lines.join("\n") + "\n"
        },
        "paper-hexarotor",
        &["line 502, column `t`: expected a time after", "(strictly increasing)"],
    );
    assert_eq!(read_est(&out).len(), 500, "the rows before the bad one are in EST");
    expect_bad(
        "text.csv",
        |t| {
            let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
            let mut cells: Vec<&str> = lines[10].split(',').collect();
            cells[4] = "fast";
            lines[10] = cells.join(",");
            lines.join("\n") + "\n"
        },
        "paper-hexarotor",
        &["line 11, column `vx`: expected a number, got `fast`"],
    );
    let o = identify("paper-hexarotor", Path::new(COMMITTED), &scratch("s.csv"), &["--smooth", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--smooth: expected a finite time constant"), "{}", stderr(&o));
    let o = identify("paper-hexarotor", Path::new(COMMITTED), &scratch("g.csv"), &["--gamma", "-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--gamma: expected a finite number > 0"), "{}", stderr(&o));
    // γ below the attainable level with the paper's weight: an error, not NaN.
    let o = identify("paper-hexarotor", Path::new(COMMITTED), &scratch("g2.csv"), &["--gamma", "0.5"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("lost positive definiteness"), "{}", stderr(&o));
}

#[test]
fn airframe_without_mass_is_rejected() {
    let af = scratch("nomass.toml");
    std::fs::write(&af, quad_toml().replace("mass = 1.5\n", "")).unwrap();
    let o = identify(af.to_str().unwrap(), Path::new(COMMITTED), &scratch("nm.csv"), &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("`mass` is missing"), "{}", stderr(&o));
}

/// A log written with CRLF line ends: a bad value is named at the same line (and the
/// same message) as in the LF log, and a good CRLF log gives the LF log's estimates.
#[test]
fn a_crlf_log_names_the_same_line_and_gives_the_same_estimates() {
    let text = committed_log_text();
    let crlf = text.replace('\n', "\r\n");
    let (lf_path, crlf_path) = (scratch("crlf-good-lf.csv"), scratch("crlf-good.csv"));
    std::fs::write(&lf_path, &text).unwrap();
    std::fs::write(&crlf_path, &crlf).unwrap();
    let (est_lf, est_crlf) = (scratch("crlf-good-lf.est.csv"), scratch("crlf-good.est.csv"));
    let (a, b) =
        (identify("paper-hexarotor", &lf_path, &est_lf, &[]), identify("paper-hexarotor", &crlf_path, &est_crlf, &[]));
    assert!(a.status.success() && b.status.success(), "{} / {}", stderr(&a), stderr(&b));
    assert_eq!(read_est(&est_lf), read_est(&est_crlf));
    // Line 40 (a data row) made bad, in both.
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    lines[39] = lines[39].replacen(',', ",oops", 1);
    let bad_lf = lines.join("\n") + "\n";
    let bad_crlf = bad_lf.replace('\n', "\r\n");
    let mut messages = Vec::new();
    for (name, body) in [("crlf-bad-lf.csv", bad_lf), ("crlf-bad.csv", bad_crlf)] {
        let path = scratch(name);
        std::fs::write(&path, body).unwrap();
        let o = identify("paper-hexarotor", &path, &scratch(&format!("{name}.est")), &[]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        messages.push(stderr(&o).replace(name, "LOG"));
    }
    assert_eq!(messages[0], messages[1]);
    assert!(messages[0].contains("line 40,"), "{}", messages[0]);
}
