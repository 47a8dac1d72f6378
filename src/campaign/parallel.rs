//! Running a campaign's runs in parallel on a rayon pool of `jobs` threads. Each run is
//! single-threaded and independent; rows are handed to `sink` as runs finish (in no
//! fixed order; their content does not depend on it).

use rayon::prelude::*;
use thiserror::Error;

use super::grid::RunSpec;
use super::run::{RunError, RunRow};
use super::Campaign;
use crate::simulation::output::record::Record;

/// Why the parallel driver stopped.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ParallelError {
    /// The thread pool could not be built.
    #[error("cannot start {jobs} worker threads: {message}")]
    Pool {
        /// Requested threads.
        jobs: usize,
        /// The system's message.
        message: String,
    },
    /// A run could not be started.
    #[error(transparent)]
    Run(#[from] RunError),
    /// The sink refused a row (e.g. the file could not be written).
    #[error("{0}")]
    Sink(String),
}

/// Fly `pending` on `jobs` threads (at least 1), handing each row to `sink` as it
/// finishes; stops at the first error (runs already started finish first).
pub fn run_all(
    campaign: &Campaign,
    pending: &[RunSpec],
    jobs: usize,
    sink: &(dyn Fn(RunRow) -> Result<(), String> + Sync),
) -> Result<(), ParallelError> {
    drive(pending, jobs, &|spec| {
        let row = campaign.run(spec)?;
        sink(row).map_err(ParallelError::Sink)
    })
}

/// [`run_all`] with each run's full [`Record`] (for `--keep-runs`), handed to `sink`
/// with the row and the run.
pub fn run_all_recorded(
    campaign: &Campaign,
    pending: &[RunSpec],
    jobs: usize,
    sink: &(dyn Fn(RunRow, &RunSpec, Record) -> Result<(), String> + Sync),
) -> Result<(), ParallelError> {
    drive(pending, jobs, &|spec| {
        let (row, record) = campaign.run_recorded(spec)?;
        sink(row, spec, record).map_err(ParallelError::Sink)
    })
}

fn drive(
    pending: &[RunSpec],
    jobs: usize,
    each: &(dyn Fn(&RunSpec) -> Result<(), ParallelError> + Sync),
) -> Result<(), ParallelError> {
    let jobs = jobs.max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| ParallelError::Pool { jobs, message: e.to_string() })?;
    pool.install(|| pending.par_iter().with_max_len(1).try_for_each(each))
}

#[cfg(test)]
mod mutation_tests;
