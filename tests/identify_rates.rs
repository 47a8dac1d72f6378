//! `identify` on logs at the rates real flight logs have: this simulator's flight logs
//! (1 kHz) resampled to about 100, 250 and 1000 Hz with uneven steps (rows picked at
//! irregular intervals, nothing invented), with a fault and without; the log's first
//! step 1 µs long; a log too slow for the decision; a gyro flat-topped at its range.
//!
//! Latency figures: `cargo test --release --test identify_rates -- --nocapture`.

use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

#[path = "support/quadrotor.rs"]
mod quadrotor;
use quadrotor::quad_toml;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn scratch(name: &str) -> PathBuf {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, Ordering::SeqCst);
    let dir = std::env::temp_dir().join(format!("rotor-ftc-rates-{}-{name}-{k}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The fault of the faulty flight: rotor 1 (1-based) to α = 0.4 at 3 s.
const ONSET: f64 = 3.0;

/// `airframe` hovering for `duration` s under §4's noise, delays and mismatch, FTC off,
/// with `fault` (1-based rotor, α, time) if any; the flight log's text.
fn simulate(name: &str, airframe: &str, duration: f64, fault: Option<(usize, f64, f64)>) -> String {
    let dir = scratch(name);
    let mut scenario = format!(
        "airframe = \"{airframe}\"\nduration = {duration}\nseed = 3\n\
         [trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -2.0]\nyaw_deg = 0.0\n"
    );
    if let Some((rotor, alpha, time)) = fault {
        scenario += &format!("[[fault]]\nrotor = {rotor}\nalpha = {alpha}\ntime = {time}\n");
    }
    let path = dir.join("scenario.toml");
    std::fs::write(&path, scenario).unwrap();
    let o = bin().arg("simulate").arg(&path).arg("--no-ftc").arg("--out").arg(dir.join("out")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(dir.join("out/flight_log.csv")).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    text
}

fn faulty_log() -> &'static str {
    static LOG: OnceLock<String> = OnceLock::new();
    LOG.get_or_init(|| simulate("fault", "x8-octorotor", 6.0, Some((1, 0.4, ONSET))))
}

fn healthy_log() -> &'static str {
    static LOG: OnceLock<String> = OnceLock::new();
    LOG.get_or_init(|| simulate("healthy", "x8-octorotor", 6.0, None))
}

/// A small deterministic generator (the resampling's irregular steps).
struct Lcg(u64);

impl Lcg {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 33) % n
    }
}

/// The 1 kHz log's rows picked `lo..=hi` rows apart (uniformly, `seed`): steps of
/// `lo`–`hi` ms. With `extra`, one more row 1 µs after the first (a copy of it).
fn resample(log: &str, lo: u64, hi: u64, seed: u64, extra: bool) -> String {
    let mut lines = log.lines();
    let mut out = format!("{}\n", lines.next().unwrap());
    let rows: Vec<&str> = lines.collect();
    let mut rng = Lcg(seed);
    let mut k = 0;
    while k < rows.len() {
        out += rows[k];
        out.push('\n');
        if k == 0 && extra {
            let (t, rest) = rows[0].split_once(',').unwrap();
            let t: f64 = t.parse().unwrap();
            out += &format!("{},{rest}\n", t + 1e-6);
        }
        k += (lo + rng.below(hi - lo + 1)) as usize;
    }
    out
}

/// `identify AIRFRAME LOG` with `extra` options; the output.
fn identify(name: &str, airframe: &str, log: &str, extra: &[&str]) -> Output {
    let dir = scratch(name);
    let path = dir.join("log.csv");
    std::fs::write(&path, log).unwrap();
    let o = bin().arg("identify").arg(airframe).arg(&path).arg("--out").arg(dir.join("est.csv")).args(extra).output();
    let _ = std::fs::remove_dir_all(&dir);
    let o = o.unwrap();
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    o
}

