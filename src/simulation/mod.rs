//! The closed-loop simulator of §4: plant eq. (1) ([`plant`]), motors ([`motors`]),
//! sensors with noise and delays ([`sensors`]), the geometric tracking controller
//! ([`controller`]), trajectories ([`trajectory`]), the loop with its fault-tolerance
//! hook ([`runner`]), recording ([`record`]), scenario files ([`scenario`]) and the
//! output files (`output` with the features `formats` and `plots`, `plots` with `plots`).

pub mod aero;
pub mod battery;
pub mod controller;
pub mod motors;
#[cfg(all(feature = "formats", feature = "plots"))]
#[cfg_attr(docsrs, doc(cfg(all(feature = "formats", feature = "plots"))))]
pub mod output;
pub mod plant;
#[cfg(feature = "plots")]
#[cfg_attr(docsrs, doc(cfg(feature = "plots")))]
pub mod plots;
pub mod record;
pub mod reduced_attitude;
pub mod runner;
pub mod scenario;
pub mod sensors;
pub mod trajectory;
pub mod ulog_log;
pub mod wind;
pub mod world;
