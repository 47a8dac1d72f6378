//! `rotor-ftc simulate SCENARIO [--no-ftc] [--out DIR] [--force] [--detector glr|paper]
//! [--set KEY=VALUE]...`: run a scenario in closed loop and write `timeseries.csv`,
//! `flight_log.csv`, `summary.json` and the SVG plots (and `flight_log.ulg`, the flight log
//! as a PX4 ULog, when the scenario has a `[ulog]` table).
//!
//! Exit status 0 when the run completes, 1 when it diverged (the files are still
//! written, up to where it stopped), 2 for bad input. A scenario with `[ftc] enabled =
//! true` runs the fault-tolerant loop of Figure 1 ([`rotor_ftc::ftc`]) unless `--no-ftc`.
//!
//! The output folder is prepared before the run ([`rotor_ftc::files::OutputDir`]):
//! created, locked (a second run into it exits 2 naming the holder), refused if it
//! holds files rotor-ftc did not write (unless `--force`) or if an output is one of the
//! inputs. The CSV files are streamed to temporary files during the run and every file
//! is renamed into place at the end, so memory stays flat and an interrupted run leaves
//! the previous run's files intact.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use clap::Args;

use super::{scenario_args, CliError, CliResult};
use rotor_ftc::files::{Inputs, OutputDir};
use rotor_ftc::ftc::fault_loop::DetectorKind;
use rotor_ftc::ftc::FaultTolerantLoop;
use rotor_ftc::simulation::output::record::{self, RecordOptions, RunLabels, Summary};
use rotor_ftc::simulation::output::{self, StreamedFiles};
use rotor_ftc::simulation::runner::{FaultTolerance, NoFaultTolerance};
use rotor_ftc::simulation::scenario::Scenario;

/// Arguments of `rotor-ftc simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// A built-in scenario (paper-case1, paper-case2) or a path to a scenario file (.toml).
    pub scenario: String,
    /// Run the baseline controller alone (without the fault-tolerant loop).
    #[arg(long)]
    pub no_ftc: bool,
    /// Output directory (default `out/<scenario name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The fault decision: `glr` (the sequential detector on the gyro) or `paper` (the
    /// paper's identifier + Algorithm 1 + hold-time rule); default: the scenario's
    /// `[ftc] detector` (itself `glr` by default).
    #[arg(long, value_parser = ["paper", "glr"])]
    pub detector: Option<String>,
    /// Write into an output folder even if it holds files rotor-ftc did not write.
    #[arg(long)]
    pub force: bool,
    /// Override a scenario key, validated as in the file (`--set noise.velocity=0.04`).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// Run `simulate`.
pub fn run(args: &SimulateArgs) -> CliResult {
    let overrides = scenario_args::overrides(&args.set)?;
    let mut scenario = Scenario::load_with_overrides(&args.scenario, &overrides)?;
    if let Some(kind) = args.detector.as_deref().and_then(DetectorKind::from_name) {
        scenario.ftc.detector = kind;
    }
    // One step first: a scenario that cannot be flown leaves no folder or file.
    scenario.check_first_step()?;
    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&scenario.name));
    let mut dir = prepare_output(&out, &scenario_args::scenario_inputs(&args.scenario), args.force)?;
    let summary = if scenario.ftc.enabled && !args.no_ftc {
        let hook =
            FaultTolerantLoop::for_scenario(&scenario).map_err(|e| CliError(format!("{}: {e}", scenario.origin)))?;
        run_scenario(&scenario, hook, true, &mut dir)?
    } else {
        run_scenario(&scenario, NoFaultTolerance, false, &mut dir)?
    };
    Ok(exit_status(&scenario, &summary))
}

/// Prepare `out` for a run's files ([`OutputDir::prepare`]) and refuse now any output
/// that is one of `inputs`.
pub fn prepare_output(out: &Path, inputs: &[PathBuf], force: bool) -> Result<OutputDir, CliError> {
    let dir = OutputDir::prepare_for(out, "simulate", Inputs::new(inputs), force)?;
    dir.check_names(&output::RUN_FILES)?;
    Ok(dir)
}

/// Run `scenario` in closed loop with the fault-tolerance hook `ftc` (`ftc_on` labels the
/// summary), stream every output file into `dir`, and print a one-line report and the
/// paths. The place where the fault-tolerance loop plugs in: pass its
/// [`rotor_ftc::simulation::runner::FaultTolerance`] implementation instead of
/// `NoFaultTolerance`.
pub fn run_scenario<F: FaultTolerance>(
    scenario: &Scenario,
    ftc: F,
    ftc_on: bool,
    dir: &mut OutputDir,
) -> Result<Summary, CliError> {
    let mut sim = scenario.build(ftc)?;
    let options = RecordOptions {
        duration: scenario.duration,
        output_rate: scenario.output_rate,
        flight_log: true,
        alpha_window: 5.0,
    };
    let started = Instant::now();
    let mut last_print: Option<Instant> = None;
    let mut progress = |t: f64| {
        let now = Instant::now();
        if now - started < Duration::from_secs(1) || last_print.is_some_and(|l| now - l < Duration::from_millis(200)) {
            return;
        }
        last_print = Some(now);
        super::progress(&format!("simulate {}: t = {:6.2} / {:.2} s", scenario.name, t, scenario.duration));
    };
    let n = scenario.airframe.rotor_count();
    let mut files = StreamedFiles::create(dir, &record::timeseries_columns(n), Some(&record::flight_log_columns(n)))?;
    if let Some(rates) = scenario.ulog {
        let label = format!("rotor-ftc simulate: scenario {}, seed {}", scenario.name, scenario.seed);
        files = files.with_ulog(dir, &scenario.airframe, rates, scenario.seed, &label)?;
    }
    let labels = RunLabels { scenario: &scenario.name, ftc: ftc_on, seed: scenario.seed };
    let record = record::stream(&mut sim, &options, &labels, &mut files, &mut progress)
        .map_err(|e| CliError(format!("{}: {e}", dir.path().display())))?;
    if last_print.is_some() {
        super::end_progress();
    }
    let written = files.finish(dir, &record, scenario)?;
    let s = &record.summary;
    // Written after the files; a closed pipe (`| head`) is quiet, a full stdout an error.
    say!(
        "{}: {} steps, {:.2} s simulated in {:.3} s wall ({:.0} steps/s), position RMSE {:.3} m{}",
        scenario.name,
        s.steps,
        s.sim_time_s,
        s.wall_time_s,
        s.steps as f64 / s.wall_time_s.max(1e-12),
        s.pos_rmse_m,
        s.pos_rmse_after_fault_m.map(|e| format!(", after the fault {e:.3} m")).unwrap_or_default()
    );
    for p in &written {
        say!("wrote {}", p.display());
    }
    Ok(record.summary)
}

/// Exit status 1 (with a message) for a diverged run, 0 otherwise.
pub fn exit_status(scenario: &Scenario, s: &Summary) -> ExitCode {
    if let Some(t) = s.diverged_at_s {
        tell!(
            "{}: diverged at t = {t:.3} s (position error above 50 m or a non-finite state); the run stopped there",
            scenario.name
        );
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}
