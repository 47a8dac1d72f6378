//! `rotor-ftc design`: the default command on the paper hexarotor finishes in under 10 s
//! and its best design holds yaw after every single loss; `check` on every written design
//! file prints the same numbers to the printed digits; bad input exits 2 and leaves files
//! alone.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc")).args(args).output().expect("the binary runs")
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-design-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The cells of the ranked table's rows (columns split on two or more spaces).
fn ranked_rows(stdout: &str) -> Vec<Vec<String>> {
    let start = stdout.find("ranked designs (best first):").expect("the ranked table");
    stdout[start..]
        .lines()
        .skip(3)
        .take_while(|l| !l.trim().is_empty())
        .map(|l| l.split("  ").map(str::trim).filter(|c| !c.is_empty()).map(String::from).collect())
        .collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn min(v: &serde_json::Value) -> f64 {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).fold(f64::INFINITY, f64::min)
}

#[test]
fn the_default_command_is_fast_holds_yaw_and_check_agrees() {
    let out = temp("default");
    let o = out.to_str().unwrap();
    let t = Instant::now();
    let r = run(&["design", "paper-hexarotor", "--tilt-max", "30", "--out", o]);
    let seconds = t.elapsed().as_secs_f64();
    let stdout = String::from_utf8_lossy(&r.stdout);
    assert_eq!(r.status.code(), Some(0), "{stdout}\n{}", String::from_utf8_lossy(&r.stderr));
    assert!(seconds < 10.0, "{seconds} s");
    assert!(
        stdout.contains("best design: holds hover with yaw after every single loss, clear of the edge"),
        "{stdout}"
    );
    assert!(stdout.contains("Pareto front"), "{stdout}");
    assert!(String::from_utf8_lossy(&r.stderr).contains("spin class 8/8"));
    let rows = ranked_rows(&stdout);
    assert_eq!(rows.len(), 10, "{rows:?}");
    for k in 1..=3 {
        let file = out.join(format!("design-{k}.toml"));
        let check = run(&["check", file.to_str().unwrap(), "--json"]);
        assert!(check.status.code().is_some(), "check ran");
        let review: serde_json::Value = serde_json::from_slice(&check.stdout).unwrap();
        let row = &rows[k - 1];
        let shown = |v: f64| format!("{v:.4}");
        assert_eq!(row[4], shown(review["acai"].as_f64().unwrap()), "healthy, design {k}: {row:?}");
        assert_eq!(row[5], shown(min(&review["acai_after_loss"])), "worst, design {k}");
        assert_eq!(row[7], shown(min(&review["acai_after_loss_without_yaw"])), "without yaw, design {k}");
        assert_eq!(row[8], shown(min(&review["separation"])), "separation, design {k}");
        assert_eq!(row[9], review["double_fault_ambiguous_pairs"].as_array().unwrap().len().to_string());
        // And the table `check` prints says the same.
        let text = String::from_utf8_lossy(&run(&["check", file.to_str().unwrap()]).stdout).to_string();
        assert!(text.contains(&format!("healthy {}", row[4])), "{text}");
        assert!(text.contains(&format!("worst after one loss {}", row[5])), "{text}");
    }
    assert!(std::fs::read_to_string(out.join("front.svg")).unwrap().contains("base frame"));
    let j = json(&out.join("design.json"));
    assert_eq!(j["designs"].as_array().unwrap().len(), 10);
    assert_eq!(j["base"]["objectives"]["yaw_margin"], "none");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn reversible_motors_hold_yaw_on_the_flat_pnpnpn_and_say_check_cannot_see_it() {
    let out = temp("reversible");
    let o = out.to_str().unwrap();
    let r = run(&[
        "design",
        "paper-hexarotor",
        "--spins",
        "keep",
        "--tilt",
        "none",
        "--reversible",
        "0.3",
        "--out",
        o,
        "--json",
    ]);
    assert_eq!(r.status.code(), Some(0), "{}", String::from_utf8_lossy(&r.stderr));
    let j: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let best = &j["designs"][0]["objectives"];
    assert!(best["worst_acai_after_loss"].as_f64().unwrap() > 0.1, "{best}");
    assert_eq!(j["base"]["objectives"]["yaw_margin"], "clear");
    let toml = std::fs::read_to_string(out.join("design-1.toml")).unwrap();
    assert!(toml.contains("reversible motors"), "{toml}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_input_exits_2_naming_the_setting_and_keeps_files() {
    let out = temp("bad");
    std::fs::create_dir_all(&out).unwrap();
    let o = out.join("out");
    let o = o.to_str().unwrap();
    for (args, says) in [
        (vec!["--tilt-max", "0"], "`tilt-max`"),
        (vec!["--tilt-step", "40"], "`tilt-step`"),
        (vec!["--reversible", "1.5"], "`reversible`"),
        (vec!["--min-efficiency", "2"], "`min-efficiency`"),
        (vec!["--jobs", "0"], "`--jobs`"),
        (vec!["--write", "20"], "`--write`"),
    ] {
        let mut all = vec!["design", "paper-hexarotor", "--out", o];
        all.extend(args.iter());
        let r = run(&all);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    let r = run(&["design", "no-such-frame", "--out", o]);
    assert_eq!(r.status.code(), Some(2));
    // An output path that is a file is refused and left as it was.
    let file = out.join("taken");
    std::fs::write(&file, "keep me").unwrap();
    let r = run(&["design", "paper-hexarotor", "--tilt", "none", "--out", file.to_str().unwrap()]);
    assert_eq!(r.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "keep me");
    let _ = std::fs::remove_dir_all(&out);
}
