//! `rotor-ftc check AIRFRAME [--json]`: the assumption checker on an airframe.
//!
//! Prints one row per condition of §3.2.1 (rotor count, rank, eq. 14, eq. 18,
//! redundancy) with its unit-free margin and, when it fails, the offending 1-based
//! rotors; then the verdict. Exit status 0 isolable, 1 valid but not isolable, 2 bad
//! input.

use std::fmt::Write as _;
use std::process::ExitCode;

use clap::Args;
use serde::Serialize;

use super::CliResult;
use rotor_ftc::airframe::{presets, Airframe};
use rotor_ftc::allocation::assumptions::{self, AssumptionReport};
use rotor_ftc::allocation::RANK_TOLERANCE;

/// A thrust axis whose horizontal component exceeds this (the axis is a unit vector)
/// is reported as tilted.
const TILT_TOLERANCE: f64 = 1e-9;

/// Arguments of `rotor-ftc check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// A preset name (paper-hexarotor, paper-octorotor, x8-octorotor) or a path to an
    /// airframe file (.toml, or PX4 parameters).
    pub airframe: String,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Run `check`: exit 0 if isolable, 1 if valid but not isolable.
pub fn run(args: &CheckArgs) -> CliResult {
    let airframe = Airframe::load(&args.airframe)?;
    let report = assumptions::check(&airframe.allocation_matrix())?;
    let tilted = tilted_rotors(&airframe);
    let notes = notes(&report, &tilted);
    if args.json {
        let out = JsonReport {
            name: airframe.name(),
            source: source(&args.airframe),
            report: &report,
            tilted_rotors: &tilted,
            notes: &notes,
        };
        emit(&(serde_json::to_string_pretty(&out)? + "\n"))?;
    } else {
        emit(&table(&airframe, &args.airframe, &report, &notes))?;
    }
    Ok(if report.isolable { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// The `--json` object: the airframe's name and source, then every field of the
/// [`AssumptionReport`] in its declared order, then the tilted rotors and the notes.
#[derive(Serialize)]
struct JsonReport<'a> {
    name: &'a str,
    source: String,
    #[serde(flatten)]
    report: &'a AssumptionReport,
    tilted_rotors: &'a [usize],
    notes: &'a [String],
}

/// Write to stdout; a closed pipe (`rotor-ftc check x | head`) is not an error.
fn emit(text: &str) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => other,
    }
}

fn source(arg: &str) -> String {
    if presets::by_name(arg).is_some() {
        "preset".into()
    } else {
        arg.into()
    }
}

/// 1-based rotors whose thrust axis is not along body z.
fn tilted_rotors(airframe: &Airframe) -> Vec<usize> {
    let rotors = airframe.rotors();
    (0..rotors.len()).filter(|&i| rotors[i].axis.xy().norm() > TILT_TOLERANCE).map(|i| i + 1).collect()
}

fn list(items: &[usize]) -> String {
    items.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", ")
}

fn pairs(items: &[[usize; 2]]) -> String {
    items.iter().map(|[i, j]| format!("[{i}, {j}]")).collect::<Vec<_>>().join(", ")
}

fn notes(report: &AssumptionReport, tilted: &[usize]) -> Vec<String> {
    let mut notes = Vec::new();
    if !tilted.is_empty() {
        notes.push(format!(
            "rotors {} have tilted thrust axes: their lateral force k_t (a_x, a_y) is outside model (1), \
             which has thrust along body -z only; the check uses the torques and the -z thrust component",
            list(tilted)
        ));
    }
    if report.surjective && !report.paper_rotor_count {
        notes.push(format!(
            "n = {} < 6 violates the paper's Assumption 3, but the proof of Theorem 1 needs only rank A = 4 \
             (proofs/least_rotor_count.md)",
            report.rotors
        ));
    }
    if report.surjective && !report.redundant {
        notes.push(
            "n = 4: A is invertible, W = A^-1 [tau; T] directly; isolation is trivial, but no rotor is redundant, \
             so a lost rotor cannot be compensated"
                .into(),
        );
    }
    notes
}

fn pass(ok: bool) -> &'static str {
    if ok {
        "pass"
    } else {
        "FAIL"
    }
}

fn margin(value: f64, worst: Option<[usize; 2]>, what: &str) -> (String, String) {
    let worst = worst.map(|[i, j]| format!("worst {what} [{i}, {j}]")).unwrap_or_default();
    (format!("{value:.3e}"), worst)
}

