//! The H∞ identifier of thrust and torque, §3.1 of the paper, eqs. (6)–(12).
//!
//! | file | what | paper |
//! |---|---|---|
//! | [`model`] | `a(y)`, `b(y)`: the dynamics linear in the wrench `χ = (τ, T)` | eqs. (6)–(7) |
//! | [`riccati`] | eq. (11) as `(Σ₁⁻¹, Σ₁⁻¹Σ₂, S)`: fast, structured, allocation-free | eqs. (11)–(12) |
//! | [`estimator`] | eq. (10), backward Euler, block elimination | eq. (10) |
//! | [`reference`](mod@reference) | eqs. (10)–(11) literally, 10×10 on faer: the tests' oracle | eqs. (10)–(11) |
//! | `log` (feature `formats`) | flight logs (CSV) in, wrench estimates out | — |
//!
//! The guarantee is eq. (9): for every disturbance, the `Q`-weighted `L₂` norm of the
//! wrench error is at most `γ` times that of the disturbances and initial errors,
//! as long as `Σ(t) ≻ 0`.

pub mod estimator;
#[cfg(feature = "formats")]
#[cfg_attr(docsrs, doc(cfg(feature = "formats")))]
pub mod log;
pub mod model;
#[cfg(feature = "formats")]
#[cfg_attr(docsrs, doc(cfg(feature = "formats")))]
pub mod px4_log;
pub mod reference;
pub mod riccati;
#[cfg(feature = "formats")]
#[cfg_attr(docsrs, doc(cfg(feature = "formats")))]
pub mod ulog;

use thiserror::Error;

pub use estimator::Identifier;
pub use model::{Regressor, RigidBodyModel, GRAVITY};
pub use riccati::{ChiWeight, RiccatiError, RiccatiParams, StructuredRiccati};

/// Why the identifier could not run.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum IdentificationError {
    /// Mass or inertia missing or invalid.
    #[error(transparent)]
    Model(#[from] model::ModelError),
    /// Bad tuning, a bad step, or `Σ` no longer positive definite.
    #[error(transparent)]
    Riccati(#[from] RiccatiError),
    /// A measurement had a NaN or infinite entry.
    #[error("identifier: non-finite measurement at t = {time:.6} s (expected finite rates, velocity and attitude)")]
    NonFiniteMeasurement {
        /// Identifier time, s.
        time: f64,
    },
    /// The backward-Euler system of eq. (10) was singular (it cannot be while `Σ ≻ 0`
    /// and the step is short; reported rather than producing NaN).
    #[error("estimator (10): the implicit step is singular at t = {time:.6} s")]
    SingularStep {
        /// Identifier time, s.
        time: f64,
    },
}
