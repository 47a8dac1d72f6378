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

use crate::simulation::scenario::{override_value, Scenario, ScenarioError};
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

/// The scenario keys a campaign sets itself, run by run: a `--set` of them would label
/// groups with values no run used.
pub const GRID_KEYS: [(&str, &str); 2] = [("seed", "--seeds A:B"), ("fault", "--rotors, --alpha and --onset")];

/// Refuse sweeps that would fly a run twice or label it wrongly: a key given twice, a
/// value given twice for one key (compared as TOML values: `12` and ` 12` are one), or
/// a key the grid sets itself ([`GRID_KEYS`]).
pub fn check_sweeps(sweeps: &[(String, Vec<String>)]) -> Result<(), CampaignError> {
    let refuse = |message: String| Err(CampaignError::Argument { argument: "--set", message });
    let mut keys = std::collections::HashSet::new();
    for (key, values) in sweeps {
        // `fault[1].alpha`, `fault[2].time` are parts of `fault`: the grid replaces every
        // run's faults, so such a key would be written into the settings column and ignored.
        let part_of = |k: &str| {
            key == k || key.strip_prefix(k).is_some_and(|rest| rest.starts_with('[') || rest.starts_with('.'))
        };
        if let Some((_, instead)) = GRID_KEYS.iter().find(|(k, _)| part_of(k)) {
            return refuse(format!("`{key}` is set by the campaign for every run: use {instead} instead"));
        }
        if !keys.insert(key.as_str()) {
            return refuse(format!("`{key}` is given twice: give its values once, `{key}=V1,V2`"));
        }
        let mut seen = std::collections::HashSet::new();
        for v in values {
            if !seen.insert(normalised_value(v)) {
                return refuse(format!(
                    "`{key}={}`: the value `{}` is given twice (each run would be flown twice)",
                    values.join(","),
                    v.trim()
                ));
            }
        }
    }
    Ok(())
}

/// A `--set` value as the override reads it ([`override_value`]: a TOML value, else the
/// text as a string), written out as TOML: `12` and ` 12` are one value, `x8` and `"x8"`
/// are one, `1` and `"1"` are two. A value the override refuses (a number out of range)
/// is its trimmed text; the scenario's load reports it.
/// Numbers compare as numbers, inside arrays and tables too: `1` and `1.0`, `0` and
/// `-0.0`, `[0, 0, -5]` and `[0.0, 0.0, -5.0]` are one value (a float field reads both
/// alike; an integer field refuses the float, so nothing is lost by merging them).
fn normalised_value(v: &str) -> String {
    match override_value(v) {
        Ok(x) => numbers_as_numbers(x).to_string(),
        Err(_) => v.trim().to_string(),
    }
}

/// `value` with every float that is a whole number within `i64` written as that integer
/// (and `-0.0` as `0`), so that equal numbers give equal text.
fn numbers_as_numbers(value: toml::Value) -> toml::Value {
    use toml::Value;
    match value {
        // 2^63: every float below it in magnitude that is whole converts exactly.
        Value::Float(f) if f.fract() == 0.0 && f.abs() < 9.223_372_036_854_775_808e18 => Value::Integer(f as i64),
        Value::Array(a) => Value::Array(a.into_iter().map(numbers_as_numbers).collect()),
        Value::Table(t) => Value::Table(t.into_iter().map(|(k, v)| (k, numbers_as_numbers(v))).collect()),
        other => other,
    }
}

impl Campaign {
    /// Plan `spec`: load and validate every settings combination's scenario (a bad
    /// `--set` fails here, before any run), read the grid arguments, check that the loop
    /// can be built for every combination.
    pub fn plan(spec: &CampaignSpec) -> Result<Campaign, CampaignError> {
        check_sweeps(&spec.sweeps)?;
        // The grid's counts first, so an oversized grid is refused before any scenario
        // is loaded or any run list allocated.
        let alphas = grid::parse_values("--alpha", &spec.alphas, 0.0, 1.0)?;
        let explicit_onsets = match &spec.onsets {
            Some(text) => Some(grid::parse_values("--onset", text, 0.0, f64::MAX)?),
            None => None,
        };
        let seeds = grid::parse_seeds(&spec.seeds)?;
        let combinations =
            spec.sweeps.iter().try_fold(1usize, |n, (_, v)| n.checked_mul(v.len())).unwrap_or(usize::MAX);
        let onset_count = explicit_onsets.as_ref().map_or(1, Vec::len);
        // With one rotor, a lower bound: the exact count is checked below, once the
        // airframe is known.
        grid::check_size(combinations, seeds.len(), 1, alphas.len(), onset_count)?;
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
        let onsets = match explicit_onsets {
            Some(onsets) => onsets,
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
        grid::check_size(settings.len(), seeds.len(), rotors.len(), alphas.len(), onsets.len())?;
        let shortest = scenarios.iter().map(|s| s.duration).fold(f64::INFINITY, f64::min);
        if let Some(&t) = onsets.iter().find(|&&t| t >= shortest) {
            return Err(CampaignError::Argument {
                argument: "--onset",
                message: format!(
                    "{} s is not before the end of the flight ({} s)",
                    crate::text::number(t),
                    crate::text::number(shortest)
                ),
            });
        }
        // A loss of interest before the loop's start is never declared (the decision needs
        // the healthy vehicle first): such an onset would only add misses. A smaller loss
        // (a rotor weak from take-off) is a nuisance to fly with, and is flown.
        let of_interest = alphas.iter().any(|&a| crate::isolation::detector::is_loss_of_interest(a));
        if spec.ftc && of_interest {
            for sc in scenarios.iter().filter(|s| s.ftc.enabled) {
                if let Some(&t) = onsets.iter().find(|&&t| t < sc.ftc.start_time) {
                    return Err(CampaignError::Argument {
                        argument: "--onset",
                        message: format!(
                            "{} s is before `ftc.start_time` = {} s of {}: the fault decision starts then and a loss \
                             of 0.1 or more already there is never declared (give onsets at or after it, factors \
                             above 0.9 only, or --no-ftc)",
                            grid::shown(t),
                            grid::shown(sc.ftc.start_time),
                            sc.origin
                        ),
                    });
                }
            }
        }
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
    pub fn run_recorded(
        &self,
        spec: &RunSpec,
    ) -> Result<(RunRow, crate::simulation::output::record::Record), RunError> {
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

#[cfg(test)]
mod mutation_tests;
