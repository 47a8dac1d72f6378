//! The airframe: rotors (position, thrust axis, spin, coefficients, speed limits),
//! mass and inertia, and the allocation matrix `A` of eq. (3) built from them.
//!
//! Every [`Airframe`] is validated on construction ([`Airframe::new`]); files
//! ([`file`](mod@file), [`px4`]) and presets ([`presets`]) all go through it, so the rest of
//! the crate can rely on finite coefficients, unit axes, positive limits and rotors
//! at distinct positions.

#[cfg(feature = "formats")]
pub mod file;
pub mod presets;
pub mod px4;

use nalgebra::{Matrix3, Vector3};
#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::allocation::AllocationMatrix;

/// Two rotors closer than this (m) count as being at the same 3-D position.
pub const SAME_POSITION_TOLERANCE_M: f64 = 1e-6;

/// Spin direction of a rotor seen from above (against the body z axis).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize, Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Spin {
    /// Counter-clockwise seen from above: the drag torque on the body is `+k_d` about
    /// body z for a vertical rotor (PX4 `CA_ROTORn_KM > 0`).
    Ccw,
    /// Clockwise seen from above (PX4 `CA_ROTORn_KM < 0`).
    Cw,
}

impl Spin {
    /// `s_i` in the column formula of [`Rotor::allocation_column`]: `+1` for ccw, `−1` for cw.
    pub fn sign(self) -> f64 {
        match self {
            Spin::Ccw => 1.0,
            Spin::Cw => -1.0,
        }
    }

    /// The word used in files and reports: `"ccw"` or `"cw"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Spin::Ccw => "ccw",
            Spin::Cw => "cw",
        }
    }
}

/// One rotor: where it is, where it pushes, how it spins, and its coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct Rotor {
    /// Position of the rotor hub in the body frame (FRD), m.
    pub position: Vector3<f64>,
    /// Unit thrust direction in the body frame; `(0, 0, −1)` (up) for a flat multirotor.
    pub axis: Vector3<f64>,
    /// Spin direction seen from above.
    pub spin: Spin,
    /// Thrust coefficient `k_t`: thrust = `k_t ω²`, N/(rad/s)².
    pub thrust_coefficient: f64,
    /// Drag-torque coefficient `k_d`: torque = `k_d ω²`, N·m/(rad/s)².
    pub torque_coefficient: f64,
    /// Lowest rotor speed, rad/s.
    pub min_speed: f64,
    /// Highest rotor speed, rad/s.
    pub max_speed: f64,
}

impl Rotor {
    /// Column `i` of the allocation matrix (rows τx, τy, τz, T; input `W_i = ω_i²`):
    ///
    /// $$ A_{:,i} = \begin{bmatrix} k_t\, r_i \times a_i - s_i k_d\, a_i \\ -k_t\, a_{i,z} \end{bmatrix} $$
    ///
    /// with `s_i = +1` for ccw. A vertical ccw rotor gives `+k_d` on τz, as in eq. (35).
    /// `T` is the thrust along body `−z`, the only force component of model (1).
    pub fn allocation_column(&self) -> [f64; 4] {
        let kt = self.thrust_coefficient;
        let kd = self.torque_coefficient;
        let s = self.spin.sign();
        let torque = self.position.cross(&self.axis) * kt - self.axis * (s * kd);
        [torque.x, torque.y, torque.z, -kt * self.axis.z]
    }
}

/// A validated airframe: a name, optional mass and inertia, and at least one rotor.
#[derive(Debug, Clone, PartialEq)]
pub struct Airframe {
    name: String,
    mass: Option<f64>,
    inertia: Option<Matrix3<f64>>,
    rotors: Vec<Rotor>,
}

