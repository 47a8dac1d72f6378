//! One rotor numbering (stated at the crate root): 0-based in every
//! library type and function, 1-based in what people read (CLI text, JSON, CSV column
//! names, the `[[fault]] rotor` of scenario files), converted once at that boundary.
//!
//! Each check uses a rotor whose 0-based and 1-based numbers differ from each other
//! and from any other rotor's (e.g. index 2 = "rotor 3"), so an off-by-one in either
//! direction fails.
//!
//! Walked here — library, 0-based: `isolation::Outcome` (`Isolated`, `NotIdentifiable`,
//! `Ambiguous`), `Isolation::{best, runner_up, isolated()}`, `Isolator::{leverage,
//! separation, nearest}`, `FaultModel::{apply, factors}`, `FaultMonitor`'s
//! `Declaration.rotor`, `Fault.rotor` of a loaded scenario, `AssumptionReport`'s pairs.
//! Writers, 1-based: `check --json` and its table, `isolate --json` and its text,
//! `summary.json`, the columns of `timeseries.csv` and `flight_log.csv`.
//!
//! Also walked: the library's errors (`AllocationError::{NotFinite, OutOfRange}`,
//! `AcaiError`: 0-based fields, 1-based messages), `FaultModel::living_report()` (the
//! airframe's numbers, not the living rotors' count), and the serialisation of
//! `AssumptionReport` (1-based, the same as `check --json` under the same keys).
//! `Summary.isolated_rotor` is 0-based in the library and serialised 1-based the same
//! way (`summary.json`, checked here).

use std::path::PathBuf;
use std::process::Command;

use rotor_ftc::airframe::presets;
use rotor_ftc::allocation::assumptions;
use rotor_ftc::allocation::AllocationMatrix;
use rotor_ftc::isolation::monitor::{FaultMonitor, MonitorConfig};
use rotor_ftc::isolation::reconstruction::FaultModel;
use rotor_ftc::isolation::{Isolator, Outcome};
use rotor_ftc::simulation::output::record::{flight_log_columns, timeseries_columns};
use rotor_ftc::simulation::scenario::Scenario;

const W: [f64; 6] = [1.5e5; 6];

fn faulty_wrench(a: &AllocationMatrix, rotor: usize, alpha: f64) -> [f64; 4] {
    let mut actual = W;
    actual[rotor] *= alpha;
    a.wrench(&actual)
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(out.status.code().is_some_and(|c| c <= 1), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

// ---------------------------------------------------------------------------------
// The library: 0-based.
// ---------------------------------------------------------------------------------

#[test]
fn isolator_results_are_zero_based() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let iso = Isolator::new(&a).unwrap();
    let mut out = iso.new_result();
    for rotor in 0..6 {
        iso.isolate(&W, &faulty_wrench(&a, rotor, 0.4), &mut out).unwrap();
        assert_eq!(out.outcome, Outcome::Isolated { rotor, alpha: out.alphas[rotor] }, "fault at index {rotor}");
        assert_eq!(out.best, rotor);
        assert_eq!(out.isolated().map(|(r, _)| r), Some(rotor));
        assert_ne!(out.runner_up, rotor);
    }
    // `NotIdentifiable { rotor: 3 }` for index 3 commanded near zero: checked by
    // tests/isolation_properties.rs (rotor_commanded_near_zero_is_not_identifiable).
    // The accessors take 0-based indices: the last rotor is n − 1, n is out of range.
    assert!(iso.leverage(5) > 0.0 && iso.separation(5) > 0.0);
    assert!(iso.nearest(5) < 6);
}

#[test]
fn ambiguity_names_the_zero_based_pair() {
    // Columns 2 and 4 (0-based) parallel: a fault on 2 is ambiguous between [2, 4].
    let base = presets::paper_hexarotor().allocation_matrix();
    let cols: Vec<[f64; 4]> =
        (0..6).map(|c| if c == 4 { base.column(2).map(|x| 2.0 * x) } else { base.column(c) }).collect();
    let a = AllocationMatrix::from_columns(cols);
    let iso = Isolator::new(&a).unwrap();
    let mut out = iso.new_result();
    iso.isolate(&W, &faulty_wrench(&a, 2, 0.5), &mut out).unwrap();
    assert!(matches!(out.outcome, Outcome::Ambiguous { rotors: [2, 4], .. }), "{:?}", out.outcome);
}

#[test]
fn fault_model_and_monitor_are_zero_based() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let mut model = FaultModel::new(&a).unwrap();
    model.apply(2, 0.5).unwrap();
    assert_eq!(model.factors(), &[1.0, 1.0, 0.5, 1.0, 1.0, 1.0]);
    assert!(model.apply(6, 0.5).is_err(), "index 6 does not exist on six rotors");

    let mut monitor = FaultMonitor::new(&a, MonitorConfig::default()).unwrap();
    let chi = faulty_wrench(&a, 2, 0.4);
    let mut declared = None;
    for k in 0..5000 {
        if let Some(d) = monitor.update(k as f64 * 1e-3, &chi, &W).unwrap() {
            declared = Some(d);
            break;
        }
    }
    let d = declared.expect("an exact, persistent fault is declared within 5 s");
    assert_eq!(d.rotor, 2);
    assert_eq!(monitor.declarations()[0].rotor, 2);
}

