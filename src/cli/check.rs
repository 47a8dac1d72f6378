//! `rotor-ftc check AIRFRAME [--alpha A] [--json]`: the design review of an airframe.
//!
//! Verdict first (isolable in exact arithmetic; isolable by the loop at the monitor's
//! confidence threshold), then one row per condition of §3.2.1 (rotor count, rank, eq. 14,
//! eq. 18, redundancy) with its unit-free margin, one row per rotor (separation, noise
//! margin, controllability after its loss), the double-fault pairs and the notes.
//! Exit status 0 isolable by the loop, 1 valid but not isolable by the loop, 2 bad input.

use std::fmt::Write as _;
use std::process::ExitCode;

use clap::Args;
use serde::Serialize;

use super::{CliError, CliResult};
use rotor_ftc::airframe::{presets, Airframe};
use rotor_ftc::allocation::acai::{self, FacetNormals};
use rotor_ftc::allocation::assumptions::{self, AssumptionReport};
use rotor_ftc::allocation::double_fault;
use rotor_ftc::allocation::RANK_TOLERANCE;
use rotor_ftc::isolation::monitor::MonitorConfig;
use rotor_ftc::isolation::Isolator;

/// The fault factor at which the noise margin at hover is stated (issue 10: α = 0.5).
const NOISE_MARGIN_ALPHA: f64 = 0.5;