/// Why an airframe could not be built or read. Every message names the origin
/// (file path or preset), the field (with the 1-based rotor number) and what was
/// expected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum AirframeError {
    /// The file could not be read.
    #[error("{origin}: cannot read the file: {message}")]
    Io {
        /// The path.
        origin: String,
        /// The operating system's message.
        message: String,
    },
    /// The file is not valid TOML (or not a PX4 parameter file).
    #[error("{origin}: not valid {format}: {message}")]
    Syntax {
        /// The path.
        origin: String,
        /// `TOML` or `PX4 parameters`.
        format: &'static str,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A field is missing, mistyped or out of range.
    #[error("{origin}: {field}: expected {expected}")]
    Field {
        /// The path or preset name.
        origin: String,
        /// The field, e.g. ``rotor 3 `position` `` or `` `mass` ``.
        field: String,
        /// What was expected, and what was found.
        expected: String,
    },
    /// Neither a preset name nor a readable file.
    #[error("`{name}` is neither a preset ({presets}) nor an existing file")]
    Unknown {
        /// What the user gave.
        name: String,
        /// The preset names, comma-separated.
        presets: String,
    },
}

impl AirframeError {
    /// A [`AirframeError::Field`] error.
    pub fn field(origin: &str, field: impl Into<String>, expected: impl Into<String>) -> Self {
        AirframeError::Field { origin: origin.to_string(), field: field.into(), expected: expected.into() }
    }
}

/// The field name of rotor `index` (0-based) in messages: ``rotor 3 `position` ``.
pub(crate) fn rotor_field(index: usize, key: &str) -> String {
    format!("rotor {} `{}`", index + 1, key)
}

impl Airframe {
    /// Validate and build an airframe. `origin` names where it came from (a path or a
    /// preset) for error messages.
    ///
    /// Checks: at least one rotor; every number finite; `k_t > 0`, `k_d ≥ 0`;
    /// `0 ≤ min_speed < max_speed`; axis of non-zero length (it is normalised here);
    /// no two rotors within [`SAME_POSITION_TOLERANCE_M`]; mass `> 0`; inertia
    /// symmetric positive definite.
    pub fn new(
        origin: &str,
        name: impl Into<String>,
        mass: Option<f64>,
        inertia: Option<Matrix3<f64>>,
        mut rotors: Vec<Rotor>,
    ) -> Result<Self, AirframeError> {
        let err = |field: String, expected: String| AirframeError::field(origin, field, expected);
        if rotors.is_empty() {
            return Err(err("`rotor`".into(), "at least one [[rotor]] table, found none".into()));
        }
        if let Some(m) = mass {
            if !(m.is_finite() && m > 0.0) {
                return Err(err("`mass`".into(), format!("a finite mass > 0 kg, got {m}")));
            }
        }
        if let Some(j) = inertia {
            check_inertia(&j).map_err(|e| err("`inertia`".into(), e))?;
        }
        for (i, r) in rotors.iter_mut().enumerate() {
            let f = |key: &str| rotor_field(i, key);
            if !r.position.iter().all(|x| x.is_finite()) {
                return Err(err(f("position"), format!("3 finite numbers (m), got {:?}", r.position.as_slice())));
            }
            if !r.axis.iter().all(|x| x.is_finite()) {
                return Err(err(f("axis"), format!("3 finite numbers, got {:?}", r.axis.as_slice())));
            }
            let len = r.axis.norm();
            if len < 1e-9 {
                return Err(err(f("axis"), "a direction of non-zero length, got the zero vector".into()));
            }
            r.axis /= len;
            let kt = r.thrust_coefficient;
            if !(kt.is_finite() && kt > 0.0) {
                return Err(err(f("thrust_coefficient"), format!("a finite number > 0 (N/(rad/s)^2), got {kt}")));
            }
            let kd = r.torque_coefficient;
            if !(kd.is_finite() && kd >= 0.0) {
                return Err(err(f("torque_coefficient"), format!("a finite number >= 0 (N m/(rad/s)^2), got {kd}")));
            }
            if !(r.min_speed.is_finite() && r.min_speed >= 0.0) {
                return Err(err(f("min_speed"), format!("a finite speed >= 0 rad/s, got {}", r.min_speed)));
            }
            if !(r.max_speed.is_finite() && r.max_speed > r.min_speed) {
                return Err(err(
                    f("max_speed"),
                    format!("a finite speed above min_speed = {} rad/s, got {}", r.min_speed, r.max_speed),
                ));
            }
        }
        for (i, r) in rotors.iter().enumerate() {
            // Finite inputs can still overflow in r × a (|r| near 1e308 m).
            if !r.allocation_column().iter().all(|x| x.is_finite()) {
                return Err(err(
                    rotor_field(i, "position"),
                    "a position whose torque k_t r x a is a finite number (a real airframe size)".into(),
                ));
            }
        }
        for i in 0..rotors.len() {
            for j in i + 1..rotors.len() {
                if (rotors[i].position - rotors[j].position).norm() < SAME_POSITION_TOLERANCE_M {
                    return Err(err(
                        rotor_field(j, "position"),
                        format!(
                            "a position distinct from rotor {}'s; both are at {:?}",
                            i + 1,
                            rotors[i].position.as_slice()
                        ),
                    ));
                }
            }
        }
        Ok(Airframe { name: name.into(), mass, inertia, rotors })
    }