/// The declarations of the summary: (1-based rotor, time).
fn declarations(o: &Output) -> Vec<(usize, f64)> {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| l.strip_prefix("fault: rotor "))
        .map(|l| {
            let (rotor, rest) = l.split_once(' ').unwrap();
            let t = rest.split("t = ").nth(1).unwrap().split(' ').next().unwrap();
            (rotor.parse().unwrap(), t.parse().unwrap())
        })
        .collect()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The rates of the tests: (label, rows apart lo..=hi, seed).
const RATES: [(&str, u64, u64, u64); 3] = [("100 Hz", 7, 13, 11), ("250 Hz", 3, 5, 12), ("1000 Hz", 1, 2, 13)];

/// The 1 kHz pattern drops rows at random (steps of 1 or 2 ms, mean 1.5 ms); the others
/// jitter by ±30 % around their period.
#[test]
fn the_default_decision_names_the_rotor_within_a_tenth_of_a_second_at_each_rate() {
    for (label, lo, hi, seed) in RATES {
        let log = resample(faulty_log(), lo, hi, seed, true);
        let o = identify("fault", "x8-octorotor", &log, &[]);
        let d = declarations(&o);
        eprintln!("{label}: declarations {d:?}, latency {:.4} s", d.first().map_or(f64::NAN, |d| d.1 - ONSET));
        assert!(!d.is_empty(), "{label}: nothing declared\n{}", stdout(&o));
        assert_eq!(d[0].0, 1, "{label}: the first rotor named: {d:?}");
        assert!(d[0].1 > ONSET && d[0].1 - ONSET <= 0.1, "{label}: declared at {} s", d[0].1);
        assert!(d.iter().all(|d| d.0 == 1), "{label}: a healthy rotor declared: {d:?}");
        assert!(!stderr(&o).contains("warning"), "{label}: {}", stderr(&o));
        let end = stdout(&o);
        let factors = end.lines().find_map(|l| l.strip_prefix("fault factors at the end: [")).unwrap();
        let f1: f64 = factors.split(',').next().unwrap().parse().unwrap();
        assert!((f1 - 0.4).abs() <= 0.05, "{label}: rotor 1's factor {f1}");
    }
}

#[test]
fn nothing_is_declared_on_the_fault_free_flight_at_each_rate() {
    for (label, lo, hi, seed) in RATES {
        let log = resample(healthy_log(), lo, hi, seed, true);
        let o = identify("healthy", "x8-octorotor", &log, &[]);
        assert_eq!(declarations(&o), vec![], "{label}: {}", stdout(&o));
        assert!(stdout(&o).contains("fault: none declared"), "{label}: {}", stdout(&o));
        assert!(!stderr(&o).contains("warning"), "{label}: {}", stderr(&o));
    }
}

/// A row 1 µs after the first used to set the whole log's step (the detector's motor
/// model and gyro delay at 1 µs: a healthy rotor declared, and a total loss): now each
/// row's own step is used, and the decision is the one on the log without the row.
#[test]
fn one_extra_row_a_microsecond_after_the_first_changes_nothing() {
    for (log, name) in [(faulty_log(), "fault"), (healthy_log(), "healthy")] {
        let plain = declarations(&identify(name, "x8-octorotor", log, &[]));
        let with_row = declarations(&identify(name, "x8-octorotor", &resample(log, 1, 1, 0, true), &[]));
        assert_eq!(plain.len(), with_row.len(), "{name}: {plain:?} against {with_row:?}");
        for (a, b) in plain.iter().zip(&with_row) {
            assert_eq!(a.0, b.0, "{name}: {plain:?} against {with_row:?}");
            assert!((a.1 - b.1).abs() <= 0.002, "{name}: {plain:?} against {with_row:?}");
        }
        if name == "fault" {
            assert_eq!(plain.first().map(|d| d.0), Some(1), "{plain:?}");
        }
    }
}

