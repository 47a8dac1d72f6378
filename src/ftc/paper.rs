//! The paper's two cases (§4), each with and without the fault-tolerant loop, their
//! metrics beside the paper's claims, and the report (`rotor-ftc paper`).
//!
//! | file | what |
//! |---|---|
//! | [`cases`] | the cases, a run with or without the loop, the oracle, the metrics of a run |
//! | [`report`] | the claims tables, the decisions side by side, the figures, `report.md`, `report.json` |
//!
//! Everything public in both is re-exported here (`rotor_ftc::ftc::paper::…`).

pub mod cases;
pub mod report;

pub use cases::*;
pub use report::*;
