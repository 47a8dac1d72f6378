//! Tests that a plausible bug in the safe files fails: a name enters the manifest
//! *before* its file is renamed into place, so a run that stops between the two never
//! leaves a file of ours that the next run would take for the user's.

use super::*;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-files-mutation-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The manifest cannot be written (a folder stands at its name, which is not a regular
/// file, so writing it is refused): the write fails and its file is not in place, nor is a temporary left; the
/// folder is still not foreign to the next run. Without the obstacle the same write
/// succeeds and the name is in the manifest before the next run looks.
#[test]
fn a_file_is_renamed_into_place_only_after_its_name_is_in_the_manifest() {
    let d = temp("manifest-first");
    std::fs::create_dir_all(d.join(MANIFEST_FILE)).unwrap();
    let mut dir = OutputDir::prepare(&d, Inputs::default(), false).unwrap();
    let e = dir.write("summary.json", b"{}").unwrap_err();
    assert!(matches!(e, FilesError::NotARegularFile { found: "a folder", .. }), "{e}");
    assert!(!d.join("summary.json").exists(), "the file was renamed into place before its name was recorded");
    let names: Vec<String> =
        std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(!names.iter().any(|n| n.starts_with(TEMP_PREFIX)), "{names:?}");
    drop(dir);
    std::fs::remove_dir(d.join(MANIFEST_FILE)).unwrap();
    OutputDir::prepare(&d, Inputs::default(), false).expect("nothing foreign was left");
    let mut dir = OutputDir::prepare(&d, Inputs::default(), false).unwrap();
    dir.write("summary.json", b"{}").unwrap();
    let manifest = std::fs::read_to_string(d.join(MANIFEST_FILE)).unwrap();
    assert_eq!(manifest, "summary.json\n");
    drop(dir);
    let _ = std::fs::remove_dir_all(&d);
}

/// A claimed name (a file its own writer fills, like `runs.csv`) and a subfolder are in
/// the manifest as soon as they are handed out, before anything exists at their path.
#[test]
fn claimed_names_and_subfolders_are_recorded_before_they_exist() {
    let d = temp("claim");
    let mut dir = OutputDir::prepare(&d, Inputs::default(), false).unwrap();
    let runs = dir.claim("runs.csv").unwrap();
    assert!(!runs.exists());
    let sub = dir.subdir("figures", false).unwrap();
    assert!(sub.path().is_dir());
    let manifest = std::fs::read_to_string(d.join(MANIFEST_FILE)).unwrap();
    assert_eq!(manifest, "figures\nruns.csv\n");
    std::fs::write(&runs, "rotor\n").unwrap();
    drop(sub);
    drop(dir);
    OutputDir::prepare(&d, Inputs::default(), false).expect("runs.csv and figures are ours");
    for bad in ["../x", ".hidden", "a/b"] {
        let mut dir = OutputDir::prepare(&d, Inputs::default(), false).unwrap();
        assert!(matches!(dir.claim(bad), Err(FilesError::BadName { .. })), "{bad}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// `read_text` reads a file of exactly `limit` bytes whole and refuses one byte more
/// (a shorter read would return a truncated text as if it were the whole file).
#[test]
fn read_text_takes_exactly_the_limit_and_refuses_one_byte_more() {
    let d = temp("read-text");
    std::fs::create_dir_all(&d).unwrap();
    let (at, over) = (d.join("at.txt"), d.join("over.txt"));
    std::fs::write(&at, "0123456789").unwrap();
    std::fs::write(&over, "0123456789A").unwrap();
    assert_eq!(read_text(&at, 10).unwrap(), "0123456789");
    assert_eq!(read_text(&over, 10).unwrap_err().kind(), std::io::ErrorKind::InvalidData);
    assert_eq!(read_text(&over, 11).unwrap(), "0123456789A");
    let _ = std::fs::remove_dir_all(&d);
}

/// `LineBound` passes lines of up to `max_line` bytes through unchanged (the count
/// restarts after each newline) and fails on the first byte of a longer line.
#[test]
fn line_bound_allows_lines_up_to_the_bound_and_refuses_longer_ones() {
    let read = |text: &str, max: usize| {
        let mut out = String::new();
        LineBound::new(text.as_bytes(), max).read_to_string(&mut out).map(|_| out)
    };
    assert_eq!(read("ab\ncd\n\nef", 2).unwrap(), "ab\ncd\n\nef");
    assert_eq!(read("abc\nd", 3).unwrap(), "abc\nd");
    for long in ["abc\n", "ab\ncde", "a\nb\nxyz\n"] {
        assert_eq!(read(long, 2).unwrap_err().kind(), std::io::ErrorKind::InvalidData, "{long:?}");
    }
}

/// An existing output that is another file than every input (not a link to one) is
/// not refused as an input: only the same file is.
#[test]
fn an_existing_output_that_is_not_an_input_is_accepted() {
    let d = temp("not-an-input");
    std::fs::create_dir_all(&d).unwrap();
    let (input, output) = (d.join("log.csv"), d.join("summary.json"));
    std::fs::write(&input, "data").unwrap();
    std::fs::write(&output, "old").unwrap();
    let inputs = Inputs::new(&[&input]);
    inputs.check(&output).expect("another file is not the input");
    assert!(matches!(inputs.check(&input), Err(FilesError::SameAsInput { .. })));
    let mut f = AtomicFile::create(&output, &inputs).unwrap();
    f.write_all(b"new").unwrap();
    f.commit().unwrap();
    assert_eq!(std::fs::read_to_string(&output).unwrap(), "new");
    assert_eq!(std::fs::read_to_string(&input).unwrap(), "data");
    let _ = std::fs::remove_dir_all(&d);
}

/// The temporary lies in the target's own folder (so the rename never crosses a file
/// system), and a target without a file name (`folder/..`, empty) is refused by name
/// before anything is created.
#[test]
fn the_temporary_is_beside_its_target_and_a_nameless_target_is_refused() {
    let d = temp("temporary-beside");
    std::fs::create_dir_all(&d).unwrap();
    let f = AtomicFile::create(&d.join("a.txt"), &Inputs::default()).unwrap();
    assert_eq!(f.temp_path().parent(), Some(d.as_path()));
    assert!(f.temp_path().file_name().unwrap().to_string_lossy().starts_with(TEMP_PREFIX));
    drop(f);
    for nameless in [d.join(".."), PathBuf::new()] {
        let e = AtomicFile::create(&nameless, &Inputs::default()).unwrap_err();
        assert!(matches!(e, FilesError::BadName { .. }), "{}: {e}", nameless.display());
    }
    assert_eq!(std::fs::read_dir(&d).unwrap().count(), 0, "nothing was left");
    let _ = std::fs::remove_dir_all(&d);
}

/// `flush` pushes what was written into the temporary (a writer that reopens
/// `temp_path` reads it), before any commit.
#[test]
fn flush_writes_the_buffer_into_the_temporary() {
    let d = temp("flush");
    std::fs::create_dir_all(&d).unwrap();
    let mut f = AtomicFile::create(&d.join("a.txt"), &Inputs::default()).unwrap();
    f.write_all(b"abc").unwrap();
    assert_eq!(std::fs::read(f.temp_path()).unwrap(), b"", "still in the buffer");
    f.flush().unwrap();
    assert_eq!(std::fs::read(f.temp_path()).unwrap(), b"abc");
    f.commit().unwrap();
    assert_eq!(std::fs::read_to_string(d.join("a.txt")).unwrap(), "abc");
    let _ = std::fs::remove_dir_all(&d);
}

/// A folder prepared for one command is marked as its own (`.rotor-ftc-kind`) and
/// refused to another, even with `force`; a folder from before kind files is known by
/// its manifest (`campaign.json`: a campaign's, `timeseries.csv`: a simulation's).
#[test]
fn a_folder_is_marked_with_its_command_and_refused_to_another() {
    let d = temp("kind");
    drop(OutputDir::prepare_for(&d, "campaign", Inputs::default(), false).unwrap());
    assert_eq!(std::fs::read_to_string(d.join(KIND_FILE)).unwrap(), "campaign");
    let e = OutputDir::prepare_for(&d, "simulate", Inputs::default(), true).unwrap_err();
    assert!(
        matches!(&e, FilesError::OtherCommand { found, wanted, .. } if found == "campaign" && wanted == "simulate"),
        "{e}"
    );
    drop(OutputDir::prepare_for(&d, "campaign", Inputs::default(), false).unwrap());
    for (listed, kind, other) in [("campaign.json", "campaign", "simulate"), ("timeseries.csv", "simulate", "campaign")]
    {
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join(MANIFEST_FILE), format!("{listed}\n")).unwrap();
        std::fs::write(d.join(listed), "").unwrap();
        let e = OutputDir::prepare_for(&d, other, Inputs::default(), false).unwrap_err();
        assert!(matches!(&e, FilesError::OtherCommand { found, .. } if found == kind), "{listed}: {e}");
        drop(OutputDir::prepare_for(&d, kind, Inputs::default(), false).unwrap());
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A `.rotor-ftc-tmp.*` file is a killed run's only in a folder that is already
/// rotor-ftc's (its lock *or* its manifest is there): it is then not foreign and is
/// removed; in a folder with neither it is the user's: foreign, and kept under `force`.
#[test]
fn temporaries_are_a_killed_runs_only_in_a_folder_of_ours() {
    let d = temp("stale");
    let stale = format!("{TEMP_PREFIX}1.0.summary.json");
    // Ours by the lock alone (nothing recorded yet), then by the manifest alone.
    drop(OutputDir::prepare(&d, Inputs::default(), false).unwrap());
    assert!(d.join(LOCK_FILE).exists() && !d.join(MANIFEST_FILE).exists());
    std::fs::write(d.join(&stale), "half").unwrap();
    drop(OutputDir::prepare(&d, Inputs::default(), false).expect("a killed run's temporary"));
    assert!(!d.join(&stale).exists(), "the stale temporary is removed");
    OutputDir::prepare(&d, Inputs::default(), false).unwrap().write("a.txt", b"x").unwrap();
    std::fs::remove_file(d.join(LOCK_FILE)).unwrap();
    std::fs::write(d.join(&stale), "half").unwrap();
    drop(OutputDir::prepare(&d, Inputs::default(), false).expect("a killed run's temporary"));
    assert!(!d.join(&stale).exists(), "the stale temporary is removed");
    // Neither lock nor manifest: the user's file.
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join(&stale), "mine").unwrap();
    let e = OutputDir::prepare(&d, Inputs::default(), false).unwrap_err();
    assert!(matches!(&e, FilesError::Foreign { files, .. } if files.contains(&stale)), "{e}");
    drop(OutputDir::prepare(&d, Inputs::default(), true).unwrap());
    assert_eq!(std::fs::read_to_string(d.join(&stale)).unwrap(), "mine", "the user's file is kept");
    let _ = std::fs::remove_dir_all(&d);
}

/// A refusal names at most five foreign files, sorted, and says how many more there
/// are: seven give `a, b, c, d, e and 2 more`, five give the five alone.
#[test]
fn a_refusal_names_five_foreign_files_and_counts_the_rest() {
    let d = temp("foreign-list");
    std::fs::create_dir_all(&d).unwrap();
    for name in ["g", "c", "a", "e", "b", "f", "d"] {
        std::fs::write(d.join(name), "").unwrap();
    }
    let files = |d: &Path| match OutputDir::prepare(d, Inputs::default(), false) {
        Err(FilesError::Foreign { files, .. }) => files,
        other => panic!("expected a refusal, got {other:?}"),
    };
    assert_eq!(files(&d), "a, b, c, d, e and 2 more");
    std::fs::remove_file(d.join("f")).unwrap();
    std::fs::remove_file(d.join("g")).unwrap();
    assert_eq!(files(&d), "a, b, c, d, e");
    let _ = std::fs::remove_dir_all(&d);
}

/// `holds` answers for the names in the manifest only.
#[test]
fn holds_names_the_files_of_the_manifest() {
    let d = temp("holds");
    let mut dir = OutputDir::prepare(&d, Inputs::default(), false).unwrap();
    dir.write("a.txt", b"x").unwrap();
    assert!(dir.holds("a.txt"));
    assert!(!dir.holds("b.txt"));
    drop(dir);
    let _ = std::fs::remove_dir_all(&d);
}

/// A subfolder of an earlier run is taken again; a file standing at its name is
/// refused as not a folder; a subfolder the parent's manifest records is ours even
/// before its own manifest exists (a run killed in between): with `force`, a killed
/// run's temporary in it is removed.
#[test]
fn subfolders_are_reused_refused_over_a_file_and_ours_once_recorded() {
    let d = temp("subdir");
    let mut dir = OutputDir::prepare(&d, Inputs::default(), false).unwrap();
    drop(dir.subdir("figures", false).unwrap());
    assert!(!d.join("figures").join(MANIFEST_FILE).exists(), "nothing written in it yet");
    let stale = d.join("figures").join(format!("{TEMP_PREFIX}1.0.plot.svg"));
    std::fs::write(&stale, "half").unwrap();
    drop(dir.subdir("figures", true).unwrap());
    assert!(!stale.exists(), "the recorded subfolder's stale temporary is removed");
    drop(dir.subdir("figures", false).unwrap());
    std::fs::write(d.join("notes"), "a file").unwrap();
    let e = dir.subdir("notes", true).unwrap_err();
    assert!(matches!(e, FilesError::NotADirectory { .. }), "{e}");
    drop(dir);
    let _ = std::fs::remove_dir_all(&d);
}

/// What another process does to a folder (the injected race).
type Race = Box<dyn Fn(&Path)>;

thread_local! {
    /// What another process does between `prepare`'s first check of a folder and its
    /// lock (a race injected by the test below, on this thread only; never in a build).
    static BEFORE_LOCK: std::cell::RefCell<Option<Race>> = std::cell::RefCell::new(None);
}

/// Run the injected race, if a test set one.
pub(super) fn before_lock(path: &Path) {
    BEFORE_LOCK.with(|hook| {
        if let Some(f) = hook.borrow().as_ref() {
            f(path)
        }
    });
}

/// Another process writes its own file into the folder after the first check and before
/// the lock: the second check, under the lock, refuses the folder, and the lock file
/// this run created is removed again, so the folder holds just what the other process
/// wrote. A lock file that was there before is left in place.
#[test]
fn a_folder_written_between_the_check_and_the_lock_is_refused_and_left_as_it_was() {
    let d = temp("race");
    let race = |path: &Path| {
        std::fs::create_dir_all(path).unwrap();
        std::fs::write(path.join("theirs.txt"), "another process").unwrap();
    };
    BEFORE_LOCK.with(|hook| *hook.borrow_mut() = Some(Box::new(race)));
    let refused = OutputDir::prepare(&d, Inputs::default(), false);
    let names = |d: &Path| {
        let mut v: Vec<String> =
            std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    };
    let fresh = names(&d);
    // A lock file of an earlier run, then the same race.
    std::fs::remove_file(d.join("theirs.txt")).unwrap();
    std::fs::write(d.join(LOCK_FILE), "").unwrap();
    let again = OutputDir::prepare(&d, Inputs::default(), false);
    BEFORE_LOCK.with(|hook| *hook.borrow_mut() = None);
    match refused {
        Err(FilesError::Foreign { .. }) => {}
        other => panic!("expected the folder refused under the lock, got {other:?}"),
    }
    assert_eq!(fresh, vec!["theirs.txt".to_string()], "the lock this run created is gone");
    assert!(again.is_err());
    assert_eq!(names(&d), vec![LOCK_FILE.to_string(), "theirs.txt".to_string()]);
}
