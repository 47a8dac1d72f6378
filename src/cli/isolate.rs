//! `rotor-ftc isolate AIRFRAME --commanded W1,...,Wn --wrench TX,TY,TZ,T [--json]`:
//! Algorithm 1 on one (commanded effect, identified wrench) pair.
//!
//! Inputs are refused (exit 2) when an entry is not a finite number, when a commanded
//! effect is negative (it is a squared speed), or when a nonzero entry's magnitude is
//! outside `[1e-100, 1e100]` ([`MIN_MAGNITUDE`], [`MAX_MAGNITUDE`]): beyond those the
//! sums of squares in eqs. (29)–(31) overflow or underflow. An answer with a
//! non-finite number in it is never printed (exit 2 naming the overflow).

use std::process::ExitCode;

use clap::Args;
use serde_json::json;

use super::{CliError, CliResult};
use rotor_ftc::airframe::Airframe;
use rotor_ftc::isolation::{Isolation, Isolator, Outcome};

/// Arguments of `rotor-ftc isolate`.
#[derive(Debug, Args)]
pub struct IsolateArgs {
    /// A preset name (paper-hexarotor, paper-octorotor, x8-octorotor) or a path to an
    /// airframe file (.toml, or PX4 parameters).
    pub airframe: String,
    /// Commanded actuator effects W̄ after saturation, one per rotor, comma-separated, in
    /// the units of the allocation matrix's columns (squared rotor speed, rad²/s²).
    #[arg(long, allow_hyphen_values = true, value_name = "W1,...,Wn")]
    pub commanded: String,
    /// The identified wrench χ̂: roll, pitch, yaw torque (N·m, body FRD) and thrust (N).
    #[arg(long, allow_hyphen_values = true, value_name = "TX,TY,TZ,T")]
    pub wrench: String,
    /// Print one JSON object instead of the table.
    #[arg(long)]
    pub json: bool,
}

/// Smallest magnitude of a nonzero entry (its square must be a normal number).
pub const MIN_MAGNITUDE: f64 = 1e-100;
/// Largest magnitude of an entry (its square, times the allocation's entries, must stay finite).
pub const MAX_MAGNITUDE: f64 = 1e100;

/// Parse a comma-separated list of `expected` finite numbers given to `--option`.
fn parse_list(option: &str, text: &str, expected: usize, what: &str) -> Result<Vec<f64>, CliError> {
    let entries: Vec<&str> = text.split(',').map(str::trim).collect();
    if entries.len() != expected {
        return Err(CliError(format!(
            "--{option}: expected {expected} comma-separated numbers ({what}), got {}",
            entries.len()
        )));
    }
    entries
        .iter()
        .enumerate()
        .map(|(k, e)| match e.parse::<f64>() {
            Ok(v) if v.is_finite() && v != 0.0 && !(MIN_MAGNITUDE..=MAX_MAGNITUDE).contains(&v.abs()) => {
                Err(CliError(format!(
                    "--{option}: entry {} is {v:e}, expected 0 or a magnitude from {MIN_MAGNITUDE:e} to {MAX_MAGNITUDE:e} \
                     (beyond them the isolator's sums of squares {})",
                    k + 1,
                    if v.abs() > MAX_MAGNITUDE { "overflow" } else { "underflow" }
                )))
            }
            Ok(v) if v.is_finite() => Ok(v),
            Ok(_) if !e.to_ascii_lowercase().contains("inf") && !e.to_ascii_lowercase().contains("nan") => {
                Err(CliError(format!("--{option}: entry {} is '{e}', which overflows: expected a finite number", k + 1)))
            }
            Ok(v) => Err(CliError(format!("--{option}: entry {} is {v}, expected a finite number", k + 1))),
            Err(_) => Err(CliError(format!("--{option}: entry {} is '{e}', expected a number", k + 1))),
        })
        .collect()
}

