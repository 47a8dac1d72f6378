//! Fault campaigns: every rotor × fault factor × onset × seed (× `--set` combination) of a
//! scenario, plus one fault-free run per seed and combination, each flown by the
//! fault-tolerant loop of Figure 1 (or without it), with the statistics a designer needs:
//! isolation accuracy, latency, α̂ error, false alarms per flight hour, wrong
//! declarations, survival with and without FTC.
//!
//! | file | what |
//! |---|---|
//! | [`grid`] | the run grid, its fixed order and deterministic shards; the argument forms |
//! | [`run`] | one run → one row (no files, no time series); the row's decision columns |
//! | [`stats`] | the statistics of a set of rows |
//! | [`parallel`] | runs on a rayon pool of a chosen size |
//! | [`files`] | `runs.csv` (append, flush, resume), the manifest, atomic writes (CSV, JSON) |
//! | [`report`] | `summary.json`, `report.md` and the SVG figures |
//!
//! [`grid`], [`run`] and [`stats`] use no file format, plot or thread pool, so that
//! [`files`], [`report`] and [`parallel`] can each be put behind a feature.

pub mod files;
pub mod grid;
pub mod parallel;
pub mod report;
pub mod run;
pub mod stats;

use thiserror::Error;

use crate::simulation::scenario::{Scenario, ScenarioError};
use grid::{Grid, GridError, RunSpec};
use run::{RunError, RunRow};

/// Why a campaign could not be planned.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum CampaignError {
    /// A scenario (with one of the `--set` combinations) is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A grid argument is invalid.
    #[error(transparent)]
    Grid(#[from] GridError),
    /// The runs cannot be built (e.g. the loop refuses the scenario).
    #[error("{settings}: {source}")]
    Build {
        /// The settings combination.
        settings: String,
        /// Why.
        source: RunError,
    },
    /// The arguments do not fit the scenario.
    #[error("`{argument}`: {message}")]
    Argument {
        /// The argument.
        argument: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// What to fly, in text form (as on the command line).
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignSpec {
    /// A built-in scenario or a file.
    pub scenario: String,
    /// `--set KEY=V1,V2…` sweeps: `(key, values)`.
    pub sweeps: Vec<(String, Vec<String>)>,
    /// `all` or `1,3`.
    pub rotors: String,
    /// `LIST` or `A:B:STEP`.
    pub alphas: String,
    /// `LIST` or `A:B:STEP`; `None`: the scenario's first fault time.
    pub onsets: Option<String>,
    /// `N` or `A:B`.
    pub seeds: String,
    /// Fly with the fault-tolerant loop (when the scenario enables it).
    pub ftc: bool,
}

/// A planned campaign: the scenario of every settings combination and the grid.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// One scenario per [`Grid::settings`] entry (overrides applied, validated).
    pub scenarios: Vec<Scenario>,
    /// The grid.
    pub grid: Grid,
    /// FTC on.
    pub ftc: bool,
}

impl Campaign {
    /// Plan `spec`: load and validate every settings combination's scenario (a bad
    /// `--set` fails here, before any run), read the grid arguments, check that the loop
    /// can be built for every combination.
    pub fn plan(spec: &CampaignSpec) -> Result<Campaign, CampaignError> {
        let settings = grid::combinations(&spec.sweeps);
        let mut scenarios = Vec::with_capacity(settings.len());
        for s in &settings {
            scenarios.push(Scenario::load_with_overrides(&spec.scenario, &s.overrides)?);
        }
        let first = &scenarios[0];
        let n = first.airframe.rotor_count();
        if let Some(s) = scenarios.iter().find(|s| s.airframe.rotor_count() != n) {
            return Err(CampaignError::Argument {
                argument: "--set",
                message: format!(
                    "every combination must have the same rotor count ({} has {}, the first {n})",
                    s.origin,
                    s.airframe.rotor_count()
                ),
            });
        }
        let rotors = grid::parse_rotors(&spec.rotors, n)?;
        let alphas = grid::parse_values("--alpha", &spec.alphas, 0.0, 1.0)?;
        let onsets = match &spec.onsets {
            Some(text) => grid::parse_values("--onset", text, 0.0, f64::MAX)?,
            None => match first.faults.first() {
                Some(f) => vec![f.time],
                None => {
                    return Err(CampaignError::Argument {
                        argument: "--onset",
                        message: format!("{} has no [[fault]] to take the onset from: give --onset", first.origin),
                    })
                }
            },
        };
        let shortest = scenarios.iter().map(|s| s.duration).fold(f64::INFINITY, f64::min);
        if let Some(&t) = onsets.iter().find(|&&t| t >= shortest) {
            return Err(CampaignError::Argument {
                argument: "--onset",
                message: format!("{t} s is not before the end of the flight ({shortest} s)"),
            });
        }
        let seeds = grid::parse_seeds(&spec.seeds)?;
        for (s, sc) in settings.iter().zip(&scenarios) {
            run::check_buildable(sc, spec.ftc)
                .map_err(|source| CampaignError::Build { settings: s.label.clone(), source })?;
        }
        Ok(Campaign { scenarios, grid: Grid { settings, seeds, rotors, alphas, onsets }, ftc: spec.ftc })
    }

    /// Fly one run of the grid.
    pub fn run(&self, spec: &RunSpec) -> Result<RunRow, RunError> {
        run::run_one(&self.scenarios[spec.settings], &self.grid.settings[spec.settings].label, spec, self.ftc)
    }

    /// Fly one run of the grid and keep its full record (time series, flight log).
    pub fn run_recorded(&self, spec: &RunSpec) -> Result<(RunRow, crate::simulation::record::Record), RunError> {
        let (row, record) = run::run_one_recorded(
            &self.scenarios[spec.settings],
            &self.grid.settings[spec.settings].label,
            spec,
            self.ftc,
            true,
        )?;
        match record {
            Some(r) => Ok((row, r)),
            None => Err(RunError::Stopped(format!(
                "run {} stopped before it could be recorded: {}",
                row.key(),
                row.failure
            ))),
        }
    }

    /// The key [`RunRow::key`] of the row `spec` will give, without flying it.
    pub fn key(&self, spec: &RunSpec) -> String {
        let base = &self.scenarios[spec.settings];
        let placeholder = RunRow {
            fault: spec.fault,
            seed: spec.seed,
            verdict: run::classify(spec.fault, &[], &[]),
            max_err_m: 0.0,
            rmse_after_m: 0.0,
            diverged: false,
            wall_s: 0.0,
            flight_s: 0.0,
            monitored_s: 0.0,
            ftc: self.ftc && base.ftc.enabled,
            scenario: base.name.clone(),
            settings: self.grid.settings[spec.settings].label.clone(),
            failure: String::new(),
        };
        placeholder.key()
    }
}
