//! Robustness: damaged and extreme scenarios and airframes, through the
//! library and the CLI. Never a panic, an abort or an unbounded allocation; a bad value
//! is an error naming the file and the field; what is accepted is within the stated
//! limits (`docs/src/limits.md`) and runs to a finite result (or a reported divergence).

use std::path::{Path, PathBuf};
use std::process::Command;

use nalgebra::Vector3;
use proptest::prelude::*;
use rotor_ftc::airframe::presets;
use rotor_ftc::simulation::flight::trajectory::Trajectory;
use rotor_ftc::simulation::output::record::{self, RecordOptions, RunLabels};
use rotor_ftc::simulation::runner::NoFaultTolerance;
use rotor_ftc::simulation::scenario::{limits, Scenario};
use rotor_ftc::simulation::world::sensors::Delays;

const GOOD: &str =
    "airframe = \"paper-hexarotor\"\nduration = 0.2\n[trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -1.0]\n";

fn load(text: &str) -> Result<Scenario, String> {
    Scenario::from_toml_str(text, "s.toml", "s", Path::new("")).map_err(|e| e.to_string())
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-robust-scn-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Every case found by the adversarial inputs that used to panic, abort or allocate
/// gigabytes: now a load-time error naming the file and the field.
#[test]
fn the_issues_panics_and_aborts_are_named_errors() {
    let cases: [(&str, String, &str); 10] = [
        ("step 5e-324", GOOD.replace("duration = 0.2", "duration = 0.2\nstep = 5e-324"), "`step`"),
        ("step 1e-9", GOOD.replace("duration = 0.2", "duration = 0.2\nstep = 1e-9"), "`step`"),
        ("velocity delay 1e20", format!("{GOOD}[delays]\nvelocity = 1e20\n"), "`delays.velocity`"),
        ("velocity delay 1e4", format!("{GOOD}[delays]\nvelocity = 1e4\n"), "`delays.velocity`"),
        ("delay beyond the duration", format!("{GOOD}[delays]\nposition = 0.5\n"), "`delays.position`"),
        ("duration 1e20", GOOD.replace("duration = 0.2", "duration = 1e20"), "`duration`"),
        ("duration 1e9", GOOD.replace("duration = 0.2", "duration = 1e9"), "`duration`"),
        ("duration 1e6", GOOD.replace("duration = 0.2", "duration = 1e6"), "`duration`"),
        ("name ../x", format!("name = \"../x\"\n{GOOD}"), "`name`"),
        ("absolute name", format!("name = \"/tmp/x\"\n{GOOD}"), "`name`"),
    ];
    for (what, text, field) in cases {
        let e = load(&text).expect_err(what);
        assert!(e.starts_with("s.toml: ") && e.contains(field), "{what}: {e}");
    }
    // Steps within the limits but too many of them: the ratio is named.
    let e = load(&GOOD.replace("duration = 0.2", "duration = 50000.0")).unwrap_err();
    assert!(e.contains("`duration`: expected at most 1e7 steps"), "{e}");
    // The limits themselves are accepted (the corners of the limits table, `docs/src/limits.md`).
    let corner = GOOD.replace("duration = 0.2", "duration = 1.0\nstep = 1e-5")
        + "[delays]\nvelocity = 1.0\nposition = 1.0\nattitude = 1.0\nangular_velocity = 1.0\n";
    let s = load(&corner).unwrap();
    assert!(s.build(NoFaultTolerance).is_ok());
}

/// A scenario built in code is held to the same validation, with the same message.
#[test]
fn the_builder_validates_like_a_file() {
    let hover = Trajectory::hover(Vector3::new(0.0, 0.0, -1.0), 0.0).unwrap();
    let from_code = Scenario::builder("s")
        .origin("s.toml")
        .airframe(presets::paper_hexarotor())
        .trajectory(hover.clone())
        .duration(0.2)
        .step(0.5)
        .build()
        .unwrap_err()
        .to_string();
    let from_file = load(&GOOD.replace("duration = 0.2", "duration = 0.2\nstep = 0.5")).unwrap_err();
    assert_eq!(from_code, from_file);
    let ok = Scenario::builder("s").airframe(presets::paper_hexarotor()).trajectory(hover.clone()).duration(0.2);
    let built = ok.clone().build().unwrap();
    let file = load(GOOD).unwrap();
    assert_eq!(
        (built.step, built.output_rate, built.delays, built.noise),
        (file.step, file.output_rate, file.delays, file.noise)
    );
    assert_eq!(built.initial.position, file.initial.position);
    let mut delays = Delays::PAPER;
    delays.velocity = 1e20;
    let e = ok.clone().delays(delays).build().unwrap_err();
    assert!(e.to_string().contains("`delays.velocity`"), "{e}");
    let e = Scenario::builder("../up").airframe(presets::paper_hexarotor()).trajectory(hover).duration(1.0).build();
    assert!(e.unwrap_err().to_string().contains("`name`"));
    // A loaded scenario changed in code is checked again before it runs.
    let mut s = load(GOOD).unwrap();
    s.step = 5e-324;
    let e = s.build(NoFaultTolerance).err().expect("refused");
    assert!(e.to_string().contains("`step`"), "{e}");
}

/// Extreme numbers for one field at a time.
fn extreme() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(0.0),
        Just(-0.0),
        Just(5e-324),
        Just(f64::MIN_POSITIVE),
        Just(1e-300),
        Just(1e300),
        Just(f64::MAX),
        Just(-1e300),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        -1e6f64..1e6,
        0.0f64..2.0,
    ]
}