#[test]
fn scenario_fault_rotor_is_one_based_in_the_file_zero_based_in_the_library() {
    let text = include_str!("../scenarios/paper-case2.toml").replace("rotor = 1\n", "rotor = 3\n");
    let s = Scenario::from_toml_str(&text, "numbering test", "numbering", std::path::Path::new("")).unwrap();
    assert_eq!(s.faults.len(), 1);
    assert_eq!(s.faults[0].rotor, 2, "`rotor = 3` in the file is index 2");
    let zero = include_str!("../scenarios/paper-case2.toml").replace("rotor = 1\n", "rotor = 0\n");
    let e = Scenario::from_toml_str(&zero, "numbering test", "numbering", std::path::Path::new("")).unwrap_err();
    assert!(e.to_string().contains("from 1 to 8"), "{e}");
}

/// The checker's pairs name columns of the library's matrix: 0-based. The printed
/// eq. (36) has columns 6 and 8 (1-based, as printed) equal: indices [5, 7].
#[test]
fn checker_pairs_are_zero_based() {
    let r = assumptions::check(&presets::paper_octorotor_as_printed().allocation_matrix()).unwrap();
    assert_eq!(r.parallel_pairs, vec![[5, 7]]);
    assert_eq!(r.margins.pairwise_worst, Some([5, 7]));
    assert_eq!(r.rank_deficient_row_deletions, vec![[5, 7]]);
}

#[test]
fn library_errors_hold_zero_based_rotors_and_say_one_based_ones() {
    use rotor_ftc::allocation::acai::{self, AcaiError};
    use rotor_ftc::allocation::AllocationError;
    let mut cols = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    cols[2][1] = f64::NAN;
    let e = AllocationMatrix::try_from_columns(cols).unwrap_err();
    assert!(matches!(e, AllocationError::NotFinite { row: 1, col: 2, .. }), "{e:?}");
    assert!(e.to_string().contains("row 2, rotor 3"), "{e}");
    let a = AllocationMatrix::from_columns([[1.0; 4], [2.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0]]);
    let e = a.try_column(3).unwrap_err();
    assert!(matches!(e, AllocationError::OutOfRange { index: 3, .. }) && e.to_string().contains("rotor 4"), "{e}");
    let e = acai::with_loss(&[[0.0, 1.0]; 3], 3, 0.5).unwrap_err();
    assert_eq!(e, AcaiError::RotorOutOfRange { rotor: 3, rotors: 3 });
    assert!(e.to_string().contains("rotor 4"), "{e}");
}

#[test]
fn the_living_report_numbers_rotors_as_the_airframe_does() {
    // X8 as printed (columns 5 and 7, 0-based, equal) with rotor 2 dead: the pair is
    // still [5, 7], not [4, 6] among the seven living rotors.
    let a = presets::paper_octorotor_as_printed().allocation_matrix();
    let mut factors = vec![1.0; 8];
    factors[2] = 0.0;
    let model = FaultModel::with_factors(&a, &factors).unwrap();
    assert_eq!(model.living_report().parallel_pairs, vec![[5, 7]]);
    assert_eq!(model.living_report().margins.pairwise_worst, Some([5, 7]));
}

