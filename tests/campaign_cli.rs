//! `rotor-ftc campaign` and `campaign-report` through the real binary, on short flights:
//! rows equal single `simulate --set …` runs; `--jobs 1` = `--jobs 2`; two shards merged
//! = unsharded; a campaign stopped (by `--max-runs`, by a torn last line, by a real kill)
//! and resumed = uninterrupted; bad input exits 2 and names the argument.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-campaign-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn ok(args: &[&str]) -> Output {
    let out = run(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

/// The campaign of most tests: 12 s of case 1, rotors 1 and 2, α 0.3 and 0.6, onsets 8 and
/// 10 s, seeds 1 and 2: 2 × (1 + 8) = 18 runs.
const SMALL: [&str; 12] = [
    "campaign",
    "paper-case1",
    "--set",
    "duration=12",
    "--rotors",
    "1,2",
    "--alpha",
    "0.3,0.6",
    "--onset",
    "8,10",
    "--seeds",
    "1:2",
];

fn small(dir: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&str> = SMALL.to_vec();
    args.extend(["--out", dir.to_str().unwrap()]);
    args.extend(extra);
    ok(&args)
}

const WALL: usize = 13;

/// The data rows of a runs.csv, without `wall_s`, sorted.
fn rows(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.remove(0).split(',').nth(WALL), Some("wall_s"));
    let mut out: Vec<String> = lines
        .iter()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(WALL);
            f.join(",")
        })
        .collect();
    out.sort();
    out
}