fn table(airframe: &Airframe, arg: &str, r: &AssumptionReport, notes: &[String]) -> String {
    let mut rows: Vec<[String; 4]> = Vec::new();
    let count = format!(
        "paper's Assumption 3 asks n >= 6: {}; the proof needs n >= 4: {}",
        if r.paper_rotor_count { "met" } else { "NOT met" },
        if r.proof_rotor_count { "met" } else { "NOT met" }
    );
    rows.push(["rotor count".into(), format!("n = {}", r.rotors), "-".into(), count]);

    let detail = if r.surjective {
        "s4/s1 of D A".to_string()
    } else {
        format!("rank {} < 4: some wrench direction cannot be produced", r.rank)
    };
    rows.push([
        "rank A = 4 (surjective, eq. 13)".into(),
        pass(r.surjective).into(),
        format!("{:.3e}", r.margins.rank),
        detail,
    ]);

    let (m, worst) = margin(r.margins.pairwise, r.margins.pairwise_worst, "pair");
    let detail = if r.pairwise_independent {
        format!("min sin(angle) between columns of D A; {worst}").trim_end_matches("; ").to_string()
    } else {
        let mut d = format!("parallel columns: rotors {}", pairs(&r.parallel_pairs));
        if !r.zero_columns.is_empty() {
            let _ = write!(d, "; zero columns: rotors {}", list(&r.zero_columns));
        }
        d
    };
    rows.push(["pairwise independence (eq. 14)".into(), pass(r.pairwise_independent).into(), m, detail]);

    let (m, worst) = margin(r.margins.row_deletion, r.margins.row_deletion_worst, "rows");
    let detail = if !r.surjective {
        "needs rank A = 4 (N must have n - 4 columns)".to_string()
    } else if r.row_deletion_full_rank {
        if r.redundant {
            format!("min s_min of N without 2 rows; {worst}")
        } else {
            "n = 4: N is empty, nothing to delete".to_string()
        }
    } else {
        format!("N loses rank without rows {}", pairs(&r.rank_deficient_row_deletions))
    };
    rows.push(["row deletion (eq. 18)".into(), pass(r.row_deletion_full_rank).into(), m, detail]);

    let detail = if r.redundant {
        format!("null space of dimension n - rank = {}", r.rotors - r.rank)
    } else {
        "n <= 4: no redundant actuator".into()
    };
    rows.push(["redundant (n > 4)".into(), if r.redundant { "yes" } else { "no" }.into(), "-".into(), detail]);

    let detail = if r.isolable {
        "a fault on any one rotor is uniquely isolable from an exact wrench".to_string()
    } else if !r.surjective {
        "A is not surjective (Theorem 1 needs rank A = 4)".to_string()
    } else {
        "faults on the rotors of a parallel pair produce the same wrench deficit".to_string()
    };
    rows.push(["ISOLABLE".into(), if r.isolable { "YES" } else { "NO" }.into(), String::new(), detail]);

    let header = ["condition", "result", "margin", "detail"].map(String::from);
    let widths: Vec<usize> =
        (0..3).map(|c| rows.iter().chain([&header]).map(|row| row[c].chars().count()).max().unwrap_or(0)).collect();
    let mut out = String::new();
    let origin = if presets::by_name(arg).is_some() { "preset".to_string() } else { arg.to_string() };
    let _ = writeln!(out, "airframe: {} ({origin}), {} rotors", airframe.name(), r.rotors);
    let _ =
        writeln!(out, "margins are unit-free, in [0, 1]; a condition fails when its margin <= {RANK_TOLERANCE:e}\n");
    let line = |row: &[String; 4]| {
        let mut s = String::new();
        for c in 0..3 {
            let _ = write!(s, "{:<w$}  ", row[c], w = widths[c]);
        }
        s.push_str(&row[3]);
        s.trim_end().to_string()
    };
    let _ = writeln!(out, "{}", line(&header));
    let _ = writeln!(out, "{}", widths.iter().map(|w| "-".repeat(*w)).collect::<Vec<_>>().join("  ") + "  ------");
    for row in &rows {
        let _ = writeln!(out, "{}", line(row));
    }
    for n in notes {
        let _ = writeln!(out, "\nnote: {n}");
    }
    out
}