    /// Name of the airframe.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Mass in kg, if given.
    pub fn mass(&self) -> Option<f64> {
        self.mass
    }

    /// Inertia tensor `M` (body frame, kg·m²), if given.
    pub fn inertia(&self) -> Option<Matrix3<f64>> {
        self.inertia
    }

    /// The rotors, in order (rotor 1 first).
    pub fn rotors(&self) -> &[Rotor] {
        &self.rotors
    }

    /// Number of rotors `n`.
    pub fn rotor_count(&self) -> usize {
        self.rotors.len()
    }

    /// The allocation matrix `A ∈ R^{4×n}` of eq. (3), column `i` from
    /// [`Rotor::allocation_column`].
    pub fn allocation_matrix(&self) -> AllocationMatrix {
        AllocationMatrix::from_columns(self.rotors.iter().map(Rotor::allocation_column))
    }

    /// A copy with mass, inertia and both rotor coefficients scaled by `factor`:
    /// the parameter mismatch of §4 (`factor = 0.8` for the controller's model).
    pub fn scaled(&self, factor: f64) -> Airframe {
        let mut out = self.clone();
        out.mass = self.mass.map(|m| m * factor);
        out.inertia = self.inertia.map(|j| j * factor);
        for r in &mut out.rotors {
            r.thrust_coefficient *= factor;
            r.torque_coefficient *= factor;
        }
        out
    }

    /// Load an airframe by preset name (see [`presets::NAMES`]) or from a file:
    /// `.toml` is the airframe format of the README; a PX4 airframe script or a
    /// QGroundControl `.params` file is read by [`px4`].
    pub fn load(name_or_path: &str) -> Result<Airframe, AirframeError> {
        if let Some(a) = presets::by_name(name_or_path) {
            return Ok(a);
        }
        let path = std::path::Path::new(name_or_path);
        if !path.exists() {
            return Err(AirframeError::Unknown { name: name_or_path.to_string(), presets: presets::NAMES.join(", ") });
        }
        if path.is_dir() {
            return Err(AirframeError::Io {
                origin: name_or_path.to_string(),
                message: "expected an airframe file (.toml or PX4 parameters), got a directory".into(),
            });
        }
        let text = std::fs::read_to_string(path)
            .map_err(|e| AirframeError::Io { origin: name_or_path.to_string(), message: e.to_string() })?;
        if path.extension().is_some_and(|e| e == "toml") {
            #[cfg(feature = "formats")]
            return file::from_toml_str(&text, name_or_path);
            #[cfg(not(feature = "formats"))]
            return Err(AirframeError::Syntax {
                origin: name_or_path.to_string(),
                format: "TOML",
                message: "reading TOML airframes needs rotor-ftc's `formats` feature".into(),
            });
        }
        px4::from_px4_str(&text, name_or_path)
    }
}

/// Inertia must be symmetric (to 1e-9 relative) and positive definite.
fn check_inertia(j: &Matrix3<f64>) -> Result<(), String> {
    if !j.iter().all(|x| x.is_finite()) {
        return Err(format!("finite numbers (kg m^2), got {:?}", j.as_slice()));
    }
    let scale = j.abs().max().max(f64::MIN_POSITIVE);
    if (j - j.transpose()).abs().max() > 1e-9 * scale {
        return Err("a symmetric 3x3 matrix (kg m^2)".into());
    }
    if j.cholesky().is_none() {
        return Err("a positive definite inertia (principal moments > 0 kg m^2)".into());
    }
    Ok(())
}