/// A 50 Hz log (steps of 20 ms, longer than the 15 ms the decision supports): exit 0, the
/// identifier's wrench, and a warning naming the log's rate and the limit; a 100 Hz log
/// with a few steps of 20 ms says how many it was not made across.
#[test]
fn a_log_too_slow_for_the_decision_says_so() {
    let slow = resample(faulty_log(), 20, 20, 0, false);
    let o = identify("slow", "x8-octorotor", &slow, &[]);
    let err = stderr(&o);
    assert!(err.contains("warning: glr: this log is too slow for the decision"), "{err}");
    assert!(err.contains("20.000 ms (50.0 Hz)") && err.contains("up to 15 ms"), "{err}");
    assert_eq!(declarations(&o), vec![], "{}", stdout(&o));
    assert!(stdout(&o).contains("too slow"), "{}", stdout(&o));
    // A step of 20 ms now and then in a 100 Hz log (every 50th row dropped).
    let mut text = String::new();
    for (k, line) in resample(healthy_log(), 10, 10, 0, false).lines().enumerate() {
        if k == 0 || k % 50 != 0 {
            text += line;
            text.push('\n');
        }
    }
    let o = identify("gaps", "x8-octorotor", &text, &[]);
    let err = stderr(&o);
    assert!(err.contains("steps are longer than 15 ms (the longest 20.000 ms"), "{err}");
    assert_eq!(declarations(&o), vec![]);
}

/// The log with every gyro value clipped to `±range` (as a sensor at its range writes it).
fn clip_gyro(log: &str, range: f64) -> (String, usize) {
    let mut lines = log.lines();
    let header = lines.next().unwrap();
    let names: Vec<&str> = header.split(',').collect();
    let gyro: Vec<usize> = ["wx", "wy", "wz"].iter().map(|n| names.iter().position(|c| c == n).unwrap()).collect();
    let (mut out, mut clipped) = (format!("{header}\n"), 0);
    for line in lines {
        let mut f: Vec<String> = line.split(',').map(str::to_string).collect();
        for &c in &gyro {
            let x: f64 = f[c].parse().unwrap();
            if x.abs() > range {
                f[c] = format!("{}", range.copysign(x));
                clipped += 1;
            }
        }
        out += &f.join(",");
        out.push('\n');
    }
    (out, clipped)
}

/// A quadrotor losing rotor 1 completely at 2 s tumbles; its gyro, clipped at ±4.4 rad/s
/// (250 °/s), is flat for most of the rest of the flight. `identify` reports the clipped
/// interval(s), and neither decision declares a fault at a clipped row (nor, for `paper`,
/// while its identifier settles after one).
#[test]
fn a_clipped_gyro_is_reported_and_no_decision_is_made_from_it() {
    let dir = scratch("quad-airframe");
    let quad = dir.join("quad.toml");
    std::fs::write(&quad, quad_toml()).unwrap();
    let quad = quad.to_str().unwrap().to_string();
    let log = simulate("quad", &quad, 4.0, Some((1, 0.0, 2.0)));
    let (clipped_log, clipped) = clip_gyro(&log, 4.4);
    assert!(clipped > 100, "the tumble reaches the range: {clipped} values clipped");
    for (detector, settle) in [("glr", 0.0), ("paper", 1.0)] {
        let o = identify("quad", &quad, &clipped_log, &["--detector", detector]);
        let text = stdout(&o);
        let intervals: Vec<(f64, f64)> = text
            .lines()
            .filter_map(|l| l.strip_prefix("clipped: the gyro is flat at 4.4 rad/s on axis "))
            .map(|l| {
                let from = l.split("from t = ").nth(1).unwrap();
                let (a, b) = from.split_once(" to ").unwrap();
                (a.parse().unwrap(), b.split(' ').next().unwrap().parse().unwrap())
            })
            .collect();
        assert!(!intervals.is_empty(), "{detector}: {text}");
        assert!(intervals.iter().all(|i| i.0 > 2.0 && i.1 >= i.0), "{detector}: {intervals:?}");
        let total: f64 = intervals.iter().map(|i| i.1 - i.0).sum();
        assert!(total > 0.5, "{detector}: {intervals:?}");
        for (rotor, t) in declarations(&o) {
            assert!(
                intervals.iter().all(|i| t < i.0 || t > i.1 + settle),
                "{detector}: rotor {rotor} declared at {t} s, within a clipped interval {intervals:?}"
            );
        }
        eprintln!("{detector}: clipped {intervals:?}, declarations {:?}", declarations(&o));
    }
    let _ = std::fs::remove_dir_all(&dir);
}
