//! Robustness: inputs that used to be accepted and answered wrongly without a word, through
//! the real binary. Each is now refused with exit 2 and a message naming the key, option,
//! column or line, or made to act as a user of it expects:
//! a wind without the aerodynamics (which alone make it act), campaign `--set` keys of the
//! faults the grid replaces, onsets before the loop starts, gusts shorter than a few steps,
//! an EST row without a time, `--detector paper` with the glr decision's options, a
//! parallel pair in EST.csv, a transposed attitude in a log, `cmd1` beside `cmd01`, and
//! `campaign-report` pooling different scenarios under one name or reading absurd rows.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rotor_ftc::simulation::scenario::Scenario;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-robust-silent-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

/// Exit 2, one error, no panic, stderr holding every one of `needles`.
fn refused(o: &Output, needles: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    for n in needles {
        assert!(e.contains(n), "expected {n:?} in\n{e}");
    }
}

fn set(pairs: &[(&str, &str)]) -> Vec<(String, String)> {
    pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect()
}

/// In the paper's world (no `[aero]`) the wind used to be accepted, reported in
/// timeseries.csv and act on nothing. Now a wind key set there is refused by name, and a
/// world whose preset has a wind but whose aerodynamics are turned off flies (and reports)
/// calm air.
#[test]
fn a_wind_that_cannot_act_is_refused_or_dropped() {
    let dir = scratch("wind");
    for key in ["wind.mean", "wind.turbulence", "wind.gust_amplitude"] {
        let out = dir.join(key);
        let o = run(&[
            "simulate",
            "paper-case1",
            "--set",
            &format!("{key}=3"),
            "--set",
            "duration=0.5",
            "--out",
            out.to_str().unwrap(),
        ]);
        refused(&o, &[&format!("`{key}`"), "only through `[aero]`", "aero.enabled = true"]);
        assert!(!out.join("timeseries.csv").exists());
    }
    // With the aerodynamics on, the same wind is accepted (and acts: `tests/world_presets.rs`).
    let s =
        Scenario::load_with_overrides("paper-case1", &set(&[("aero.enabled", "true"), ("wind.mean", "3")])).unwrap();
    assert_eq!(s.wind.mean, 3.0);
    // The realistic world with its aerodynamics off: the preset's 3 m/s could not act, so
    // the air is calm, and timeseries.csv says so.
    let s = Scenario::load_with_overrides("paper-case1", &set(&[("world", "realistic"), ("aero.enabled", "false")]))
        .unwrap();
    assert!(s.aero.is_none() && s.wind.is_calm(), "{:?}", s.wind);
    let out = dir.join("realistic-no-aero");
    let o = run(&[
        "simulate",
        "paper-case1",
        "--set",
        "world=realistic",
        "--set",
        "aero.enabled=false",
        "--set",
        "duration=0.5",
        "--no-ftc",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let columns: Vec<usize> = ["wind_x", "wind_y", "wind_z"]
        .iter()
        .map(|c| header.iter().position(|h| h == c).unwrap_or_else(|| panic!("no {c} in {header:?}")))
        .collect();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        for &c in &columns {
            assert_eq!(f[c].parse::<f64>().unwrap(), 0.0, "{line}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A gust shorter than ten steps aliased: 1e-300 s gave no gust at all, 0.0005 s one-step
/// spikes of the full amplitude. Refused now, naming the key and the step.
#[test]
fn a_gust_shorter_than_ten_steps_is_refused() {
    let dir = scratch("gust");
    let file = dir.join("gusty.toml");
    let text = |duration: &str| {
        format!(
            "airframe = \"paper-hexarotor\"\nduration = 1.0\nworld = \"realistic\"\n[trajectory]\nkind = \"hover\"\n\
             position = [0.0, 0.0, -2.0]\n[wind]\ngust_amplitude = 5.0\ngust_interval = 0.5\ngust_duration = {duration}\n"
        )
    };
    for d in ["1e-300", "0.0005", "0.0099"] {
        std::fs::write(&file, text(d)).unwrap();
        let o = run(&["simulate", file.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
        refused(&o, &["`wind.gust_duration`", "at least 10 steps (0.01 s at step = 0.001 s)"]);
    }
    std::fs::write(&file, text("0.01")).unwrap();
    assert!(Scenario::load(file.to_str().unwrap()).is_ok(), "ten steps are enough");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A loss before `[ftc] start_time` is never declared (the decision needs the healthy
/// vehicle first). `simulate` refuses such a fault and `campaign` such an onset; without
/// the loop (`--no-ftc`) the onset is flown.
#[test]
fn a_loss_before_the_loop_starts_is_refused() {
    let dir = scratch("before-start");
    let o = run(&["simulate", "paper-case1", "--set", "fault[1].time=4.9", "--out", dir.join("sim").to_str().unwrap()]);
    refused(
        &o,
        &[
            "built-in paper-case1 with the overrides: fault-tolerant loop: `fault[1].time` is 4.9 s",
            "`ftc.start_time` = 5 s",
        ],
    );
    assert!(!dir.join("sim").join("timeseries.csv").exists());
    let o = run(&[
        "simulate",
        "paper-case1",
        "--set",
        "fault[1].time=4.9",
        "--set",
        "duration=5.5",
        "--no-ftc",
        "--out",
        dir.join("sim-no-ftc").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let file = dir.join("quick.toml");
    std::fs::write(&file, QUICK).unwrap();
    // `campaign quick.toml` of rotor 1 at `alphas` from `onsets`, seed 1, into `out`.
    let fly = |onsets: &str, alphas: &str, extra: &[&str], out: &str| {
        let out = dir.join(out);
        let mut args = vec!["campaign", file.to_str().unwrap(), "--onset", onsets, "--rotors", "1", "--alpha", alphas];
        args.extend_from_slice(&["--seeds", "1:1", "--out", out.to_str().unwrap()]);
        args.extend_from_slice(extra);
        (run(&args), out)
    };
    let (o, out) = fly("0.1,1", "0.5", &[], "campaign");
    refused(&o, &["`--onset`", "0.1 s is before `ftc.start_time` = 0.2 s"]);
    assert!(!out.join("runs.csv").exists());
    // A rotor 5 % weak from take-off is no loss of interest: flown with the loop (it must
    // fly with it), as the realistic world's tolerance experiments do.
    let (o, _) = fly("0.001", "0.95", &[], "weak");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // α = 0.9 is a loss of 0.1, the minimum of interest: refused.
    let (o, _) = fly("0.001", "0.95,0.9", &[], "weak-and-lossy");
    refused(&o, &["`--onset`", "0.001 s is before `ftc.start_time` = 0.2 s"]);
    // Without the loop any onset is flown.
    let (o, _) = fly("0.1", "0.5", &["--no-ftc"], "campaign");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--set fault[1].alpha`, `.rotor` and `.time` were written into the settings column and
/// ignored (the grid replaces every run's faults); `fault[1].time=2.0,2.5` labelled rows
/// 2.5 that flew with onset 2. Refused now, pointing at the grid's own arguments.
#[test]
fn campaign_refuses_the_parts_of_the_faults_it_replaces() {
    let dir = scratch("fault-keys");
    let out = dir.join("c");
    for key in ["fault[1].alpha=0.5", "fault[1].rotor=2", "fault[1].time=2.0,2.5", "fault.x=1"] {
        let o = run(&["campaign", "paper-case1", "--set", key, "--seeds", "1:1", "--out", out.to_str().unwrap()]);
        let name = key.split('=').next().unwrap();
        refused(&o, &[&format!("`{name}` is set by the campaign for every run"), "--rotors, --alpha and --onset"]);
        assert!(!out.join("runs.csv").exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A quick scenario: the paper hexarotor hovering 1.5 s, the loop on from 0.2 s.
const QUICK: &str =
    "name = \"quick\"\nairframe = \"paper-hexarotor\"\nduration = 1.5\n[trajectory]\nkind = \"hover\"\n\
                     position = [0.0, 0.0, -2.0]\n[ftc]\nenabled = true\nstart_time = 0.2\n[[fault]]\nrotor = 1\n\
                     alpha = 0.5\ntime = 1.0\n";

fn campaign(scenario: &Path, out: &Path) {
    let o = run(&[
        "campaign",
        scenario.to_str().unwrap(),
        "--rotors",
        "1,2",
        "--alpha",
        "0.5",
        "--seeds",
        "1:1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

/// campaign-report pooled two campaigns of the same name flown from different scenario
/// text into one group without a word, and read rows no run can write (a latency of −5 s,
/// α 7.5, a rotor outside the grid, an onset of 1e400, a NaN α̂). Each is refused now,
/// naming the folders or the line and column; the same folders unedited still report.
#[test]
fn campaign_report_refuses_pooling_different_scenarios_and_absurd_rows() {
    let dir = scratch("report");
    let (a, b) = (dir.join("a.toml"), dir.join("b.toml"));
    std::fs::write(&a, QUICK).unwrap();
    std::fs::write(&b, QUICK.replace("duration = 1.5", "duration = 1.5\n[noise]\nvelocity = 0.05")).unwrap();
    let (ca, cb) = (dir.join("ca"), dir.join("cb"));
    campaign(&a, &ca);
    campaign(&b, &cb);
    let report = |dirs: &[&Path], out: &str| {
        let mut c = bin();
        c.arg("campaign-report").args(dirs).arg("--out").arg(dir.join(out));
        c.output().unwrap()
    };
    let o = report(&[&ca], "ok");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // The same name, different scenario text.
    let o = report(&[&ca, &cb], "pooled");
    refused(&o, &["both hold runs of scenario `quick`", "ca", "cb", "input_files"]);
    // The same text from a copy elsewhere is the same scenario: pooled (a shard, say).
    let copy = dir.join("copy");
    std::fs::create_dir_all(&copy).unwrap();
    let a2 = copy.join("a.toml");
    std::fs::write(&a2, QUICK).unwrap();
    let ca2 = dir.join("ca2");
    campaign(&a2, &ca2);
    let o = report(&[&ca, &ca2], "same");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    // Absurd rows, each in a copy of campaign `a`: (column, value, message).
    let runs = std::fs::read_to_string(ca.join("runs.csv")).unwrap();
    let header: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let cases = [
        ("latency_s", "-5", "`latency_s`: expected a finite latency >= 0 s"),
        ("alpha", "7.5", "`alpha`: expected a fault factor in [0, 1]"),
        ("onset_s", "1e400", "`onset_s`: expected a finite onset >= 0 s"),
        ("alpha_hat", "NaN", "`alpha_hat`: expected a finite fault-factor estimate"),
        ("rotor", "7", "line 3: rotor 7, which is not in the campaign's grid"),
        ("rotor", "65", "`rotor`: expected a rotor number from 0 (fault-free) to 64"),
        ("isolated_rotor", "99", "`isolated_rotor`: expected a rotor number up to 64"),
        ("alpha", "0.25", "line 3: alpha 0.25, which is not in the campaign's grid"),
        ("onset_s", "0.7", "line 3: onset 0.7 s, which is not in the campaign's grid"),
        ("seed", "2", "line 3: seed 2, which is not in the campaign's grid"),
    ];
    for (k, (column, value, message)) in cases.iter().enumerate() {
        let bad = dir.join(format!("bad{k}"));
        std::fs::create_dir_all(&bad).unwrap();
        std::fs::copy(ca.join("campaign.json"), bad.join("campaign.json")).unwrap();
        // Line 3 is the first faulty run (line 2 the fault-free one).
        let edited: Vec<String> = runs
            .lines()
            .enumerate()
            .map(|(i, l)| {
                let mut f: Vec<String> = l.split(',').map(String::from).collect();
                if i == 2 {
                    f[col(column)] = value.to_string();
                }
                f.join(",")
            })
            .collect();
        std::fs::write(bad.join("runs.csv"), edited.join("\n") + "\n").unwrap();
        let o = report(&[&bad], &format!("out{k}"));
        refused(&o, &[message]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A simulated flight log of case 1 (40 s, the paper's noise and delays).
fn case1_log(dir: &Path) -> PathBuf {
    let out = dir.join("case1");
    let o = run(&["simulate", "paper-case1", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    out.join("flight_log.csv")
}

/// `text` with each row's `r_ij` and `r_ji` swapped.
fn transposed(text: &str) -> String {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |name: String| header.iter().position(|h| *h == name).unwrap();
    let mut out = header.join(",") + "\n";
    for line in lines {
        let f: Vec<&str> = line.split(',').collect();
        let mut g = f.clone();
        for i in 1..=3 {
            for j in 1..=3 {
                g[at(format!("r{i}{j}"))] = f[at(format!("r{j}{i}"))];
            }
        }
        out += &(g.join(",") + "\n");
    }
    out
}

/// A transposed attitude is a rotation too, so the orthonormality check passed it and the
/// identified thrust came out wrong. The attitudes must now follow the logged body rates:
/// case 1's log is accepted as written and refused transposed, at a line, naming the
/// columns; a log whose body rates have the wrong sign is refused the same way.
#[test]
fn a_transposed_attitude_in_a_log_is_refused() {
    let dir = scratch("transposed");
    let log = case1_log(&dir);
    let o =
        run(&["identify", "paper-hexarotor", log.to_str().unwrap(), "--out", dir.join("est.csv").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&log).unwrap();
    let bad = dir.join("transposed.csv");
    std::fs::write(&bad, transposed(&text)).unwrap();
    let o =
        run(&["identify", "paper-hexarotor", bad.to_str().unwrap(), "--out", dir.join("est2.csv").to_str().unwrap()]);
    refused(&o, &["transposed.csv: line ", "columns `r11..r33`", "column by column"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The committed log with `edit` applied to each data row's fields (0-based row).
fn edited_log(dir: &Path, name: &str, edit: &dyn Fn(usize, &mut Vec<String>)) -> PathBuf {
    let text = std::fs::read_to_string("tests/data/hexarotor_rotor2_half.csv").unwrap();
    let mut lines = text.lines();
    let mut out = lines.next().unwrap().to_string() + "\n";
    for (i, l) in lines.enumerate() {
        let mut f: Vec<String> = l.split(',').map(String::from).collect();
        edit(i, &mut f);
        out += &(f.join(",") + "\n");
    }
    let path = dir.join(name);
    std::fs::write(&path, out).unwrap();
    path
}

/// A row whose `t` is empty was written to EST.csv as `NaN,,,,,0,`: its time is empty now,
/// as its wrench is, and no EST field is ever `NaN`.
#[test]
fn an_est_row_without_a_time_has_an_empty_time() {
    let dir = scratch("empty-t");
    let log = edited_log(&dir, "log.csv", &|i, f| {
        if i == 3 {
            f[0].clear();
        }
    });
    let est = dir.join("est.csv");
    let o = run(&["identify", "paper-hexarotor", log.to_str().unwrap(), "--out", est.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = std::fs::read_to_string(&est).unwrap();
    assert_eq!(text.lines().nth(4), Some(",,,,,0,"), "{}", text.lines().take(6).collect::<Vec<_>>().join("\n"));
    assert!(!text.contains("NaN"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--detector paper` accepted and ignored the glr decision's options (even
/// `--gyro-noise 1e300`): refused now, naming the option; without them it runs.
#[test]
fn the_paper_detector_refuses_the_glr_options() {
    let dir = scratch("paper-options");
    let est = dir.join("est.csv");
    let log = "tests/data/hexarotor_rotor2_half.csv";
    for extra in [
        &["--gyro-delay", "0.05"][..],
        &["--min-loss", "0.2"],
        &["--gyro-noise", "1e300"],
        &["--learn-motor-lag"],
        &["--learn-gain"],
    ] {
        let mut args = vec!["identify", "paper-hexarotor", log, "--out", est.to_str().unwrap(), "--detector", "paper"];
        args.extend_from_slice(extra);
        let o = run(&args);
        refused(&o, &[&format!("{}: applies to --detector glr only", extra[0])]);
        assert!(!est.exists(), "nothing written");
    }
    let o = run(&["identify", "paper-hexarotor", log, "--out", est.to_str().unwrap(), "--detector", "paper"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// On the printed octorotor, whose columns 6 and 8 are equal, a loss of rotor 8 is declared
/// as the pair: EST.csv named rotor 6 alone, now `6|8` as the summary does.
#[test]
fn est_names_a_parallel_pair_as_the_summary_does() {
    let dir = scratch("pair");
    let scenario = dir.join("oct.toml");
    std::fs::write(
        &scenario,
        "airframe = \"paper-octorotor\"\nduration = 5.0\nseed = 3\n[trajectory]\nkind = \"hover\"\n\
         position = [0.0, 0.0, -2.0]\n[[fault]]\nrotor = 8\nalpha = 0.3\ntime = 2.5\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = run(&["simulate", scenario.to_str().unwrap(), "--no-ftc", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let est = dir.join("est.csv");
    let log = out.join("flight_log.csv");
    let o = run(&["identify", "paper-octorotor", log.to_str().unwrap(), "--out", est.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("fault: rotors 6|8 declared"));
    let text = std::fs::read_to_string(&est).unwrap();
    let rotors: Vec<&str> = text.lines().skip(1).map(|l| l.split(',').nth(5).unwrap()).collect();
    assert!(rotors.iter().all(|r| *r == "0" || *r == "6|8"), "{:?}", rotors.iter().find(|r| !["0", "6|8"].contains(r)));
    assert_eq!(rotors.last(), Some(&"6|8"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A header with both `cmd1` and `cmd01` (the same rotor) failed at a data line with an
/// internal "effect has 7 entries": refused at the header now, naming both columns.
#[test]
fn two_cmd_columns_for_one_rotor_are_refused_at_the_header() {
    let dir = scratch("cmd01");
    let text = std::fs::read_to_string("tests/data/hexarotor_rotor2_half.csv").unwrap();
    let mut lines = text.lines();
    let mut out = lines.next().unwrap().to_string() + ",cmd01\n";
    for l in lines.take(1500) {
        out += &format!("{l},400\n");
    }
    let log = dir.join("log.csv");
    std::fs::write(&log, out).unwrap();
    let o =
        run(&["identify", "paper-hexarotor", log.to_str().unwrap(), "--out", dir.join("est.csv").to_str().unwrap()]);
    refused(&o, &["log.csv: columns `cmd1` and `cmd01` both name rotor 1's commanded speed"]);
    assert!(!stderr(&o).contains("line"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}