fn toml_number(v: f64) -> String {
    if v.is_nan() {
        "nan".into()
    } else if v == f64::INFINITY {
        "inf".into()
    } else if v == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{v:e}")
    }
}

/// `(section, key)` of every numeric scenario value (`""`: top level).
const KEYS: [(&str, &str); 27] = [
    ("", "duration"),
    ("", "step"),
    ("", "output_rate"),
    ("noise", "angular_velocity"),
    ("noise", "attitude"),
    ("noise", "velocity"),
    ("noise", "position"),
    ("delays", "angular_velocity"),
    ("delays", "attitude"),
    ("delays", "velocity"),
    ("delays", "position"),
    ("mismatch", "factor"),
    ("motor", "two_zeta"),
    ("motor", "natural_frequency"),
    ("gains", "position"),
    ("gains", "velocity"),
    ("gains", "attitude"),
    ("gains", "rate"),
    ("gains", "max_acceleration_g"),
    ("gains", "max_error_speed"),
    ("gains", "min_thrust_fraction"),
    ("ftc", "start_time"),
    ("initial", "position"),
    ("initial", "velocity"),
    ("initial", "angular_velocity"),
    ("disturbance", "force"),
    ("disturbance", "torque"),
];

fn with_value(section: &str, key: &str, v: f64) -> String {
    let n = toml_number(v);
    let value = if ["initial", "disturbance"].contains(&section) { format!("[{n}, 0.0, {n}]") } else { n };
    match section {
        "" => format!("{key} = {value}\n{}", GOOD.replace(&format!("{key} = 0.2\n"), "")),
        _ => format!("{GOOD}[{section}]\n{key} = {value}\n"),
    }
}

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(160))]

    /// Library: any value in any field is either refused naming that field, or within
    /// the limits, and then the loop builds and a few steps stay finite or are reported
    /// as a divergence.
    #[test]
    fn any_value_in_any_field_is_refused_by_name_or_runs(k in 0..KEYS.len(), v in extreme()) {
        let (section, key) = KEYS[k];
        let text = with_value(section, key, v);
        let field = if section.is_empty() { key.to_string() } else { format!("{section}.{key}") };
        match load(&text) {
            Err(e) => {
                // The ratio duration/step is reported on `duration`; a duration shorter
                // than the default delays on the delay it conflicts with.
                let named = e.contains(&format!("`{field}`"))
                    || (field == "step" && e.contains("`duration`"))
                    || (field == "duration" && e.contains("`delays.") && e.contains("at most the duration"));
                prop_assert!(named, "{field} = {v}: {e}");
            }
            Ok(s) => {
                prop_assert!(s.duration <= limits::MAX_DURATION_S && s.duration / s.step <= limits::MAX_STEPS);
                prop_assert!(s.step >= limits::MIN_STEP_S && s.step <= limits::MAX_STEP_S);
                let d = s.delays;
                for x in [d.angular_velocity, d.attitude, d.velocity, d.position] {
                    prop_assert!(x <= limits::MAX_DELAY_S && x <= s.duration);
                }
                if s.duration / s.step <= 20_000.0 {
                    let mut sim = s.build(NoFaultTolerance).map_err(|e| TestCaseError::fail(e.to_string()))?;
                    let options = RecordOptions { duration: s.duration.min(0.05), output_rate: s.output_rate, flight_log: false, alpha_window: 5.0 };
                    let labels = RunLabels { scenario: &s.name, ftc: false, seed: s.seed };
                    let rec = record::run(&mut sim, &options, &labels, &mut |_| {}).map_err(|e| TestCaseError::fail(e.to_string()))?;
                    prop_assert!(rec.summary.diverged || rec.summary.pos_rmse_m.is_finite(), "{field} = {v}: {:?}", rec.summary);
                }
            }
        }
    }

    /// Library: damaged and extreme airframe files referenced by a scenario.
    #[test]
    fn extreme_airframes_are_refused_or_run(kt in extreme(), mass in extreme(), x in extreme(), max_speed in extreme()) {
        let dir = std::env::temp_dir().join(format!("rotor-ftc-robust-af-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut af = format!(
            "name = \"q\"\nmass = {}\ninertia = [0.02, 0.02, 0.04]\nthrust_coefficient = {}\ntorque_coefficient = 1e-7\nmax_speed = {}\n",
            toml_number(mass), toml_number(kt), toml_number(max_speed)
        );
        for (i, (px, py)) in [(x, 0.2), (-0.2, 0.2), (-0.2, -0.2), (0.2, -0.2)].iter().enumerate() {
            let spin = if i % 2 == 0 { "ccw" } else { "cw" };
            af.push_str(&format!("[[rotor]]\nposition = [{}, {}, 0.0]\nspin = \"{spin}\"\n", toml_number(*px), py));
        }
        let path = dir.join("q.toml");
        std::fs::write(&path, af).unwrap();
        let text = GOOD.replace("\"paper-hexarotor\"", &format!("{:?}", path.display().to_string()));
        if let Ok(s) = load(&text) {
            if let Ok(mut sim) = s.build(NoFaultTolerance) {
                let options = RecordOptions { duration: 0.05, output_rate: 100.0, flight_log: false, alpha_window: 5.0 };
                let labels = RunLabels { scenario: "q", ftc: false, seed: 1 };
                let rec = record::run(&mut sim, &options, &labels, &mut |_| {}).map_err(|e| TestCaseError::fail(e.to_string()))?;
                prop_assert!(rec.summary.diverged || rec.summary.pos_rmse_m.is_finite());
            }
        }
    }
}

