//! Nothing lost, nothing silently wrong, round two, through the real binary: campaign
//! folders, grids, resume, `import-px4`, stdout and bounded inputs. Each refusal exits
//! 2 with a message naming what to fix and leaves every file on disk as it was
//! (compared byte for byte, hidden files included).

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};

#[path = "support/cli_runs.rs"]
mod cli_runs;
use cli_runs::{bin, refused, run_in, stderr, HOVER};

fn scratch(name: &str) -> PathBuf {
    cli_runs::scratch("robust-campaign", name)
}

fn ok_in(dir: &Path, args: &[&str]) -> Output {
    let o = run_in(dir, args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    o
}

/// Every file under `dir` (hidden ones too, recursively) with its bytes.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.display().to_string(), std::fs::read(&p).unwrap_or_default()));
            }
        }
    }
    out.sort();
    out
}

/// A small campaign of `hover.toml` into `out`: rotor 1, α as given, onset 0.2 s.
fn hover_campaign<'a>(out: &'a str, alpha: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["campaign", "hover.toml", "--rotors", "1", "--alpha", alpha, "--onset", "0.2", "--out", out];
    v.extend_from_slice(extra);
    v
}

#[test]
fn a_report_never_replaces_a_campaign_folder_that_is_not_among_its_inputs() {
    let d = scratch("report-into-campaign");
    ok_in(&d, &hover_campaign("ref", "0.5", &[]));
    ok_in(&d, &hover_campaign("c2", "0.3", &[]));
    let before = snapshot(&d.join("ref"));
    refused(&run_in(&d, &["campaign-report", "c2", "--out", "ref"]), &["ref", "rotor-ftc campaign", "another"]);
    refused(&run_in(&d, &["campaign-report", "c2", "--out", "ref", "--force"]), &["ref"]);
    assert_eq!(snapshot(&d.join("ref")), before);
    // The finished campaign still resumes (nothing to fly) after the refusals.
    ok_in(&d, &hover_campaign("ref", "0.5", &["--resume"]));
    // Into one of its sources is allowed (the report beside that campaign's rows).
    ok_in(&d, &["campaign-report", "ref", "c2", "--out", "ref"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn one_commands_folder_is_not_anothers() {
    let d = scratch("kinds");
    ok_in(&d, &hover_campaign("camp", "0.5", &[]));
    ok_in(&d, &["simulate", "hover.toml", "--out", "sim"]);
    let (camp, sim) = (snapshot(&d.join("camp")), snapshot(&d.join("sim")));
    refused(&run_in(&d, &["simulate", "hover.toml", "--out", "camp"]), &["camp", "rotor-ftc campaign"]);
    refused(&run_in(&d, &["campaign-report", "camp", "--out", "sim"]), &["sim", "rotor-ftc simulate"]);
    refused(&run_in(&d, &hover_campaign("sim", "0.5", &["--force"])), &["sim", "rotor-ftc simulate"]);
    assert_eq!(snapshot(&d.join("camp")), camp);
    assert_eq!(snapshot(&d.join("sim")), sim);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn resume_refuses_an_edited_scenario_and_accepts_exact_seventeen_digit_factors() {
    let d = scratch("resume-inputs");
    // Two factors (4 runs with the fault-free one and seed 1), stopped after one.
    let alphas = "0.9424502837770503,0.12345678901234567";
    ok_in(&d, &hover_campaign("c", alphas, &["--max-runs", "1"]));
    // Same arguments: accepted (the factors are stored as their exact text).
    ok_in(&d, &hover_campaign("c", alphas, &["--resume", "--max-runs", "1"]));
    let before = snapshot(&d.join("c"));
    std::fs::write(d.join("hover.toml"), HOVER.replace("duration = 0.5", "duration = 0.6")).unwrap();
    refused(&run_in(&d, &hover_campaign("c", alphas, &["--resume"])), &["campaign.json", "input_files", "--resume"]);
    assert_eq!(snapshot(&d.join("c")), before);
    std::fs::write(d.join("hover.toml"), HOVER).unwrap();
    let o = ok_in(&d, &hover_campaign("c", alphas, &["--resume"]));
    assert!(String::from_utf8_lossy(&o.stdout).contains("1 runs flown"), "{}", String::from_utf8_lossy(&o.stdout));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn an_empty_runs_csv_is_a_campaign_without_runs_not_a_dead_end() {
    let d = scratch("empty-runs");
    ok_in(&d, &hover_campaign("c", "0.5", &["--max-runs", "1"]));
    // The disk filled while the header was written: 0 bytes, or part of the header.
    for torn in ["", "rotor,alp"] {
        std::fs::write(d.join("c/runs.csv"), torn).unwrap();
        ok_in(&d, &hover_campaign("c", "0.5", &["--resume"]));
        let text = std::fs::read_to_string(d.join("c/runs.csv")).unwrap();
        assert_eq!(text.lines().count(), 3, "{text}");
        std::fs::write(d.join("c/runs.csv"), torn).unwrap();
        ok_in(&d, &hover_campaign("c", "0.5", &[]));
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn degenerate_ranges_duplicate_sweeps_and_grid_keys_are_refused_before_any_file() {
    let d = scratch("grids");
    let cases: &[(&[&str], &[&str])] = &[
        (&["--alpha", "0:1:1e-300"], &["--alpha", "at most"]),
        (&["--onset", "0:1e308:1e-10"], &["--onset", "at most"]),
        (&["--set", "seed=5,6"], &["seed", "--seeds"]),
        (&["--set", "fault=[]"], &["fault", "--rotors"]),
        (&["--set", "duration=0.5,0.5"], &["duration", "twice"]),
        (&["--set", "duration=0.5", "--set", "duration=0.4"], &["duration", "twice"]),
        (&["--seeds", "9701"], &["--seeds", "9701", "7:7"]),
        (&["--seeds", "18446744073709551615"], &["--seeds"]),
        (&["--seeds", "1:18446744073709551615"], &["--seeds", "at most"]),
        (&["--alpha", "0:0.999999:0.000001"], &["too large", "1000000"]),
        (&["--seeds", "1:2000", "--alpha", "0,0.3,0.6", "--rotors", "all"], &["38000 runs", "--yes"]),
        (&["--jobs", "100000"], &["--jobs", "1024"]),
        (&["--jobs", "0"], &["--jobs"]),
    ];
    for (extra, words) in cases {
        let mut args = vec!["campaign", "hover.toml", "--out", "c"];
        if !extra.contains(&"--onset") {
            args.extend(["--onset", "0.2"]);
        }
        args.extend_from_slice(extra);
        refused(&run_in(&d, &args), words);
        assert!(!d.join("c").exists(), "{extra:?} created the output folder");
    }
    // The onset bound is named in a readable form, not 309 digits.
    let o = run_in(&d, &["campaign", "hover.toml", "--onset", "1e308", "--out", "c"]);
    refused(&o, &["1e308"]);
    assert!(!stderr(&o).contains("000000000000"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_run_count_is_said_before_flying() {
    let d = scratch("count");
    let o = ok_in(&d, &hover_campaign("c", "0.3,0.6", &["--jobs", "3"]));
    // 1 seed × (1 fault-free + 1 rotor × 2 α × 1 onset); no more threads than runs.
    let e = stderr(&o);
    assert!(e.contains("3 runs in the grid") && e.contains("flying 3 on 3 threads"), "{e}");
    let o = ok_in(&d, &["campaign", "hover.toml", "--rotors", "1", "--onset", "0.2", "--out", "s", "--shard", "2/3"]);
    let e = stderr(&o);
    assert!(e.contains("4 runs in the grid, 1 in this shard"), "{e}");
    // A shard without the fault-free run: no flight hours, and never "-0.000".
    assert!(!String::from_utf8_lossy(&o.stdout).contains("-0.000"), "{}", String::from_utf8_lossy(&o.stdout));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_merge_missing_a_shard_says_so() {
    let d = scratch("shards");
    let shard = |k: &'static str, out: &'static str| {
        vec![
            "campaign",
            "hover.toml",
            "--rotors",
            "1",
            "--alpha",
            "0.3,0.6",
            "--onset",
            "0.2",
            "--shard",
            k,
            "--out",
            out,
        ]
    };
    ok_in(&d, &shard("1/3", "s1"));
    ok_in(&d, &shard("2/3", "s2"));
    ok_in(&d, &shard("3/3", "s3"));
    let o = ok_in(&d, &["campaign-report", "s1", "s3", "--out", "m"]);
    assert!(stderr(&o).contains("shard 2/3"), "{}", stderr(&o));
    let o = ok_in(&d, &["campaign-report", "s1", "s2", "s3", "--out", "m2"]);
    assert!(!stderr(&o).contains("shard"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_refused_folder_is_left_exactly_as_it_was() {
    let d = scratch("refused-folders");
    // The user's files, one of them named like a temporary of ours.
    let user = d.join("user");
    std::fs::create_dir_all(&user).unwrap();
    std::fs::write(user.join("notes.txt"), "mine").unwrap();
    std::fs::write(user.join(".rotor-ftc-tmp.1.2.draft"), "also mine").unwrap();
    let before = snapshot(&user);
    refused(&run_in(&d, &hover_campaign("user", "0.5", &[])), &["notes.txt", "--force"]);
    refused(&run_in(&d, &["simulate", "hover.toml", "--out", "user"]), &["notes.txt"]);
    assert_eq!(snapshot(&user), before);
    // A refused --force run does not adopt the user's runs.csv, so a later report
    // without --force still refuses to overwrite it.
    let theirs = d.join("theirs");
    std::fs::create_dir_all(&theirs).unwrap();
    std::fs::write(theirs.join("runs.csv"), "their rows\n").unwrap();
    let before = snapshot(&theirs);
    refused(&run_in(&d, &hover_campaign("theirs", "0.5", &["--force"])), &["runs.csv", "--resume"]);
    assert_eq!(snapshot(&theirs), before);
    ok_in(&d, &hover_campaign("c", "0.5", &[]));
    refused(&run_in(&d, &["campaign-report", "c", "--out", "theirs"]), &["runs.csv", "--force"]);
    assert_eq!(snapshot(&theirs), before);
    // An output at a dangling link is named as such.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(d.join("missing"), d.join("link")).unwrap();
        refused(&run_in(&d, &hover_campaign("link", "0.5", &[])), &["link", "symbolic link", "does not exist"]);
        assert!(!d.join("missing").exists());
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn import_px4_never_overwrites_its_input_and_refuses_zero_padded_indices() {
    let d = scratch("px4");
    let params = "param set-default CA_ROTOR_COUNT 1\nparam set-default CA_ROTOR0_PX 0.1\n";
    std::fs::write(d.join("h.px4"), params).unwrap();
    refused(&run_in(&d, &["import-px4", "h.px4", "-o", "h.px4"]), &["h.px4", "same file"]);
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("h.px4", d.join("link.toml")).unwrap();
        refused(&run_in(&d, &["import-px4", "h.px4", "-o", "link.toml"]), &["link.toml", "same file"]);
    }
    assert_eq!(std::fs::read_to_string(d.join("h.px4")).unwrap(), params);
    ok_in(&d, &["import-px4", "h.px4", "-o", "h.toml"]);
    assert!(std::fs::read_to_string(d.join("h.toml")).unwrap().contains("0.1"));
    let names: Vec<String> =
        std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(!names.iter().any(|n| n.starts_with(".rotor-ftc-tmp")), "{names:?}");
    let mut padded = String::from("param set-default CA_ROTOR_COUNT 4\n");
    for k in 0..4 {
        padded += &format!("param set-default CA_ROTOR0{k}_PX 0.1\nparam set-default CA_ROTOR0{k}_PY 0.1\n");
    }
    std::fs::write(d.join("padded.px4"), padded).unwrap();
    refused(&run_in(&d, &["import-px4", "padded.px4"]), &["CA_ROTOR00_PX", "leading zeros"]);
    std::fs::write(d.join("both.px4"), format!("{params}param set-default CA_ROTOR00_PX 0.2\n")).unwrap();
    refused(&run_in(&d, &["import-px4", "both.px4"]), &["CA_ROTOR00_PX"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_is_named_after_the_report_is_written_and_a_closed_pipe_is_quiet() {
    let d = scratch("stdout");
    let full = || std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let o = bin().current_dir(&d).args(hover_campaign("c", "0.5", &[])).stdout(full()).output().unwrap();
    refused(&o, &["stdout", "No space left"]);
    assert!(d.join("c/summary.json").exists() && d.join("c/report.md").exists());
    for args in [
        vec!["campaign-report", "c", "--out", "m"],
        vec!["import-px4", "/dev/null"],
        vec!["isolate", "paper-hexarotor", "--commanded", "1,1,1,1,1,1", "--wrench", "0,0,0,-6"],
    ] {
        let o = bin().current_dir(&d).args(&args).stdout(full()).output().unwrap();
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    assert!(d.join("m/summary.json").exists());
    // A reader that has gone away: exit 0, nothing on stderr but the progress lines.
    let mut child = bin()
        .current_dir(&d)
        .args(hover_campaign("p", "0.5", &[]))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success() && !stderr(&o).contains("error"), "{}", stderr(&o));
    assert!(d.join("p/summary.json").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[cfg(target_os = "linux")]
#[test]
fn an_endless_input_is_refused_not_read_forever() {
    let d = scratch("endless");
    refused(&run_in(&d, &["simulate", "/dev/zero", "--out", "s"]), &["/dev/zero", "MiB"]);
    refused(&run_in(&d, &["campaign", "/dev/zero", "--onset", "0.2", "--out", "c"]), &["/dev/zero"]);
    refused(&run_in(&d, &["import-px4", "/dev/zero"]), &["/dev/zero", "MiB"]);
    refused(&run_in(&d, &["check", "/dev/zero"]), &["/dev/zero"]);
    refused(&run_in(&d, &["identify", "paper-hexarotor", "/dev/zero", "--out", "e.csv"]), &["/dev/zero", "line"]);
    let _ = std::fs::remove_dir_all(&d);
}
