//! `rotor-ftc check AIRFRAME [--json]`: the assumption checker on an airframe.

use std::process::ExitCode;

use clap::Args;

use super::CliResult;
use rotor_ftc::airframe::Airframe;
use rotor_ftc::allocation::assumptions;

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
    let mut value = serde_json::to_value(&report)?;
    value["name"] = serde_json::Value::String(airframe.name().to_string());
    if args.json {
        println!("{}", serde_json::to_string_pretty(&value)?);
    } else {
        println!("{}", serde_json::to_string_pretty(&value)?);
    }
    Ok(if report.isolable { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
