//! What a run writes: [`record`] keeps the time series and the summary of a run (in
//! memory or streamed to a sink), `files` writes a run's folder (time series, flight
//! log, summary and plots; features `formats` and `plots`), `plots` draws the SVG
//! figures (feature `plots`), [`ulog_log`] the flight log as a PX4 ULog (`flight_log.ulg`;
//! its writer with `formats`).
//!
//! The items of `files` are re-exported here, where they stood before this folder.

#[cfg(all(feature = "formats", feature = "plots"))]
#[cfg_attr(docsrs, doc(cfg(all(feature = "formats", feature = "plots"))))]
pub mod files;
#[cfg(feature = "plots")]
#[cfg_attr(docsrs, doc(cfg(feature = "plots")))]
pub mod plots;
pub mod record;
#[cfg(all(feature = "formats", feature = "plots"))]
mod shortest;
pub mod ulog_log;

#[cfg(all(feature = "formats", feature = "plots"))]
pub use files::*;
