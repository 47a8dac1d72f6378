//! Robustness: damaged logs and extreme `isolate` and `identify` arguments,
//! through the library and the CLI. Never a panic; exit 2 with a message that names the
//! option, or the file, line and column; never exit 0 with a NaN or an infinity in the
//! answer.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use proptest::prelude::*;
use rotor_ftc::identification::log::{LogError, LogReader, Row};

const LOG: &str = "tests/data/hexarotor_rotor2_half.csv";

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-robust-inputs-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (0.0f64..1e6).prop_map(|v| format!("{v}")),
        (-1e3f64..1e3).prop_map(|v| format!("{v}")),
        Just("0".to_string()),
        Just("-0.3".to_string()),
        Just("5e-324".to_string()),
        Just("1e-320".to_string()),
        Just("1e-200".to_string()),
        Just("1e200".to_string()),
        Just("1e308".to_string()),
        Just("1e400".to_string()),
        Just("inf".to_string()),
        Just("NaN".to_string()),
        Just("abc".to_string()),
    ]
}

fn isolate(commanded: &[String], wrench: &[String]) -> Output {
    bin()
        .args(["isolate", "paper-hexarotor", "--json", "--commanded"])
        .arg(commanded.join(","))
        .arg("--wrench")
        .arg(wrench.join(","))
        .output()
        .unwrap()
}

fn all_finite(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Number(n) => n.as_f64().is_some_and(f64::is_finite),
        serde_json::Value::Array(a) => a.iter().all(all_finite),
        serde_json::Value::Object(o) => o.values().all(all_finite),
        serde_json::Value::Null => true,
        _ => true,
    }
}

/// The adversarial cases: overflow and underflow, and a negative commanded effect.
#[test]
fn isolate_refuses_overflow_underflow_and_negative_effects() {
    let six = |v: &str| vec![v.to_string(); 6];
    let four = |t: &str| vec!["0".to_string(), "0".into(), "0".into(), t.to_string()];
    for (commanded, wrench, needle) in [
        (six("1e200"), four("1e200"), "--commanded: entry 1 is 1e200"),
        (six("1e-320"), four("0"), "underflow"),
        (six("150000"), four("1e308"), "--wrench: entry 4"),
        (
            {
                let mut c = six("150000");
                c[0] = "-0.3".into();
                c
            },
            four("58"),
            "expected an effect >= 0",
        ),
    ] {
        let o = isolate(&commanded, &wrench);
        assert_eq!(o.status.code(), Some(2), "{commanded:?} {wrench:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(needle), "{}", stderr(&o));
    }
    // Inside the range the answer is scale-free: the same verdict at 1e-90 and 1e90.
    let a = isolate(&six("1e-90"), &four("3e-95"));
    let b = isolate(&six("1e90"), &four("3e85"));
    assert_eq!((a.status.code(), b.status.code()), (Some(0), Some(0)), "{} {}", stderr(&a), stderr(&b));
    let (ja, jb): (serde_json::Value, serde_json::Value) =
        (serde_json::from_slice(&a.stdout).unwrap(), serde_json::from_slice(&b.stdout).unwrap());
    assert_eq!(ja["outcome"], jb["outcome"]);
    assert!(all_finite(&ja) && all_finite(&jb));
}

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(48))]

    /// Any arguments: exit 0 with a finite answer, or exit 2 naming the option.
    #[test]
    fn isolate_with_any_numbers(commanded in prop::collection::vec(number(), 6), wrench in prop::collection::vec(number(), 4)) {
        let o = isolate(&commanded, &wrench);
        match o.status.code() {
            Some(0) => {
                let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
                prop_assert!(all_finite(&v), "{v}");
                prop_assert!(v["candidates"].as_array().is_none_or(|c| c.len() < 2 || c[0] != c[1]), "{v}");
            }
            Some(2) => {
                let e = stderr(&o);
                prop_assert!(e.contains("--commanded") || e.contains("--wrench") || e.contains("isolator's"), "{e}");
            }
            other => prop_assert!(false, "exit {other:?}: {}", stderr(&o)),
        }
    }

    /// Damaged logs through the library reader: one cell replaced by anything. Never a
    /// panic; every error names the file and the line (or the column of the header).
    #[test]
    fn damaged_logs_are_read_or_refused_by_place(line in 1usize..40, column in 0usize..22, cell in number()) {
        let text: String = std::fs::read_to_string(LOG).unwrap().lines().take(40).collect::<Vec<_>>().join("\n") + "\n";
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        let mut cells: Vec<String> = lines[line].split(',').map(String::from).collect();
        let c = column % cells.len();
        cells[c] = cell;
        lines[line] = cells.join(",");
        let damaged = lines.join("\n") + "\n";
        let mut reader = LogReader::new("log.csv", damaged.as_bytes(), 6).unwrap();
        loop {
            match reader.next_row() {
                Ok(None) => break,
                Ok(Some(Row::Sample { omega, velocity, .. })) => {
                    prop_assert!(omega.iter().chain(velocity.iter()).all(|x| x.is_finite() && x.abs() <= 1e6));
                    prop_assert!(reader.commanded_effect().iter().all(|w| w.is_finite() && *w >= 0.0));
                }
                Ok(Some(Row::Missing { .. })) => {}
                Err(e) => {
                    let m = e.to_string();
                    prop_assert!(m.starts_with("log.csv: line "), "{m}");
                    prop_assert!(matches!(e, LogError::BadValue { .. } | LogError::TimeNotIncreasing { .. }), "{m}");
                    break;
                }
            }
        }
    }
}

