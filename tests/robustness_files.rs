//! Data safety: an output is never one of the inputs (also through links),
//! a second run into a locked folder exits 2 naming the holder, a folder with the
//! user's files is refused without `--force`, and a run killed mid-write leaves the
//! previous complete files (or none), never a truncated one.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rotor_ftc::files::{Inputs, OutputDir, LOCK_FILE, TEMP_PREFIX};

const LOG: &str = "tests/data/hexarotor_rotor2_half.csv";
const HOVER: &str =
    "airframe = \"paper-hexarotor\"\nduration = 0.5\n[trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -1.0]\n";

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-robust-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The visible files of a folder and their contents.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| !e.file_name().to_string_lossy().starts_with('.'))
        .map(|e| (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap()))
        .collect();
    v.sort();
    v
}

fn temporaries(dir: &Path) -> usize {
    std::fs::read_dir(dir)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with(TEMP_PREFIX))
        .count()
}

#[test]
fn identify_never_overwrites_its_log_even_through_links() {
    let dir = scratch("identify");
    let log = dir.join("log.csv");
    std::fs::copy(LOG, &log).unwrap();
    let original = std::fs::read(&log).unwrap();
    let hard = dir.join("hard.csv");
    std::fs::hard_link(&log, &hard).unwrap();
    let soft = dir.join("soft.csv");
    std::os::unix::fs::symlink(&log, &soft).unwrap();
    for out in [&log, &hard, &soft] {
        let o = bin().args(["identify", "paper-hexarotor"]).arg(&log).arg("--out").arg(out).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("is the input") && stderr(&o).contains("log.csv"), "{}", stderr(&o));
        assert_eq!(std::fs::read(&log).unwrap(), original, "the log is intact");
    }
    // An ordinary output is written whole, with no temporary left beside it.
    let o =
        bin().args(["identify", "paper-hexarotor"]).arg(&log).arg("--out").arg(dir.join("est.csv")).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(temporaries(&dir), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_refuses_foreign_folders_and_inputs_as_outputs() {
    let dir = scratch("foreign");
    let scenario = dir.join("hover.toml");
    std::fs::write(&scenario, HOVER).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("notes.txt"), "the user's").unwrap();
    let o = bin().arg("simulate").arg(&scenario).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("notes.txt") && stderr(&o).contains("--force"), "{}", stderr(&o));
    assert_eq!(contents(&out).len(), 1, "nothing written");
    let o = bin().arg("simulate").arg(&scenario).arg("--out").arg(&out).arg("--force").output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(out.join("notes.txt")).unwrap(), "the user's");
    // A scenario stored under an output's name in the output folder: refused before the run.
    let inside = out.join("summary.json");
    std::fs::write(&inside, HOVER).unwrap();
    let o = bin().arg("simulate").arg(&inside).arg("--out").arg(&out).arg("--force").output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&inside).unwrap(), HOVER);
    // The output folder is checked before the run: a long flight into an impossible
    // folder fails at once (one line, no progress line).
    let long = dir.join("long.toml");
    std::fs::write(&long, HOVER.replace("duration = 0.5", "duration = 3000.0")).unwrap();
    let o = bin().arg("simulate").arg(&long).arg("--out").arg(scenario.join("x")).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    // paper checks its folder first too.
    let o = bin().arg("paper").arg("--out").arg(&dir).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("did not write"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// An airframe file named by a relative path beside the scenario is an input too when
/// the run starts in another folder: the guard must resolve it where the scenario's
/// loader does, beside the scenario, not in the working folder. (A plausible bug, the
/// name taken relative to the working folder, let `simulate` exit 0 here.) The output
/// folder holds `summary.json` as a hard link to the airframe file: refused before the
/// run, the airframe intact; without the link the same run from the other folder flies.
#[test]
fn an_airframe_beside_the_scenario_is_an_input_when_run_from_another_folder() {
    let dir = scratch("airframe-beside");
    let sub = dir.join("sub");
    std::fs::create_dir_all(sub.join("out")).unwrap();
    let frame = sub.join("frame.toml");
    std::fs::copy(Path::new(env!("CARGO_MANIFEST_DIR")).join("airframes/paper-hexarotor.toml"), &frame).unwrap();
    let original = std::fs::read(&frame).unwrap();
    std::fs::write(sub.join("hover.toml"), HOVER.replace("\"paper-hexarotor\"", "\"frame.toml\"")).unwrap();
    std::fs::hard_link(&frame, sub.join("out/summary.json")).unwrap();
    let run = || {
        bin().current_dir(&dir).args(["simulate", "sub/hover.toml", "--out", "sub/out", "--force"]).output().unwrap()
    };
    let o = run();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is the input") && stderr(&o).contains("frame.toml"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&frame).unwrap(), original, "the airframe is intact");
    std::fs::remove_file(sub.join("out/summary.json")).unwrap();
    let o = run();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(sub.join("out/summary.json").is_file());
    assert_eq!(std::fs::read(&frame).unwrap(), original);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_locked_folder_names_its_holder() {
    let dir = scratch("locked");
    let scenario = dir.join("hover.toml");
    std::fs::write(&scenario, HOVER).unwrap();
    let out = dir.join("out");
    let held = OutputDir::prepare(&out, Inputs::default(), false).unwrap();
    let holder = format!("pid {}", std::process::id());
    let o = bin().arg("simulate").arg(&scenario).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("another rotor-ftc run") && stderr(&o).contains(&holder), "{}", stderr(&o));
    let o = bin().arg("paper").arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(&holder), "{}", stderr(&o));
    drop(held);
    let o = bin().arg("simulate").arg(&scenario).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A second run while the first is writing: exit 2 naming the first; the first killed
/// mid-write: the previous run's files are intact and complete; the next run cleans up.
#[test]
fn concurrent_and_killed_runs_leave_complete_files() {
    let dir = scratch("killed");
    let short = dir.join("short.toml");
    std::fs::write(&short, HOVER).unwrap();
    let long = dir.join("long.toml");
    std::fs::write(&long, HOVER.replace("duration = 0.5", "duration = 600.0")).unwrap();
    let out = dir.join("out");
    let o = bin().arg("simulate").arg(&short).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let before = contents(&out);
    assert_eq!(before.len(), 8, "the files of a run: rotor_ftc::simulation::output::RUN_FILES");

    let mut first = bin()
        .arg("simulate")
        .arg(&long)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let holder = format!("pid {}", first.id());
    let started = Instant::now();
    // Wait until the first run holds the lock and is writing its temporaries.
    loop {
        let lock = std::fs::read_to_string(out.join(LOCK_FILE)).unwrap_or_default();
        if lock.contains(&holder) && temporaries(&out) >= 2 {
            break;
        }
        assert!(started.elapsed() < Duration::from_secs(60), "the first run never started writing");
        assert!(first.try_wait().unwrap().is_none(), "the first run ended early");
        std::thread::sleep(Duration::from_millis(20));
    }
    let o = bin().arg("simulate").arg(&short).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains(&holder), "names the holder: {}", stderr(&o));
    first.kill().unwrap();
    first.wait().unwrap();
    assert_eq!(contents(&out), before, "the killed run left the previous files as they were");

    let o = bin().arg("simulate").arg(&short).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(temporaries(&out), 0, "the killed run's temporaries are gone");
    let _ = std::fs::remove_dir_all(&dir);
}