/// A thrust axis whose horizontal component exceeds this (the axis is a unit vector)
/// is reported as tilted.
const TILT_TOLERANCE: f64 = 1e-9;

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
    let report = assumptions::check(&airframe.allocation_matrix())?;
    let review = Review::new(&airframe, &report, args.alpha)?;
    let tilted = tilted_rotors(&airframe);
    let mut notes = notes(&report, &tilted);
    let coincident = airframe.coincident_pairs();
    if !coincident.is_empty() {
        notes.push(format!(
            "rotors {} share a position (coaxial pairs of a table without heights): accepted; \
             the check needs only their columns, which differ by spin",
            pairs(&one_based(&coincident))
        ));
    }
    notes.extend(review.notes.iter().cloned());
    // The library's rotor indices are 0-based; what people read is 1-based.
    let shown = one_based_report(&report);
    if args.json {
        let out = JsonReport {
            name: airframe.name(),
            source: source(&args.airframe),
            // Serialised 1-based by the library itself.
            report: &report,
            tilted_rotors: &tilted,
            coincident_rotors: one_based(&coincident),
            review: &review.json,
            notes: &notes,
        };
        super::emit(&(serde_json::to_string_pretty(&out)? + "\n"))?;
    } else {
        super::emit(&table(&airframe, &args.airframe, &shown, &review, &notes))?;
    }
    Ok(if review.json.isolable_by_loop { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// The `--json` object: the airframe's name and source, then every field of the
/// [`AssumptionReport`] in its declared order, then the tilted and coincident rotors, the
/// review's fields and the notes.
#[derive(Serialize)]
struct JsonReport<'a> {
    name: &'a str,
    source: String,
    #[serde(flatten)]
    report: &'a AssumptionReport,
    tilted_rotors: &'a [usize],
    coincident_rotors: Vec<[usize; 2]>,
    #[serde(flatten)]
    review: &'a ReviewJson,
    notes: &'a [String],
}

/// The noise margin of one rotor at hover, `α = 0.5` (physical units).
#[derive(Serialize, Clone)]
struct HoverMargin {
    /// `‖D δ*‖` for the hover loss (row-equilibrated units).
    equilibrated: f64,
    /// `‖(δ*_τx, δ*_τy, δ*_τz)‖`, N·m.
    torque_n_m: f64,
    /// `|δ*_T|`, N.
    thrust_n: f64,
}

/// The review's JSON fields (arrays in rotor order; rotors 1-based).
#[derive(Serialize)]
struct ReviewJson {
    isolable_in_exact_arithmetic: bool,
    isolable_by_loop: bool,
    min_confidence: f64,
    separation: Option<Vec<f64>>,
    nearest_rotor: Option<Vec<usize>>,
    noise_margin: Option<Vec<f64>>,
    noise_margin_hover: Option<Vec<Option<HoverMargin>>>,
    acai: Option<f64>,
    acai_after_loss: Option<Vec<f64>>,
    alpha: Option<f64>,
    acai_with_alpha: Option<Vec<f64>>,
    acai_skipped: Option<String>,
    double_fault_ambiguous_pairs: Vec<[usize; 2]>,
    double_fault_algebraic_pairs: Vec<[usize; 2]>,
}

/// Everything the review computes beyond the assumption checker.
struct Review {
    json: ReviewJson,
    notes: Vec<String>,
}

impl Review {
    fn new(airframe: &Airframe, report: &AssumptionReport, alpha: Option<f64>) -> Result<Review, CliError> {
        let a = airframe.allocation_matrix();
        let n = a.rotor_count();
        let min_confidence = MonitorConfig::default().min_confidence;
        let mut notes = Vec::new();
        // The isolator's separations and relative margins are scale-free: build it on the
        // power-of-two rescaled copy s A, so that no k_t (down to the smallest normal
        // number) overflows A⁺; then (s A)⁺ G = W̄ / s and δ*(s A) = s δ*(A) cancel below.
        let isolator = if report.surjective { Some(Isolator::new(&a.power_of_two_normalised())?) } else { None };
        let hover = airframe.mass().map(acai::hover_wrench);
        let hover_effect: Option<Vec<f64>> = match (&isolator, hover) {
            (Some(iso), Some(g)) => {
                Some(iso.pseudo_inverse_rows().iter().map(|r| (0..4).map(|k| r[k] * g[k]).sum()).collect())
            }
            _ => None,
        };
        let (mut separation, mut nearest, mut noise, mut noise_hover) = (None, None, None, None);
        if let Some(iso) = &isolator {
            let margins = (0..n).map(|i| iso.noise_margin(i)).collect::<Result<Vec<_>, _>>()?;
            separation = Some((0..n).map(|i| iso.separation(i)).collect::<Vec<_>>());
            nearest = Some((0..n).map(|i| iso.nearest(i) + 1).collect::<Vec<_>>());
            noise = Some(margins.iter().map(|m| m.relative).collect::<Vec<_>>());
            noise_hover = hover_effect.as_ref().map(|w| {
                margins
                    .iter()
                    .enumerate()
                    .map(|(i, m)| {
                        let c = (1.0 - NOISE_MARGIN_ALPHA) * w[i];
                        (c > 0.0).then(|| {
                            let d = m.wrench_per_lost_effect.map(|x| c * x);
                            let scales = a.row_scales();
                            let eq = (0..4).map(|k| (scales[k] * d[k]).powi(2)).sum::<f64>().sqrt();
                            HoverMargin {
                                equilibrated: eq,
                                torque_n_m: (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
                                thrust_n: d[3].abs(),
                            }
                        })
                    })
                    .collect::<Vec<_>>()
            });
        }
        let isolable_by_loop =
            report.isolable && separation.as_ref().is_some_and(|s| s.iter().all(|&x| x >= min_confidence));

        // Controllability (ACAI) needs the mass and every rotor's speed limits.
        let (mut acai_healthy, mut after_loss, mut with_alpha, mut skipped) = (None, None, None, None);
        match (hover, airframe.effect_limits()) {
            (Some(g), Ok(limits)) => {
                let normals = FacetNormals::new(&a);
                acai_healthy = normals.index(&limits, &g).ok();
                let lost = |al: f64| -> Option<Vec<f64>> {
                    (0..n).map(|i| normals.index(&acai::with_loss(&limits, i, al).ok()?, &g).ok()).collect()
                };
                after_loss = lost(0.0);
                if let Some(al) = alpha {
                    with_alpha = lost(al);
                }
                if acai_healthy.is_none() {
                    skipped = Some("rank A <= 2: the attainable set has no facets".to_string());
                }
            }
            (None, _) => skipped = Some("the airframe has no mass (needed for the hover wrench m g)".into()),
            (_, Err(e)) => skipped = Some(format!("no speed limits ({e})")),
        }
        if let Some(why) = &skipped {
            notes.push(format!("controllability index (ACAI) skipped: {why}"));
        }

        let df = double_fault::double_faults(&a)?;
        Ok(Review {
            json: ReviewJson {
                isolable_in_exact_arithmetic: report.isolable,
                isolable_by_loop,
                min_confidence,
                separation,
                nearest_rotor: nearest,
                noise_margin: noise,
                noise_margin_hover: noise_hover,
                acai: acai_healthy,
                acai_after_loss: after_loss,
                alpha,
                acai_with_alpha: with_alpha,
                acai_skipped: skipped,
                double_fault_ambiguous_pairs: one_based(&df.physical),
                double_fault_algebraic_pairs: one_based(&df.algebraic),
            },
            notes,
        })
    }
}

/// The report with every rotor index 1-based, for output.
fn one_based_report(r: &AssumptionReport) -> AssumptionReport {
    let mut out = r.clone();
    out.parallel_pairs = one_based(&r.parallel_pairs);
    out.rank_deficient_row_deletions = one_based(&r.rank_deficient_row_deletions);
    out.zero_columns = r.zero_columns.iter().map(|k| k + 1).collect();
    out.margins.pairwise_worst = r.margins.pairwise_worst.map(|[i, j]| [i + 1, j + 1]);
    out.margins.row_deletion_worst = r.margins.row_deletion_worst.map(|[i, j]| [i + 1, j + 1]);
    out
}

/// 0-based pairs of the library → 1-based pairs for people and JSON.
fn one_based(p: &[[usize; 2]]) -> Vec<[usize; 2]> {
    p.iter().map(|[i, j]| [i + 1, j + 1]).collect()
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

fn table(airframe: &Airframe, arg: &str, r: &AssumptionReport, review: &Review, notes: &[String]) -> String {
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
    let _ = writeln!(out, "verdict: {}", verdict(r, &review.json));
    let _ = writeln!(out, "{}\n", controllability_line(&review.json));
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
    let _ = writeln!(out, "\n{}", rotor_table(airframe, &review.json));
    let j = &review.json;
    let _ = writeln!(
        out,
        "double faults (two rotors losing effect at once): physically ambiguous pairs: {}; \
         algebraically (losses of either sign): {} of {} pairs",
        if j.double_fault_ambiguous_pairs.is_empty() { "none".into() } else { pairs(&j.double_fault_ambiguous_pairs) },
        j.double_fault_algebraic_pairs.len(),
        r.rotors * r.rotors.saturating_sub(1) / 2
    );
    for n in notes {
        let _ = writeln!(out, "\nnote: {n}");
    }
    out
}

fn verdict(r: &AssumptionReport, j: &ReviewJson) -> String {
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

fn controllability_line(j: &ReviewJson) -> String {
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

fn rotor_table(airframe: &Airframe, j: &ReviewJson) -> String {
    let n = airframe.rotor_count();
    let opt =
        |v: &Option<Vec<f64>>, i: usize, p: usize| v.as_ref().map_or("-".to_string(), |v| format!("{:.p$}", v[i]));
    let mut header =
        vec!["rotor", "position (m)", "spin", "separation", "nearest", "noise margin", "at hover: N m / N"]
            .into_iter()
            .map(String::from)
            .collect::<Vec<_>>();
    header.push("ACAI after loss".into());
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
            j.nearest_rotor.as_ref().map_or("-".into(), |v| v[i].to_string()),
            j.noise_margin.as_ref().map_or("-".into(), |v| format!("{:.3e}", v[i])),
            hover,
            opt(&j.acai_after_loss, i, 4),
        ];
        if j.alpha.is_some() {
            row.push(opt(&j.acai_with_alpha, i, 4));
        }
        rows.push(row);
    }
    let cols = rows[0].len();
    let widths: Vec<usize> = (0..cols).map(|c| rows.iter().map(|r| r[c].chars().count()).max().unwrap_or(0)).collect();
    let mut out = String::new();
    for (k, row) in rows.iter().enumerate() {
        let line: Vec<String> = row.iter().zip(&widths).map(|(x, w)| format!("{x:<w$}")).collect();
        let _ = writeln!(out, "{}", line.join("  ").trim_end());
        if k == 0 {
            let _ = writeln!(out, "{}", widths.iter().map(|w| "-".repeat(*w)).collect::<Vec<_>>().join("  "));
        }
    }
    let _ = write!(
        out,
        "separation = 1 - max cos^2 between fault directions (the exact-wrench confidence, {} needed); noise \
         margin = the smallest wrench error that flips the isolator, over the fault's own deficit (row-equilibrated); \
         at hover: that error for a loss at alpha = {NOISE_MARGIN_ALPHA}",
        j.min_confidence
    );
    let _ = n;
    out
}