/// `identify` with its EST written into a scratch folder (never beside a committed log).
fn identify(log: &Path, extra: &[&str]) -> Output {
    let name = log.file_name().unwrap().to_string_lossy().into_owned();
    let out = std::env::temp_dir().join(format!("rotor-ftc-robust-inputs-{}-{name}.est.csv", std::process::id()));
    bin().args(["identify", "paper-hexarotor"]).arg(log).arg("--out").arg(out).args(extra).output().unwrap()
}

/// The true cause of each of the misleading errors found, and a warning for a
/// setting that defeats the decision rule.
#[test]
fn identify_names_the_true_cause() {
    let dir = scratch("identify");
    let text = std::fs::read_to_string(LOG).unwrap();
    let edit = |name: &str, f: &dyn Fn(usize, &mut Vec<String>)| {
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        for (i, l) in lines.iter_mut().enumerate().skip(1) {
            let mut cells: Vec<String> = l.split(',').map(String::from).collect();
            f(i, &mut cells);
            *l = cells.join(",");
        }
        let p = dir.join(name);
        std::fs::write(&p, lines.join("\n") + "\n").unwrap();
        p
    };
    // A 1000 s gap in `t` at line 302.
    let gap = edit("gap.csv", &|i, c| {
        if i > 300 {
            c[0] = format!("{}", c[0].parse::<f64>().unwrap() + 1000.0);
        }
    });
    let o = identify(&gap, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("line 302, column `t`: a time step of"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("gamma"), "{}", stderr(&o));
    // An option out of range.
    let o = identify(Path::new(LOG), &["--q0", "1e308"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--q0: is 1e308"), "{}", stderr(&o));
    // A huge commanded speed: file, line and column.
    let huge = edit("huge.csv", &|i, c| {
        if i == 7 {
            let last = c.len() - 1;
            c[last] = "1e200".into();
        }
    });
    let o = identify(&huge, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("{}: line 8, column `cmd6`", huge.display())), "{}", stderr(&o));
    // A number that overflows f64.
    let over = edit("over.csv", &|i, c| {
        if i == 9 {
            c[1] = "1e400".into();
        }
    });
    let o = identify(&over, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("line 10, column `wx`: expected a number within the range of f64"), "{}", stderr(&o));
    // --hold-time 0: accepted, with a warning naming the option.
    let o = identify(Path::new(LOG), &["--detector", "paper", "--hold-time", "0"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: --hold-time 0"), "{}", stderr(&o));
    // With the glr decision the paper's rule options do nothing: said so.
    let o = identify(Path::new(LOG), &["--detector", "glr", "--hold-time", "0"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: --hold-time applies to --detector paper only"), "{}", stderr(&o));
    // By default the only warning is the true one: the log's three NaN rows leave steps of
    // 20 ms between used rows, which the glr decision is not made across.
    let o = identify(Path::new(LOG), &[]);
    let warnings: Vec<String> = stderr(&o).lines().filter(|l| l.contains("warning")).map(str::to_string).collect();
    assert_eq!(warnings.len(), 1, "{}", stderr(&o));
    assert!(warnings[0].starts_with("warning: glr: 3 of 597 steps are longer than 15 ms"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
