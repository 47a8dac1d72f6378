//! The fault-tolerant control loop of Figure 1 and the paper's two cases (§4).
//!
//! | file | what | paper |
//! |---|---|---|
//! | [`fault_loop`] | identifier → fault decision → isolator → `Â = A Λ̂` → controller, as the simulator's [`FaultTolerance`](crate::simulation::runner::FaultTolerance) hook | Figure 1, Remarks 4–5 |
//! | [`clipping`] | a gyro or accelerometer flat-topped at its range, recognised so that no decision is made from it | — |
//! | [`accuracy`] | the identifier's `χ̂` against the plant's true wrench on a flight (scaled by the mismatch, aligned to the sensor delays) | §3.1, eqs. 10–11 |
//! | `paper` (features `formats`, `plots`, `parallel`) | cases 1 and 2 with and without the loop, their metrics and the report | §4.1, §4.2, Figures 3–11 |

pub mod accuracy;
pub mod clipping;
pub mod fault_loop;
pub mod log_detector;
#[cfg(all(feature = "formats", feature = "plots", feature = "parallel"))]
#[cfg_attr(docsrs, doc(cfg(all(feature = "formats", feature = "plots", feature = "parallel"))))]
pub mod paper;

pub use crate::simulation::flight::Timing;
pub use fault_loop::{tuned_monitor_config, Alignment, FaultTolerantLoop, FtcError, LoopFailure, LoopSettings};
