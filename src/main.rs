//! `rotor-ftc`: the command-line tool. See the README and the guide (`docs/src/`) for each subcommand.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use rotor_ftc_cli::{campaign, check, design, identify, import_px4, isolate, paper, simulate, CliResult};

#[path = "cli/mod.rs"]
mod rotor_ftc_cli;

/// Fault-tolerant control of multirotors with redundant actuators (Yu & Dong 2019).
#[derive(Debug, Parser)]
#[command(name = "rotor-ftc", version, about)]
pub(crate) struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Check an airframe's allocation matrix against the paper's assumptions; exit 0
    /// isolable, 1 valid but not isolable, 2 bad input.
    Check(check::CheckArgs),
    /// Search spin pattern, rotor tilt and reversible motors on a frame's arms for the best
    /// worst-case control after any single loss; exit 0 when the best design holds yaw
    /// after every single loss, 1 when none does, 2 bad input.
    Design(design::DesignArgs),
    /// Isolate a faulty rotor from the commanded effect and the identified wrench
    /// (Algorithm 1); exit 0 with the outcome, 2 bad input.
    Isolate(isolate::IsolateArgs),
    /// Identify thrust and torque from a flight log (H∞ identifier, §3.1) and, when the
    /// log has commanded speeds, declare faults; exit 0, 2 bad input.
    Identify(identify::IdentifyArgs),
    /// Run a scenario in closed loop (plant, motors, sensors, controller) and write the
    /// time series, flight log, summary and plots; exit 1 if the vehicle diverged.
    Simulate(simulate::SimulateArgs),
    /// Reproduce the paper's two cases with and without the fault-tolerant loop and
    /// write `report.md`, `report.json` and every run's outputs (default `out/paper`).
    Paper(paper::PaperArgs),
    /// Write the native TOML airframe file of a PX4 parameter set (geometry only);
    /// exit 0, 2 bad input.
    ImportPx4(import_px4::ImportPx4Args),
    /// Fly every rotor × fault factor × onset × seed of a scenario (plus fault-free runs),
    /// in parallel, resumable and shardable; write runs.csv and the report.
    Campaign(campaign::CampaignArgs),
    /// Merge campaign folders (shards, or campaigns with and without FTC) and write the report.
    CampaignReport(campaign::CampaignReportArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return parse_failure(&e),
    };
    let result: CliResult = match &cli.command {
        Command::Check(a) => check::run(a),
        Command::Design(a) => design::run(a),
        Command::Isolate(a) => isolate::run(a),
        Command::Identify(a) => identify::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Paper(a) => paper::run(a),
        Command::ImportPx4(a) => import_px4::run(a),
        Command::Campaign(a) => campaign::run(a),
        Command::CampaignReport(a) => campaign::run_report(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            rotor_ftc_cli::tell(&format!("error: {}\n", e.0));
            ExitCode::from(2)
        }
    }
}

/// What clap's `exit` would do, without its silent failures: `--help` and `--version`
/// printed to a stdout that cannot take them (`> /dev/full`) exit 2 with a message (a
/// closed pipe, `| head`, stays quiet), and a usage error shown on a full or closed
/// stderr keeps its exit status 2 instead of panicking.
fn parse_failure(e: &clap::Error) -> ExitCode {
    use clap::error::ErrorKind;
    use std::io::Write;
    let to_stdout = matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion);
    let printed = e.print().and_then(|()| if to_stdout { std::io::stdout().flush() } else { Ok(()) });
    match printed {
        Err(err) if to_stdout && err.kind() != std::io::ErrorKind::BrokenPipe => {
            rotor_ftc_cli::tell(&format!("error: stdout: cannot write the output: {err}\n"));
            ExitCode::from(2)
        }
        _ => ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(2)),
    }
}
