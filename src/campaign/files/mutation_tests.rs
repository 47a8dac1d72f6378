//! Tests that a plausible bug in `runs.csv` handling fails: a torn last line of any
//! length (one byte included) is seen and cut, resuming appends on a line of its own,
//! and a header cut before its newline is refused.

use super::super::grid::GridFault;
use super::super::run::{RunRow, Verdict};
use super::*;

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-campaign-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn row(seed: u64, fault: Option<GridFault>) -> RunRow {
    RunRow {
        fault,
        seed,
        verdict: Verdict {
            isolated_rotor: fault.map(|f| f.rotor),
            isolated_partner: None,
            alpha_hat: fault.map(|f| f.alpha + 0.01),
            latency_s: fault.map(|_| 0.25),
            false_alarm: false,
            wrong_declarations: 0,
            declarations: usize::from(fault.is_some()),
        },
        max_err_m: 0.75,
        rmse_after_m: 0.125,
        diverged: false,
        wall_s: 1.5,
        flight_s: 40.0,
        monitored_s: 35.0,
        ftc: true,
        scenario: "paper-case2".into(),
        settings: "mismatch.factor=0.8".into(),
        failure: String::new(),
    }
}

/// A file of the header and `rows`, then `tail` (a torn line, possibly empty).
fn write_file(path: &Path, rows: &[RunRow], tail: &str) {
    let mut text = format!("{}\n", COLUMNS.join(","));
    for r in rows {
        text.push_str(&row_line(r));
    }
    text.push_str(tail);
    std::fs::write(path, text).unwrap();
}

/// Torn tails of 1 byte, a few bytes and a whole row less its newline: each is seen as
/// torn, left out of the rows and cut by `resume`, and the next row lands on a fresh line.
#[test]
fn a_torn_last_line_of_any_length_is_seen_cut_and_written_again() {
    let d = temp("torn");
    let first = row(1, None);
    let second = row(2, Some(GridFault { rotor: 3, alpha: 0.3, onset: 10.0 }));
    let whole = row_line(&second);
    for tail in ["5", "4,0.3", whole.trim_end_matches('\n')] {
        let path = d.join("runs.csv");
        write_file(&path, std::slice::from_ref(&first), tail);
        let (rows, torn) = read_runs(&path).unwrap();
        assert!(torn, "tail {tail:?} not seen as torn");
        assert_eq!(rows, vec![first.clone()], "tail {tail:?}");
        let (mut file, rows, torn) = RunsFile::resume(&path).unwrap();
        assert!(torn && rows == vec![first.clone()], "tail {tail:?}");
        let cut = format!("{}\n{}", COLUMNS.join(","), row_line(&first));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), cut, "tail {tail:?} not cut");
        file.append(&second).unwrap();
        drop(file);
        let (rows, torn) = read_runs(&path).unwrap();
        assert!(!torn, "tail {tail:?}");
        assert_eq!(rows, vec![first.clone(), second.clone()], "tail {tail:?}");
        std::fs::remove_file(&path).unwrap();
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A complete file is not torn and `resume` leaves it byte for byte as it was.
#[test]
fn a_complete_file_is_not_torn_and_resume_keeps_it() {
    let d = temp("complete");
    let path = d.join("runs.csv");
    let rows = vec![row(1, None), row(1, Some(GridFault { rotor: 0, alpha: 0.0, onset: 8.0 }))];
    write_file(&path, &rows, "");
    let before = std::fs::read(&path).unwrap();
    let (read, torn) = read_runs(&path).unwrap();
    assert!(!torn);
    assert_eq!(read, rows);
    let (_file, resumed, torn) = RunsFile::resume(&path).unwrap();
    assert!(!torn && resumed == rows);
    assert_eq!(std::fs::read(&path).unwrap(), before);
    let _ = std::fs::remove_dir_all(&d);
}

/// A header cut before its newline (nothing complete) is refused at line 1, naming the
/// file and the header; a file made by `create` reads back as no rows.
#[test]
fn a_header_without_its_newline_is_refused() {
    let d = temp("header");
    let path = d.join("runs.csv");
    std::fs::write(&path, COLUMNS.join(",")).unwrap();
    let e = read_runs(&path).unwrap_err();
    assert!(matches!(e, FilesError::Row { line: 1, .. }), "{e}");
    assert!(e.to_string().contains("runs.csv") && e.to_string().contains("(header)"), "{e}");
    std::fs::remove_file(&path).unwrap();
    drop(RunsFile::create(&path).unwrap());
    assert_eq!(read_runs(&path).unwrap(), (Vec::new(), false));
    assert!(RunsFile::create(&path).is_err(), "create must not overwrite");
    let _ = std::fs::remove_dir_all(&d);
}