/// Run `isolate`: exit 0 whatever the outcome (it is reported), 2 on bad input.
pub fn run(args: &IsolateArgs) -> CliResult {
    let airframe = Airframe::load(&args.airframe)?;
    let a = airframe.allocation_matrix();
    let n = a.rotor_count();
    let commanded = parse_list("commanded", &args.commanded, n, &format!("one per rotor of {}", airframe.name()))?;
    if let Some((k, w)) = commanded.iter().enumerate().find(|(_, w)| **w < 0.0) {
        return Err(CliError(format!(
            "--commanded: entry {} is {w}, expected an effect >= 0 (a squared rotor speed, rad^2/s^2)",
            k + 1
        )));
    }
    let wrench = parse_list("wrench", &args.wrench, 4, "tau_x, tau_y, tau_z in N m and thrust in N")?;
    let wrench = [wrench[0], wrench[1], wrench[2], wrench[3]];
    let isolator = Isolator::new(&a)?;
    let mut out = isolator.new_result();
    isolator.isolate(&commanded, &wrench, &mut out)?;
    check_finite(&out)?;
    if args.json {
        say!("{}", serde_json::to_string_pretty(&to_json(airframe.name(), &isolator, &commanded, &out))?);
    } else {
        print_table(airframe.name(), &isolator, &commanded, &out)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Refuse an answer with a non-finite number in it (the inputs overflowed on the way).
fn check_finite(out: &Isolation) -> Result<(), CliError> {
    let alpha = match out.outcome {
        Outcome::Isolated { alpha, .. } => alpha,
        _ => 0.0,
    };
    let vectors: [(&str, &[f64]); 5] = [
        ("residuals", &out.residuals),
        ("alphas", &out.alphas),
        ("effect", &out.effect),
        ("factors", &out.factors),
        ("deficit", &out.deficit),
    ];
    let scalars = [("confidence", out.confidence), ("deficit_norm", out.deficit_norm), ("alpha", alpha)];
    let bad = vectors
        .iter()
        .find_map(|(name, v)| v.iter().find(|x| !x.is_finite()).map(|x| (*name, *x)))
        .or_else(|| scalars.iter().find(|(_, x)| !x.is_finite()).copied());
    match bad {
        Some((name, value)) => Err(CliError(format!(
            "the isolator's {name} came out {value}: the commanded effects and the wrench overflow together \
             (their products with the allocation matrix are too large); give values in the airframe's units"
        ))),
        None => Ok(()),
    }
}

fn outcome_name(o: &Outcome) -> &'static str {
    match o {
        Outcome::Healthy => "healthy",
        Outcome::Isolated { .. } => "isolated",
        Outcome::NotIdentifiable { .. } => "not_identifiable",
        Outcome::Ambiguous { .. } => "ambiguous",
    }
}

/// The JSON answer; rotors are 1-based.
fn to_json(name: &str, iso: &Isolator, commanded: &[f64], out: &Isolation) -> serde_json::Value {
    let (rotor, alpha, candidates) = match out.outcome {
        Outcome::Isolated { rotor, alpha } => (Some(rotor + 1), Some(alpha), vec![rotor + 1]),
        Outcome::NotIdentifiable { rotor, .. } => (Some(rotor + 1), None, vec![rotor + 1]),
        Outcome::Ambiguous { rotors, .. } => (None, None, vec![rotors[0] + 1, rotors[1] + 1]),
        Outcome::Healthy => (None, None, vec![]),
    };
    json!({
        "airframe": name,
        "outcome": outcome_name(&out.outcome),
        "rotor": rotor,
        "alpha": alpha,
        "candidates": candidates,
        "confidence": out.confidence,
        "separation": iso.separation(out.best),
        "best": out.best + 1,
        "runner_up": out.runner_up + 1,
        "commanded": commanded,
        "residuals": out.residuals,
        "alphas": out.alphas,
        "effect": out.effect,
        "factors": out.factors,
        "deficit_norm": out.deficit_norm,
    })
}

#[allow(clippy::needless_range_loop)] // one row per rotor index k across five vectors
fn print_table(name: &str, iso: &Isolator, commanded: &[f64], out: &Isolation) -> Result<(), CliError> {
    say!("airframe   {name} ({} rotors)", commanded.len());
    let verdict = match out.outcome {
        Outcome::Healthy => "healthy: the identified wrench is the commanded one".to_string(),
        Outcome::Isolated { rotor, alpha } => format!("isolated: rotor {}, alpha = {alpha:.6}", rotor + 1),
        Outcome::NotIdentifiable { rotor, commanded } => {
            format!("not identifiable: the deficit points at rotor {}, commanded only {commanded:.6e}", rotor + 1)
        }
        Outcome::Ambiguous { rotors, .. } => {
            format!("ambiguous: rotors {} and {} explain the deficit equally well", rotors[0] + 1, rotors[1] + 1)
        }
    };
    say!("outcome    {verdict}");
    say!(
        "confidence {:.4} (an exact-wrench fault of rotor {} would give {:.4})",
        out.confidence,
        out.best + 1,
        iso.separation(out.best)
    );
    say!("deficit    |A+(A W - chi)| = {:.6e}", out.deficit_norm);
    say!("");
    say!(
        "{:>5} {:>14} {:>14} {:>12} {:>14} {:>10}",
        "rotor",
        "commanded W",
        "residual",
        "alpha_i",
        "effect W*",
        "factor"
    );
    for k in 0..commanded.len() {
        let mark = if k == out.best { "*" } else { " " };
        say!(
            "{:>4}{mark} {:>14.6e} {:>14.6e} {:>12.6} {:>14.6e} {:>10.6}",
            k + 1,
            commanded[k],
            out.residuals[k],
            out.alphas[k],
            out.effect[k],
            out.factors[k]
        );
    }
    say!("(* best hypothesis, eq. 31; effect W* = W^ + N nu* of eq. 33 for it; factor = W*/W)");
    Ok(())
}
