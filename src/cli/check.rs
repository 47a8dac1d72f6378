//! `rotor-ftc check AIRFRAME [--alpha A] [--json]`: the design review of an airframe.
//!
//! Verdict first (isolable in exact arithmetic; isolable by the loop at the monitor's
//! confidence threshold), then one row per condition of §3.2.1 (rotor count, rank, eq. 14,
//! eq. 18, redundancy) with its unit-free margin, one row per rotor (separation, noise
//! margin, controllability after its loss), the double-fault pairs and the notes.
//! Exit status 0 isolable by the loop, 1 valid but not isolable by the loop, 2 bad input.

use std::fmt::Write as _;
use std::process::ExitCode;

use super::{CliError, CliResult};
use clap::Args;
use rotor_ftc::airframe::{presets, Airframe};
use rotor_ftc::allocation::assumptions::AssumptionReport;
use rotor_ftc::allocation::reduced::REDUCED_ATTITUDE_THRESHOLD;
use rotor_ftc::allocation::RANK_TOLERANCE;
use rotor_ftc::isolation::review::{
    one_based_pairs, pair_list as pairs, rotor_list as list, DesignReview, ReviewFigures, NOISE_MARGIN_ALPHA,
};

/// Arguments of `rotor-ftc check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// A preset name (paper-hexarotor, paper-octorotor, x8-octorotor) or a path to an
    /// airframe file (.toml, or PX4 parameters).
    pub airframe: String,
    /// Also report the controllability index after a partial loss of each rotor, which
    /// keeps the fraction A of its effect (0 <= A <= 1).
    #[arg(long, value_name = "A")]
    pub alpha: Option<f64>,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Run `check`: exit 0 if isolable by the loop, 1 if valid but not.
