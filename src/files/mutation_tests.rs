//! Tests that a plausible bug in the safe files fails: a name enters the manifest
//! *before* its file is renamed into place, so a run that stops between the two never
//! leaves a file of ours that the next run would take for the user's.

use super::*;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-files-mutation-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The manifest cannot be written (a folder stands at its name, so renaming over it
/// fails): the write fails and its file is not in place, nor is a temporary left; the
/// folder is still not foreign to the next run. Without the obstacle the same write
/// succeeds and the name is in the manifest before the next run looks.
#[test]
fn a_file_is_renamed_into_place_only_after_its_name_is_in_the_manifest() {
    let d = temp("manifest-first");
    std::fs::create_dir_all(d.join(MANIFEST_FILE)).unwrap();
    let mut dir = OutputDir::prepare(&d, Inputs::default(), false).unwrap();
    let e = dir.write("summary.json", b"{}").unwrap_err();
    assert!(matches!(e, FilesError::Io { action: "rename into place", .. }), "{e}");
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
