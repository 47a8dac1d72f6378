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

/// The row's text with field `k` (0-based, in [`COLUMNS`] order) replaced by `value`.
fn line_with(row: &RunRow, k: usize, value: &str) -> String {
    let mut fields = row_fields(row);
    fields[k] = value.to_string();
    fields.join(",") + "\n"
}

/// A parallel pair reads back as written (`6|8`: rotors 5 and 7, 0-based), in either
/// order; a pair naming rotor 0 (no rotor) on either side is refused at its line and
/// column.
#[test]
fn a_parallel_pair_reads_back_and_a_pair_with_rotor_0_is_refused() {
    let d = temp("pair");
    let path = d.join("runs.csv");
    let mut pair = row(3, Some(GridFault { rotor: 5, alpha: 0.5, onset: 10.0 }));
    pair.verdict.isolated_partner = Some(7);
    write_file(&path, std::slice::from_ref(&pair), "");
    assert!(std::fs::read_to_string(&path).unwrap().lines().nth(1).unwrap().starts_with("6,0.5,10,3,6|8,"));
    assert_eq!(read_runs(&path).unwrap(), (vec![pair.clone()], false));
    let header = format!("{}\n", COLUMNS.join(","));
    std::fs::write(&path, header.clone() + &line_with(&pair, 4, "8|6")).unwrap();
    let (rows, _) = read_runs(&path).unwrap();
    assert_eq!((rows[0].verdict.isolated_rotor, rows[0].verdict.isolated_partner), (Some(7), Some(5)));
    for bad in ["0|3", "3|0", "0|0"] {
        std::fs::write(&path, header.clone() + &line_with(&pair, 4, bad)).unwrap();
        match read_runs(&path) {
            Err(FilesError::Row { line: 2, column, .. }) => assert_eq!(column, "isolated_rotor", "{bad}"),
            other => panic!("{bad}: {other:?}"),
        }
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A complete header that is not [`COLUMNS`] is refused at line 1; a row that does not
/// read is refused at its own line (the header is line 1, the first row line 2).
#[test]
fn a_wrong_header_is_refused_and_a_bad_row_is_named_by_its_line() {
    let d = temp("lines");
    let path = d.join("runs.csv");
    std::fs::write(&path, "rotor,alpha\n").unwrap();
    assert!(matches!(read_runs(&path), Err(FilesError::Row { line: 1, .. })), "{:?}", read_runs(&path));
    let good = row(1, None);
    let text = format!("{}\n{}{}", COLUMNS.join(","), row_line(&good), line_with(&good, 3, "x"));
    std::fs::write(&path, text).unwrap();
    match read_runs(&path) {
        Err(FilesError::Row { line, column, got, .. }) => {
            assert_eq!((line, column.as_str(), got.as_str()), (3, "seed", "x"))
        }
        other => panic!("{other:?}"),
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// `holds_no_line`: an empty file and a header cut before its newline hold no line; a
/// file with one newline holds one. `create_or_replace_empty` creates a missing file,
/// replaces one that holds no line (the header written again), and refuses to touch one
/// that holds a line.
#[test]
fn only_a_file_without_a_complete_line_is_replaced() {
    let d = temp("replace");
    let path = d.join("runs.csv");
    let header = format!("{}\n", COLUMNS.join(","));
    drop(RunsFile::create_or_replace_empty(&path).unwrap());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), header);
    assert!(!holds_no_line(&path).unwrap());
    for lineless in ["", "rotor,alpha,ons"] {
        std::fs::write(&path, lineless).unwrap();
        assert!(holds_no_line(&path).unwrap(), "{lineless:?}");
        drop(RunsFile::create_or_replace_empty(&path).unwrap());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), header, "{lineless:?}");
    }
    std::fs::write(&path, "x\n").unwrap();
    assert!(!holds_no_line(&path).unwrap());
    assert!(RunsFile::create_or_replace_empty(&path).is_err());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "x\n");
    let _ = std::fs::remove_dir_all(&d);
}

/// The manifest is written as pretty JSON with a final newline and reads back equal;
/// `write_atomically` leaves exactly the bytes given; a file that is not JSON is an error.
#[test]
fn the_manifest_reads_back_what_was_written() {
    let d = temp("manifest");
    let path = d.join("campaign.json");
    let manifest = serde_json::json!({ "scenario": "paper-case2", "seeds": "1:3", "ftc": true, "jobs": [1, 2] });
    write_manifest(&path, &manifest).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_eq!(text, serde_json::to_string_pretty(&manifest).unwrap() + "\n");
    assert_eq!(read_manifest(&path).unwrap(), manifest);
    write_atomically(&path, b"{ not json").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"{ not json");
    let e = read_manifest(&path).unwrap_err();
    assert!(e.to_string().contains("not valid JSON"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}
