//! `rotor-ftc isolate AIRFRAME --commanded W1,...,Wn --wrench TX,TY,TZ,T [--json]`:
//! Algorithm 1 on one (commanded effect, identified wrench) pair.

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
            Ok(v) if v.is_finite() => Ok(v),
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
    let wrench = parse_list("wrench", &args.wrench, 4, "tau_x, tau_y, tau_z in N m and thrust in N")?;
    let wrench = [wrench[0], wrench[1], wrench[2], wrench[3]];
    let isolator = Isolator::new(&a)?;
    let mut out = isolator.new_result();
    isolator.isolate(&commanded, &wrench, &mut out)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&to_json(airframe.name(), &isolator, &commanded, &out))?);
    } else {
        print_table(airframe.name(), &isolator, &commanded, &out);
    }
    Ok(ExitCode::SUCCESS)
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
fn print_table(name: &str, iso: &Isolator, commanded: &[f64], out: &Isolation) {
    println!("airframe   {name} ({} rotors)", commanded.len());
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
    println!("outcome    {verdict}");
    println!(
        "confidence {:.4} (an exact-wrench fault of rotor {} would give {:.4})",
        out.confidence,
        out.best + 1,
        iso.separation(out.best)
    );
    println!("deficit    |A+(A W - chi)| = {:.6e}", out.deficit_norm);
    println!();
    println!(
        "{:>5} {:>14} {:>14} {:>12} {:>14} {:>10}",
        "rotor", "commanded W", "residual", "alpha_i", "effect W*", "factor"
    );
    for k in 0..commanded.len() {
        let mark = if k == out.best { "*" } else { " " };
        println!(
            "{:>4}{mark} {:>14.6e} {:>14.6e} {:>12.6} {:>14.6e} {:>10.6}",
            k + 1,
            commanded[k],
            out.residuals[k],
            out.alphas[k],
            out.effect[k],
            out.factors[k]
        );
    }
    println!("(* best hypothesis, eq. 31; effect W* = W^ + N nu* of eq. 33 for it; factor = W*/W)");
}