/// CLI: the same cases exit 2 with one line naming the file and the field, and write
/// nothing; an accepted extreme scenario exits 0 or 1 with finite summaries.
#[test]
fn cli_refuses_by_name_and_never_exits_0_with_non_finite_numbers() {
    let dir = scratch("cli");
    for (i, (k, v)) in
        [(1usize, 5e-324), (9, 1e20), (0, 1e20), (12, 0.0), (22, f64::NAN), (3, 1e300)].into_iter().enumerate()
    {
        let (section, key) = KEYS[k];
        let path = dir.join(format!("bad{i}.toml"));
        std::fs::write(&path, with_value(section, key, v)).unwrap();
        let out_dir = dir.join(format!("out{i}"));
        let o = bin().arg("simulate").arg(&path).arg("--out").arg(&out_dir).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{section}.{key} = {v}: {err}");
        assert!(err.starts_with("error: ") && err.lines().count() == 1, "{err}");
        assert!(err.contains(&path.display().to_string()) && err.contains(key), "{err}");
        assert!(!out_dir.exists(), "nothing is created for a refused scenario");
    }
    // Accepted extremes: a strong disturbance diverges (exit 1), a tiny step completes.
    for (i, (text, code)) in [
        (format!("{GOOD}[disturbance]\nforce = [1e5, 0.0, 0.0]\n").replace("duration = 0.2", "duration = 2.0"), 1),
        (GOOD.replace("duration = 0.2", "duration = 0.2\nstep = 1e-5"), 0),
    ]
    .into_iter()
    .enumerate()
    {
        let path = dir.join(format!("edge{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let out_dir = dir.join(format!("edge-out{i}"));
        let o = bin().arg("simulate").arg(&path).arg("--out").arg(&out_dir).output().unwrap();
        assert_eq!(o.status.code(), Some(code), "{}", String::from_utf8_lossy(&o.stderr));
        let summary = std::fs::read_to_string(out_dir.join("summary.json")).unwrap();
        assert!(!summary.contains("NaN") && !summary.contains("inf"), "{summary}");
        let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
        assert!(v["pos_rmse_m"].as_f64().is_some_and(f64::is_finite), "{summary}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

struct Collect {
    timeseries: Vec<f64>,
    flight_log: Vec<f64>,
}

impl record::RecordSink for Collect {
    fn timeseries_row(&mut self, row: &[f64]) -> std::io::Result<()> {
        self.timeseries.extend_from_slice(row);
        Ok(())
    }
    fn flight_log_row(&mut self, row: &[f64]) -> std::io::Result<()> {
        self.flight_log.extend_from_slice(row);
        Ok(())
    }
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Streaming hands the sink exactly the rows kept in memory, the summary is the same,
/// the plot copy is every k-th row (at most `MAX_PLOT_ROWS`, ending with the last) and
/// `α̂` is the mean over the last window of the full time series (a literal reference).
#[test]
fn streaming_equals_memory_with_a_bounded_copy() {
    use rotor_ftc::ftc::FaultTolerantLoop;
    let mut s = Scenario::load("paper-case1").unwrap();
    s.duration = 12.0;
    s.output_rate = 1000.0;
    let options =
        RecordOptions { duration: s.duration, output_rate: s.output_rate, flight_log: true, alpha_window: 5.0 };
    let labels = RunLabels { scenario: &s.name, ftc: true, seed: s.seed };
    let mut a = s.build(FaultTolerantLoop::for_scenario(&s).unwrap()).unwrap();
    let memory = record::run(&mut a, &options, &labels, &mut |_| {}).unwrap();
    let mut b = s.build(FaultTolerantLoop::for_scenario(&s).unwrap()).unwrap();
    let mut sink = Collect { timeseries: Vec::new(), flight_log: Vec::new() };
    let streamed = record::stream(&mut b, &options, &labels, &mut sink, &mut |_| {}).unwrap();
    assert_eq!(bits(&sink.timeseries), bits(&memory.timeseries));
    assert_eq!(bits(&sink.flight_log), bits(&memory.flight_log));
    let (mut x, mut y) = (memory.summary.clone(), streamed.summary.clone());
    x.wall_time_s = 0.0;
    y.wall_time_s = 0.0;
    assert_eq!(x, y);

    let w = memory.timeseries_columns.len();
    let rows: Vec<&[f64]> = memory.timeseries.chunks_exact(w).collect();
    assert_eq!(rows.len(), 12_001);
    let kept: Vec<&[f64]> = streamed.timeseries.chunks_exact(w).collect();
    assert!(kept.len() <= record::MAX_PLOT_ROWS && kept.len() > record::MAX_PLOT_ROWS / 2, "{}", kept.len());
    let k = 2; // 12 002 rows planned: every 2nd is kept (at most 9 999), then the last.
    for (j, r) in kept.iter().take(kept.len() - 1).enumerate() {
        assert_eq!(bits(r), bits(rows[j * k]), "row {j}");
    }
    assert_eq!(bits(kept[kept.len() - 1]), bits(rows[rows.len() - 1]));

    let first = memory.timeseries_columns.iter().position(|c| c == "alpha_hat_1").unwrap();
    let t_last = rows[rows.len() - 1][0];
    let alpha = memory.summary.alpha_hat.clone().unwrap();
    for (i, got) in alpha.iter().enumerate() {
        let vals: Vec<f64> =
            rows.iter().filter(|r| r[0] >= t_last - 5.0 && r[first + i].is_finite()).map(|r| r[first + i]).collect();
        assert!(vals.len() > 4000, "{}", vals.len());
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        assert!((got - mean).abs() <= 1e-12 * mean.abs().max(1.0), "rotor {i}: {got} vs {mean}");
    }
    // The summary's rotor is 0-based in the library (the JSON adds one).
    let json = serde_json::to_value(&memory.summary).unwrap();
    assert_eq!(json["isolated_rotor"].as_u64().map(|r| r as usize), memory.summary.isolated_rotor.map(|r| r + 1));
}