pub fn run(args: &CheckArgs) -> CliResult {
    if let Some(a) = args.alpha {
        if !(0.0..=1.0).contains(&a) {
            return Err(CliError(format!("--alpha: expected a fault factor in [0, 1], got {a}")));
        }
    }
    let airframe = Airframe::load(&args.airframe)?;
    // The in-plane rotor drag the simulator uses for this airframe with `[aero]` on: the
    // airframe file's `[aero]` table, or the defaults of its size and rotors.
    let rotor_drag = airframe.aero().rotor_drag;
    let review = DesignReview::with_rotor_drag(&airframe, &source(&args.airframe), args.alpha, Some(rotor_drag))?;
    if args.json {
        super::emit(&(serde_json::to_string_pretty(&review)? + "\n"))?;
    } else {
        super::emit(&table(&airframe, &args.airframe, &review))?;
    }
    Ok(if review.figures.isolable_by_loop { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

fn source(arg: &str) -> String {
    if presets::by_name(arg).is_some() {
        "preset".into()
    } else {
        arg.into()
    }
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

fn table(airframe: &Airframe, arg: &str, review: &DesignReview) -> String {
    let shown = review.report_one_based();
    let (r, notes) = (&shown, &review.notes);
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
    let _ = writeln!(out, "verdict: {}", verdict(r, &review.figures));
    let _ = writeln!(out, "{}", controllability_line(&review.figures));
    if let Some(line) = yaw_line(&review.figures) {
        let _ = writeln!(out, "{line}");
    }
    let _ = writeln!(out);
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
    let _ = writeln!(out, "\n{}", rotor_table(airframe, &review.figures));
    let j = &review.figures;
    let _ = writeln!(
        out,
        "double faults (two rotors losing effect at once): physically ambiguous pairs: {}; \
         algebraically (losses of either sign): {} of {} pairs",
        if j.double_fault_ambiguous_pairs.is_empty() {
            "none".into()
        } else {
            pairs(&one_based_pairs(&j.double_fault_ambiguous_pairs))
        },
        j.double_fault_algebraic_pairs.len(),
        r.rotors * r.rotors.saturating_sub(1) / 2
    );
    for n in notes {
        let _ = writeln!(out, "\nnote: {n}");
    }
    out
}

fn verdict(r: &AssumptionReport, j: &ReviewFigures) -> String {
    let low: Vec<usize> = j
        .separation
        .as_ref()
        .map(|s| (0..s.len()).filter(|&i| s[i] < j.min_confidence).map(|i| i + 1).collect())
        .unwrap_or_default();
    if j.isolable_by_loop {
        format!(
            "ISOLABLE BY THE LOOP: every single-rotor fault is isolable, and its exact-wrench confidence \
             (the rotor's separation) reaches the monitor's threshold {}",
            j.min_confidence
        )
    } else if r.isolable {
        format!(
            "ISOLABLE IN EXACT ARITHMETIC ONLY: rotors {} separate by less than the monitor's confidence \
             threshold {}, so the loop can never declare their faults",
            list(&low),
            j.min_confidence
        )
    } else {
        "NOT ISOLABLE: some single-rotor faults produce the same wrench deficit (see the conditions)".into()
    }
}

/// The losses after which the loop gives up yaw, in words (none: no line).
fn yaw_line(j: &ReviewFigures) -> Option<String> {
    let v = j.needs_yaw_given_up.as_ref()?;
    let given_up: Vec<usize> = (0..v.len()).filter(|&i| v[i]).map(|i| i + 1).collect();
    (!given_up.is_empty()).then(|| {
        format!(
            "reduced attitude: after the loss of rotor {} the loop gives up yaw (ACAI without yaw > 0): it keeps \
             thrust, roll and pitch and lets the body spin",
            list(&given_up)
        )
    })
}

fn controllability_line(j: &ReviewFigures) -> String {
    match (j.acai, &j.acai_after_loss) {
        (Some(h), Some(after)) => {
            let (k, worst) =
                after.iter().enumerate().fold((0, f64::INFINITY), |b, (k, &x)| if x < b.1 { (k, x) } else { b });
            let hover = if h > 0.0 { "hover is attainable" } else { "hover is NOT attainable" };
            let lost = if worst > 1e-9 {
                "hover stays attainable after the loss of any one rotor".to_string()
            } else {
                format!("after the loss of rotor {} the hover wrench is on or outside the attainable set", k + 1)
            };
            format!(
                "controllability (ACAI, Du et al. 2015, raw wrench units): healthy {h:.4}; {hover}; worst after one \
                 loss {worst:.4} (rotor {}): {lost}",
                k + 1
            )
        }
        _ => format!("controllability (ACAI): skipped: {}", j.acai_skipped.clone().unwrap_or_default()),
    }
}

fn rotor_table(airframe: &Airframe, j: &ReviewFigures) -> String {
    let n = airframe.rotor_count();
    let opt =
        |v: &Option<Vec<f64>>, i: usize, p: usize| v.as_ref().map_or("-".to_string(), |v| format!("{:.p$}", v[i]));
    let mut header =
        vec!["rotor", "position (m)", "spin", "separation", "nearest", "noise margin", "at hover: N m / N"]
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>();
    header.push("ACAI after loss".into());
    header.extend(["without yaw", "yaw given up", "spin at hover (rad/s)"].map(String::from));
    if let Some(a) = j.alpha {
        header.push(format!("ACAI at alpha {a}"));
    }
    let mut rows = vec![header];
    for (i, r) in airframe.rotors().iter().enumerate() {
        let hover = j
            .noise_margin_hover
            .as_ref()
            .and_then(|h| h[i].as_ref())
            .map_or("-".to_string(), |h| format!("{:.3e} / {:.3e}", h.torque_n_m, h.thrust_n));
        let mut row = vec![
            (i + 1).to_string(),
            format!("({:.3}, {:.3}, {:.3})", r.position.x, r.position.y, r.position.z),
            r.spin.as_str().to_string(),
            opt(&j.separation, i, 4),
            j.nearest_rotor.as_ref().map_or("-".into(), |v| (v[i] + 1).to_string()),
            j.noise_margin.as_ref().map_or("-".into(), |v| format!("{:.3e}", v[i])),
            hover,
            opt(&j.acai_after_loss, i, 4),
            opt(&j.acai_after_loss_without_yaw, i, 4),
            j.needs_yaw_given_up.as_ref().map_or("-".into(), |v| if v[i] { "yes" } else { "no" }.to_string()),
            j.spin_rate_at_hover_rad_s.as_ref().and_then(|v| v[i]).map_or("-".to_string(), |r| format!("{r:.3}")),
        ];
        if j.alpha.is_some() {
            row.push(opt(&j.acai_with_alpha, i, 4));
        }
        rows.push(row);
    }
    let mut out = super::text_table(&rows);
    let _ = write!(
        out,
        "separation = 1 - max cos^2 between fault directions (the exact-wrench confidence, {} needed); noise \
         margin = the smallest wrench error that flips the isolator, over the fault's own deficit (row-equilibrated); \
         at hover: that error for a loss at alpha = {NOISE_MARGIN_ALPHA}; without yaw = the ACAI of the rows \
         [roll, pitch, thrust] after the loss; yaw given up when the full ACAI is below {} m g and the one \
         without yaw is positive; spin at hover = the body z rate where the rotor drag (the simulator's \
         [aero] default k_d) balances the yaw torque left over",
        j.min_confidence, REDUCED_ATTITUDE_THRESHOLD
    );
    let _ = n;
    out
}