#[test]
fn serialised_checker_reports_are_one_based_like_check_json() {
    let r = assumptions::check(&presets::paper_octorotor_as_printed().allocation_matrix()).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    let cli = json(&bin().args(["check", "paper-octorotor", "--json"]).output().unwrap());
    for key in ["parallel_pairs", "rank_deficient_row_deletions", "zero_columns"] {
        assert_eq!(v[key], cli[key], "{key}");
    }
    assert_eq!(v["parallel_pairs"], serde_json::json!([[6, 8]]));
    assert_eq!(v["margins"]["pairwise_worst"], serde_json::json!([6, 8]));
    assert_eq!(v["margins"]["pairwise_worst"], cli["margins"]["pairwise_worst"]);
}

// ---------------------------------------------------------------------------------
// What people read: 1-based.
// ---------------------------------------------------------------------------------

#[test]
fn csv_columns_are_one_based() {
    let ts = timeseries_columns(6);
    for prefix in ["cmd_speed", "speed", "alpha", "alpha_hat"] {
        assert!(ts.contains(&format!("{prefix}_1")) && ts.contains(&format!("{prefix}_6")), "{prefix}");
        assert!(!ts.contains(&format!("{prefix}_0")) && !ts.contains(&format!("{prefix}_7")), "{prefix}");
    }
    let fl = flight_log_columns(6);
    assert!(fl.contains(&"cmd1".to_string()) && fl.contains(&"cmd6".to_string()));
    assert!(!fl.contains(&"cmd0".to_string()) && !fl.contains(&"cmd7".to_string()));
}

#[test]
fn check_json_and_table_are_one_based() {
    let out = bin().args(["check", "paper-octorotor", "--json"]).output().unwrap();
    let v = json(&out);
    assert_eq!(v["parallel_pairs"], serde_json::json!([[6, 8]]));
    assert_eq!(v["margins"]["pairwise_worst"], serde_json::json!([6, 8]));
    let text = bin().args(["check", "paper-octorotor"]).output().unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains('6') && text.contains('8'), "{text}");
    assert!(!text.contains("5 and 7") && !text.contains("(5, 7)"), "{text}");
}

#[test]
fn isolate_json_and_text_are_one_based() {
    let a = presets::paper_hexarotor().allocation_matrix();
    let chi = faulty_wrench(&a, 2, 0.4);
    let commanded = W.map(|w| w.to_string()).join(",");
    let wrench = chi.map(|x| x.to_string()).join(",");
    let args = ["isolate", "paper-hexarotor", "--commanded", commanded.as_str(), "--wrench", wrench.as_str()];
    let v = json(&bin().args(args).arg("--json").output().unwrap());
    assert_eq!(v["outcome"], "isolated");
    assert_eq!(v["rotor"], 3, "index 2 is rotor 3");
    assert_eq!(v["best"], 3);
    assert_eq!(v["candidates"], serde_json::json!([3]));
    let text = bin().args(args).output().unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("rotor 3"), "{text}");
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-numbering-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A shortened case 2 with the fault on `rotor = 3` of the file (index 2): the summary
/// names rotor 3, the time series has columns `speed_1..speed_8`.
#[test]
fn simulate_summary_is_one_based() {
    let dir = temp_dir("simulate");
    let text = include_str!("../scenarios/paper-case2.toml")
        .replace("rotor = 1\n", "rotor = 3\n")
        .replace("duration = 40.0", "duration = 10.0")
        .replace("start_time = 7.0", "start_time = 2.0")
        .replace("time = 14.0", "time = 5.0")
        .replace("airframe = \"x8-octorotor\"", "airframe = \"x8-octorotor\"\nname = \"numbering\"");
    let text = text.replacen("name = \"paper-case2\"\n", "", 1);
    let scenario = dir.join("numbering.toml");
    std::fs::write(&scenario, text).unwrap();
    let out_dir = dir.join("out");
    let out =
        bin().args(["simulate", scenario.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["isolated_rotor"], 3, "{summary}");
    let header = std::fs::read_to_string(out_dir.join("timeseries.csv")).unwrap();
    let header = header.lines().next().unwrap();
    assert!(header.contains("speed_1,") && header.contains("speed_8,") && !header.contains("speed_0,"));
    let _ = std::fs::remove_dir_all(&dir);
}