/// The number after `"key":` in a JSON text, read with Rust's correctly rounded parser
/// (serde_json's default float parsing may differ from the written value in the last bit);
/// `None` for `null`.
fn raw(text: &str, key: &str) -> Option<f64> {
    let at = text.find(&format!("\"{key}\":")).unwrap_or_else(|| panic!("no {key}")) + key.len() + 3;
    let token: String = text[at..].trim_start().chars().take_while(|c| !matches!(c, ',' | '\n' | '}')).collect();
    let token = token.trim();
    (token != "null").then(|| token.parse().unwrap_or_else(|_| panic!("{key}: {token}")))
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn field<'a>(header: &[&str], row: &'a [&'a str], name: &str) -> &'a str {
    row[header.iter().position(|h| *h == name).unwrap()]
}

fn num(s: &str) -> Option<f64> {
    (!s.is_empty()).then(|| s.parse().unwrap())
}

/// Each row of a small campaign equals the summary of `simulate` with the same settings,
/// seed and fault given by `--set` (with and without FTC, a diverging run included).
#[test]
fn campaign_rows_equal_single_simulate_runs() {
    let dir = temp_dir("rows");
    let c = dir.join("ftc");
    ok(&[
        "campaign",
        "paper-case1",
        "--set",
        "duration=15",
        "--rotors",
        "1,4",
        "--alpha",
        "0,0.6",
        "--out",
        c.to_str().unwrap(),
    ]);
    let n = dir.join("noftc");
    ok(&[
        "campaign",
        "paper-case1",
        "--set",
        "duration=12",
        "--rotors",
        "1",
        "--alpha",
        "0.3",
        "--no-ftc",
        "--out",
        n.to_str().unwrap(),
    ]);
    let mut checked = (0, 0, 0);
    for (folder, duration, no_ftc) in [(&c, "15", false), (&n, "12", true)] {
        let text = std::fs::read_to_string(folder.join("runs.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        for line in lines {
            let row: Vec<&str> = line.split(',').collect();
            let rotor: usize = field(&header, &row, "rotor").parse().unwrap();
            let seed = field(&header, &row, "seed");
            let fault = if rotor == 0 {
                "fault=[]".to_string()
            } else {
                format!(
                    "fault=[{{rotor = {rotor}, alpha = {}, time = {}}}]",
                    field(&header, &row, "alpha"),
                    field(&header, &row, "onset_s")
                )
            };
            let out = dir.join(format!("sim-{}-{rotor}-{}-{seed}", no_ftc, field(&header, &row, "alpha")));
            let mut args = vec![
                "simulate".to_string(),
                "paper-case1".into(),
                "--set".into(),
                format!("duration={duration}"),
                "--set".into(),
                format!("seed={seed}"),
                "--set".into(),
                fault,
                "--out".into(),
                out.display().to_string(),
            ];
            if no_ftc {
                args.push("--no-ftc".into());
            }
            let status = bin().args(&args).output().unwrap();
            assert!(matches!(status.status.code(), Some(0 | 1)), "{}", String::from_utf8_lossy(&status.stderr));
            let s = json(&out.join("summary.json"));
            let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
            let diverged = field(&header, &row, "diverged") == "true";
            assert_eq!(s["diverged"].as_bool(), Some(diverged), "{line}");
            assert_eq!(status.status.code(), Some(if diverged { 1 } else { 0 }));
            let isolated: usize = field(&header, &row, "isolated_rotor").parse().unwrap();
            assert_eq!(s["isolated_rotor"].as_u64().unwrap_or(0) as usize, isolated, "{line}");
            let (max_key, rmse_key) = if rotor == 0 {
                ("max_pos_err_m", "pos_rmse_m")
            } else {
                ("max_pos_err_after_fault_m", "pos_rmse_after_fault_m")
            };
            assert_eq!(raw(&text, max_key), num(field(&header, &row, "max_err_m")), "{line}");
            assert_eq!(raw(&text, rmse_key), num(field(&header, &row, "rmse_after_m")), "{line}");
            assert_eq!(raw(&text, "sim_time_s"), num(field(&header, &row, "flight_s")), "{line}");
            // The first declaration names the faulty rotor in these runs: its latency is
            // simulate's detection time minus the onset.
            let latency = num(field(&header, &row, "latency_s"));
            if rotor > 0 && isolated == rotor {
                let onset = num(field(&header, &row, "onset_s")).unwrap();
                assert_eq!(latency, raw(&text, "detection_time_s").map(|t| t - onset), "{line}");
                checked.0 += 1;
            }
            if no_ftc {
                assert_eq!((isolated, latency, field(&header, &row, "declarations")), (0, None, "0"));
                assert!(s["alpha_hat"].is_null());
            }
            checked.1 += diverged as usize;
            checked.2 += 1;
        }
    }
    assert_eq!(checked.2, 7, "5 runs with FTC, 2 without");
    assert!(checked.0 >= 3, "the FTC runs isolate their rotor: {checked:?}");
    assert!(checked.1 >= 2, "total losses diverge within 15 s: {checked:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The same arguments give the same rows whatever `--jobs`, and two shards merged by
/// `campaign-report` give the unsharded rows and the same summary.
#[test]
fn jobs_and_shards_do_not_change_the_rows() {
    let dir = temp_dir("jobs");
    let (a, b, s1, s2, m) = (dir.join("a"), dir.join("b"), dir.join("s1"), dir.join("s2"), dir.join("m"));
    small(&a, &["--jobs", "1"]);
    small(&b, &["--jobs", "2"]);
    let reference = rows(&a);
    assert_eq!(reference.len(), 18);
    assert_eq!(rows(&b), reference, "--jobs 1 and --jobs 2 differ");
    assert_eq!(json(&a.join("summary.json")), json(&b.join("summary.json")));
    small(&s1, &["--shard", "1/2", "--jobs", "2"]);
    small(&s2, &["--shard", "2/2", "--jobs", "1"]);
    assert_eq!(rows(&s1).len() + rows(&s2).len(), 18);
    let out = ok(&["campaign-report", s1.to_str().unwrap(), s2.to_str().unwrap(), "--out", m.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("18 runs"));
    assert_eq!(rows(&m), reference, "two shards merged differ from the unsharded campaign");
    assert_eq!(json(&m.join("summary.json")), json(&a.join("summary.json")));
    for f in ["report.md", "accuracy_1.svg", "latency_1.svg", "alpha_error_1.svg"] {
        assert!(std::fs::metadata(m.join(f)).unwrap().len() > 200, "{f}");
    }
    // Merging the same rows twice changes nothing; conflicting rows are refused.
    ok(&["campaign-report", a.to_str().unwrap(), b.to_str().unwrap(), "--out", dir.join("ab").to_str().unwrap()]);
    assert_eq!(rows(&dir.join("ab")), reference);
    let text = std::fs::read_to_string(b.join("runs.csv")).unwrap();
    let with_max_err = |value: &str| {
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let mut f: Vec<String> = lines[1].split(',').map(str::to_string).collect();
        f[10] = value.into(); // max_err_m
        lines[1] = f.join(",");
        lines.join("\n") + "\n"
    };
    // The same run with a NaN metric (a run stopped before its onset) in two folders merges.
    for d in ["n1", "n2"] {
        std::fs::create_dir_all(dir.join(d)).unwrap();
        std::fs::write(dir.join(d).join("runs.csv"), with_max_err("NaN")).unwrap();
    }
    ok(&[
        "campaign-report",
        dir.join("n1").to_str().unwrap(),
        dir.join("n2").to_str().unwrap(),
        "--out",
        dir.join("n").to_str().unwrap(),
    ]);
    assert_eq!(rows(&dir.join("n")).len(), 18);
    std::fs::write(b.join("runs.csv"), with_max_err("123.5")).unwrap();
    let out =
        run(&["campaign-report", a.to_str().unwrap(), b.to_str().unwrap(), "--out", dir.join("x").to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("different results"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Stopped after 5 runs, or with its last line torn, then resumed: the final rows equal
/// the uninterrupted campaign's, each run exactly once.
#[test]
fn a_stopped_or_torn_campaign_resumes_to_the_same_rows() {
    let dir = temp_dir("resume");
    let (a, r, t) = (dir.join("a"), dir.join("r"), dir.join("t"));
    small(&a, &[]);
    let reference = rows(&a);
    let out = small(&r, &["--max-runs", "5"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("--resume"));
    assert_eq!(rows(&r).len(), 5);
    assert!(!r.join("summary.json").exists(), "no report from an unfinished campaign");
    // A fresh start into the folder is refused; a resume with other arguments too.
    let mut args: Vec<&str> = SMALL.to_vec();
    args.extend(["--out", r.to_str().unwrap()]);
    let refused = run(&args);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--resume"));
    let mut other = args.clone();
    other.extend(["--resume", "--no-ftc"]);
    let refused = run(&other);
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("other arguments"));
    small(&r, &["--resume"]);
    assert_eq!(rows(&r), reference);
    // Torn: 7 complete rows and half of the 8th.
    std::fs::create_dir_all(&t).unwrap();
    std::fs::copy(a.join("campaign.json"), t.join("campaign.json")).unwrap();
    // The folder is rotor-ftc's: its manifest comes along (a real interrupted campaign has it).
    std::fs::copy(a.join(".rotor-ftc-manifest"), t.join(".rotor-ftc-manifest")).unwrap();
    let text = std::fs::read_to_string(a.join("runs.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut torn = lines[..8].join("\n") + "\n";
    torn.push_str(&lines[8][..lines[8].len() / 2]);
    std::fs::write(t.join("runs.csv"), torn).unwrap();
    let out = small(&t, &["--resume", "--jobs", "2"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("cut off"));
    assert!(String::from_utf8_lossy(&out.stdout).contains("11 runs flown"), "{}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(rows(&t), reference);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A campaign process killed mid-way (SIGKILL) and resumed gives the uninterrupted rows.
#[test]
fn a_killed_campaign_resumes_to_the_same_rows() {
    let dir = temp_dir("kill");
    let (a, k) = (dir.join("a"), dir.join("k"));
    let args = |out: &Path| -> Vec<String> {
        let mut v: Vec<String> = SMALL.iter().map(|s| s.to_string()).collect();
        v[11] = "1:6".into(); // 6 seeds: 54 runs
        v.extend(["--jobs".into(), "1".into(), "--out".into(), out.display().to_string()]);
        v
    };
    let mut child = bin().args(args(&k)).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    loop {
        let n = std::fs::read_to_string(k.join("runs.csv")).map(|t| t.lines().count()).unwrap_or(0);
        if n >= 6 || start.elapsed() > Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let before = std::fs::read_to_string(k.join("runs.csv")).unwrap().lines().count() - 1;
    assert!((5..54).contains(&before), "killed after {before} runs");
    let mut resume = args(&k);
    resume.push("--resume".into());
    let out = bin().args(&resume).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    ok(&args(&a).iter().map(String::as_str).collect::<Vec<_>>());
    let reference = rows(&a);
    assert_eq!(reference.len(), 54);
    assert_eq!(rows(&k), reference);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Bad arguments exit 2 with a message naming the argument (and the key for `--set`).
#[test]
fn bad_campaign_arguments_exit_2_and_say_what_is_wrong() {
    let dir = temp_dir("bad");
    let out = dir.join("o");
    let o = out.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (&["campaign", "paper-case1", "--set", "noise.velocity=-1", "--out", o], "noise.velocity"),
        (&["campaign", "paper-case1", "--set", "noise.velocty=0.04", "--out", o], "velocty"),
        (&["campaign", "paper-case1", "--set", "duration", "--out", o], "KEY=VALUE"),
        (&["campaign", "paper-case1", "--alpha", "1.5", "--out", o], "--alpha"),
        (&["campaign", "paper-case1", "--rotors", "7", "--out", o], "--rotors"),
        (&["campaign", "paper-case1", "--onset", "50", "--out", o], "--onset"),
        (&["campaign", "paper-case1", "--shard", "3/2", "--out", o], "--shard"),
        (&["simulate", "paper-case1", "--set", "mismatch.factor=0", "--out", o], "mismatch.factor"),
    ];
    for (args, needle) in cases {
        let r = run(args);
        let stderr = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(needle) && stderr.starts_with("error: "), "{args:?}: {stderr}");
    }
    assert!(!out.join("runs.csv").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--keep-runs` writes each run's `simulate` files and changes no row.
#[test]
fn keep_runs_writes_each_runs_files_and_the_same_rows() {
    let dir = temp_dir("keep");
    let (a, b) = (dir.join("a"), dir.join("b"));
    let args = ["campaign", "paper-case1", "--set", "duration=11", "--rotors", "2", "--alpha", "0.3", "--out"];
    let with = |out: &Path, extra: &[&str]| {
        let mut v: Vec<&str> = args.to_vec();
        v.push(out.to_str().unwrap());
        v.extend(extra);
        ok(&v)
    };
    with(&a, &[]);
    with(&b, &["--keep-runs"]);
    assert!(!a.join("runs").exists(), "no per-run files without --keep-runs");
    assert_eq!(rows(&a), rows(&b));
    for run in ["seed1-fault-free", "seed1-rotor2-alpha0.3-onset10"] {
        for f in ["timeseries.csv", "flight_log.csv", "summary.json", "path_3d.svg"] {
            assert!(b.join("runs").join(run).join(f).exists(), "{run}/{f}");
        }
    }
    let s = json(&b.join("runs/seed1-rotor2-alpha0.3-onset10/summary.json"));
    assert_eq!(s["fault_time_s"], 10.0);
    assert_eq!(s["seed"], 1);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A one-second campaign of one run (and its fault-free run) into `out`.
fn tiny_campaign(out: &Path) -> Output {
    let args = [
        "campaign",
        "paper-case1",
        "--set",
        "duration=1",
        "--set",
        "ftc.start_time=0.2",
        "--rotors",
        "1",
        "--alpha",
        "0.5",
        "--onset",
        "0.5",
    ];
    bin().args(args).arg("--out").arg(out).output().unwrap()
}

#[test]
fn a_campaign_refuses_a_folder_of_foreign_files_and_a_locked_one() {
    let dir = temp_dir("foreign");
    std::fs::write(dir.join("report.md"), "the user's own notes").unwrap();
    let out = tiny_campaign(&dir);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("did not write") && err.contains("report.md"), "{err}");
    assert_eq!(std::fs::read_to_string(dir.join("report.md")).unwrap(), "the user's own notes");
    assert!(!dir.join("runs.csv").exists());

    // A folder another run holds: exit 2 naming the holder, nothing written.
    let held = dir.join("held");
    let holder = rotor_ftc::files::OutputDir::prepare(&held, rotor_ftc::files::Inputs::default(), false).unwrap();
    let out = tiny_campaign(&held);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("another rotor-ftc run") && err.contains(&format!("pid {}", std::process::id())), "{err}");
    assert!(!held.join("runs.csv").exists());
    drop(holder);
    let _ = std::fs::remove_dir_all(&dir);
}
