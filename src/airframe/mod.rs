//! The airframe: rotors (position, thrust axis, spin, coefficients, speed limits),
//! mass and inertia, and the allocation matrix `A` of eq. (3) built from them.
//!
//! Every [`Airframe`] is validated on construction ([`Airframe::new`], or
//! [`Airframe::builder`]); files (`file`, feature `formats`; [`px4`]), presets ([`presets`]) and
//! [`Rotor::new`] all go through the same checks ([`validate_rotor`]), so a value refused
//! in a file is refused in code with the same message, and the rest of the crate can rely
//! on finite, bounded coefficients, unit axes, ordered speed limits and at most
//! [`MAX_ROTORS`] rotors.
//!
//! ## Limits (stated, checked at load)
//! * at most [`MAX_ROTORS`] = 64 rotors (PX4's own limit on `CA_ROTOR_COUNT`);
//! * position components at most [`MAX_POSITION_M`] = 1e4 m in magnitude;
//! * `0 < k_t ≤ MAX_COEFFICIENT`, `0 ≤ k_d ≤ MAX_COEFFICIENT` (1e6, SI); any normal or
//!   subnormal `k_t > 0` is accepted, and `check`'s verdicts do not depend on its scale
//!   (the checker works on a power-of-two rescaled copy, see [`crate::allocation`]);
//! * speeds at most [`MAX_SPEED_RAD_S`] = 1e6 rad/s; `max_speed` may be absent (geometry
//!   only: `check` needs no speeds; simulation and the controllability index do).
//!
//! Two rotors at the same position (a coaxial pair of a motor table without heights) are
//! accepted: [`Airframe::coincident_pairs`] lists them, and `check` notes them.

pub mod aero;
#[cfg(feature = "formats")]
#[cfg_attr(docsrs, doc(cfg(feature = "formats")))]
pub mod file;
pub mod motor_map;
pub mod presets;
pub mod px4;

use nalgebra::{Matrix3, Vector3};
#[cfg(feature = "serde")]
use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use aero::AeroCoefficients;

use crate::allocation::AllocationMatrix;

/// Two rotors closer than this (m) count as being at the same 3-D position.
pub const SAME_POSITION_TOLERANCE_M: f64 = 1e-6;
/// The most rotors an airframe may have (PX4's limit on `CA_ROTOR_COUNT`). The checker's
/// pair and triple loops are `O(n³)`; 20 000 rotors once took 6.3 GB and 45 s.
pub const MAX_ROTORS: usize = 64;
/// The largest magnitude of a rotor position component, m.
pub const MAX_POSITION_M: f64 = 1e4;
/// The largest thrust or drag-torque coefficient (N/(rad/s)² or N·m/(rad/s)²).
pub const MAX_COEFFICIENT: f64 = 1e6;
/// The largest rotor speed limit, rad/s.
pub const MAX_SPEED_RAD_S: f64 = 1e6;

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
#[non_exhaustive]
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
    /// Highest rotor speed, rad/s; `None` for a geometry-only airframe (simulation and the
    /// controllability index need it, `check`'s isolability does not).
    pub max_speed: Option<f64>,
}

/// A rotor field that breaks the rules of [`validate_rotor`]: which field and what was
/// expected (with the value found). Callers prefix the origin and the rotor number, as
/// [`AirframeError::Field`] does.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("`{field}`: expected {expected}")]
pub struct InvalidRotor {
    /// The field's key, as in a `[[rotor]]` table (`"thrust_coefficient"`, …).
    pub field: &'static str,
    /// What was expected, and the value found.
    pub expected: String,
}

/// Check (and normalise the axis of) one rotor: the rules of [`Airframe::new`], of a
/// `[[rotor]]` table and of [`Rotor::builder`].
pub fn validate_rotor(r: &mut Rotor) -> Result<(), InvalidRotor> {
    let invalid = |field: &'static str, expected: String| InvalidRotor { field, expected };
    let bounded = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite() && x.abs() <= MAX_POSITION_M);
    if !bounded(&r.position) {
        return Err(invalid(
            "position",
            format!("3 finite numbers (m) of magnitude at most {MAX_POSITION_M:e}, got {:?}", r.position.as_slice()),
        ));
    }
    if !r.axis.iter().all(|x| x.is_finite()) {
        return Err(invalid("axis", format!("3 finite numbers, got {:?}", r.axis.as_slice())));
    }
    // A direction: its scale does not matter, only that it is not the zero vector.
    // Scale by the largest component first (no overflow or underflow in the norm), so
    // [1e-200, 0, -1e-200] is the direction [1, 0, -1] / √2.
    let m = r.axis.amax();
    if m == 0.0 {
        return Err(invalid("axis", "a direction of non-zero length, got the zero vector".into()));
    }
    r.axis = (r.axis / m).normalize();
    let kt = r.thrust_coefficient;
    if !(kt.is_finite() && kt > 0.0 && kt <= MAX_COEFFICIENT) {
        return Err(invalid(
            "thrust_coefficient",
            format!("a finite number > 0 and <= {MAX_COEFFICIENT:e} (N/(rad/s)^2), got {kt}"),
        ));
    }
    let kd = r.torque_coefficient;
    if !(kd.is_finite() && (0.0..=MAX_COEFFICIENT).contains(&kd)) {
        return Err(invalid(
            "torque_coefficient",
            format!("a finite number >= 0 and <= {MAX_COEFFICIENT:e} (N m/(rad/s)^2), got {kd}"),
        ));
    }
    if !(r.min_speed.is_finite() && (0.0..=MAX_SPEED_RAD_S).contains(&r.min_speed)) {
        return Err(invalid(
            "min_speed",
            format!("a finite speed >= 0 and <= {MAX_SPEED_RAD_S:e} rad/s, got {}", r.min_speed),
        ));
    }
    if let Some(max) = r.max_speed {
        if !(max.is_finite() && max > r.min_speed && max <= MAX_SPEED_RAD_S) {
            return Err(invalid(
                "max_speed",
                format!("a finite speed above min_speed = {} rad/s and <= {MAX_SPEED_RAD_S:e}, got {max}", r.min_speed),
            ));
        }
    }
    Ok(())
}

impl Rotor {
    /// A validated rotor with speeds `[0, max_speed]` (`max_speed` absent: geometry only).
    /// The same checks, with the same messages, as a `[[rotor]]` table of a file
    /// ([`validate_rotor`]); the origin in messages is `Rotor::new`.
    pub fn new(
        position: Vector3<f64>,
        axis: Vector3<f64>,
        spin: Spin,
        thrust_coefficient: f64,
        torque_coefficient: f64,
        max_speed: Option<f64>,
    ) -> Result<Rotor, AirframeError> {
        Rotor { position, axis, spin, thrust_coefficient, torque_coefficient, min_speed: 0.0, max_speed }.validated()
    }

    /// A rotor by named fields, validated at [`RotorBuilder::build`] as
    /// [`Rotor::new`] is:
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use rotor_ftc::airframe::{Rotor, Spin};
    /// let rotor = Rotor::builder()
    ///     .position(Vector3::new(0.39, 0.225, 0.0))
    ///     .spin(Spin::Ccw)
    ///     .thrust_coefficient(6.5e-5)
    ///     .torque_coefficient(1.7e-6)
    ///     .max_speed(625.0)
    ///     .build()?;
    /// assert_eq!(rotor.axis, Vector3::new(0.0, 0.0, -1.0)); // thrust up unless told
    /// # Ok::<(), rotor_ftc::airframe::AirframeError>(())
    /// ```
    pub fn builder() -> RotorBuilder {
        RotorBuilder::default()
    }

    /// This rotor with the speed limits `[min_speed, max_speed]` rad/s, validated.
    pub fn with_speed_limits(mut self, min_speed: f64, max_speed: Option<f64>) -> Result<Rotor, AirframeError> {
        self.min_speed = min_speed;
        self.max_speed = max_speed;
        self.validated()
    }

    fn validated(mut self) -> Result<Rotor, AirframeError> {
        validate_rotor(&mut self)
            .map_err(|e| AirframeError::field("Rotor::new", format!("`{}`", e.field), e.expected))?;
        Ok(self)
    }

    /// Column `i` of the allocation matrix (rows τx, τy, τz, T; input `W_i = ω_i²`):
    ///
    /// ```math
    /// A_{:,i} = \begin{bmatrix} k_t\, r_i \times a_i - s_i k_d\, a_i \\ -k_t\, a_{i,z} \end{bmatrix}
    /// ```
    ///
    /// with `s_i = +1` for ccw. A vertical ccw rotor gives `+k_d` on τz, as in eq. (35).
    /// `T` is the thrust along body `−z`, the only force component of model (1): a
    /// tilted rotor's lateral force `k_t (a_x, a_y) ω²` is dropped by this 4-row model
    /// (its torque is kept). The design review (`isolation::review::DesignReview`) lists such rotors
    /// (`tilted_rotors`) with a note, and so does `rotor-ftc check`.
    pub fn allocation_column(&self) -> [f64; 4] {
        let kt = self.thrust_coefficient;
        let kd = self.torque_coefficient;
        let s = self.spin.sign();
        let torque = self.position.cross(&self.axis) * kt - self.axis * (s * kd);
        [torque.x, torque.y, torque.z, -kt * self.axis.z]
    }
}

/// Named fields of a [`Rotor`] ([`Rotor::builder`]). `position`, `spin`,
/// `thrust_coefficient` and `torque_coefficient` must be given; the axis defaults to
/// `(0, 0, −1)` (thrust up), the speeds to `[0, max_speed]` with no top speed (geometry
/// only) unless [`RotorBuilder::max_speed`] is set.
#[derive(Debug, Clone, Default)]
#[must_use]
pub struct RotorBuilder {
    position: Option<Vector3<f64>>,
    axis: Option<Vector3<f64>>,
    spin: Option<Spin>,
    thrust_coefficient: Option<f64>,
    torque_coefficient: Option<f64>,
    min_speed: f64,
    max_speed: Option<f64>,
}

impl RotorBuilder {
    /// The hub's position in the body frame (FRD), m.
    pub fn position(mut self, position: Vector3<f64>) -> Self {
        self.position = Some(position);
        self
    }

    /// The thrust direction in the body frame (normalised at build).
    pub fn axis(mut self, axis: Vector3<f64>) -> Self {
        self.axis = Some(axis);
        self
    }

    /// The spin direction seen from above.
    pub fn spin(mut self, spin: Spin) -> Self {
        self.spin = Some(spin);
        self
    }

    /// `k_t`: thrust = `k_t ω²`, N/(rad/s)².
    pub fn thrust_coefficient(mut self, k_t: f64) -> Self {
        self.thrust_coefficient = Some(k_t);
        self
    }

    /// `k_d`: drag torque = `k_d ω²`, N·m/(rad/s)².
    pub fn torque_coefficient(mut self, k_d: f64) -> Self {
        self.torque_coefficient = Some(k_d);
        self
    }

    /// The lowest rotor speed, rad/s (default 0).
    pub fn min_speed(mut self, min_speed: f64) -> Self {
        self.min_speed = min_speed;
        self
    }

    /// The highest rotor speed, rad/s (default none: geometry only).
    pub fn max_speed(mut self, max_speed: f64) -> Self {
        self.max_speed = Some(max_speed);
        self
    }

    /// The rotor, validated by [`validate_rotor`] (messages with the origin
    /// `Rotor::builder`); a required field not given is named.
    pub fn build(self) -> Result<Rotor, AirframeError> {
        let missing = |field: &str, what: &str| {
            AirframeError::field("Rotor::builder", format!("`{field}`"), format!("{what} (not given)"))
        };
        let mut rotor = Rotor {
            position: self.position.ok_or_else(|| missing("position", "3 finite numbers (m)"))?,
            axis: self.axis.unwrap_or_else(|| Vector3::new(0.0, 0.0, -1.0)),
            spin: self.spin.ok_or_else(|| missing("spin", "cw or ccw"))?,
            thrust_coefficient: self.thrust_coefficient.ok_or_else(|| missing("thrust_coefficient", "k_t > 0"))?,
            torque_coefficient: self.torque_coefficient.ok_or_else(|| missing("torque_coefficient", "k_d >= 0"))?,
            min_speed: self.min_speed,
            max_speed: self.max_speed,
        };
        validate_rotor(&mut rotor)
            .map_err(|e| AirframeError::field("Rotor::builder", format!("`{}`", e.field), e.expected))?;
        Ok(rotor)
    }
}

/// A validated airframe: a name, optional mass and inertia, at least one rotor, and its
/// aerodynamic coefficients ([`aero`]: given, or the defaults of its size and rotors).
#[derive(Debug, Clone, PartialEq)]
pub struct Airframe {
    name: String,
    mass: Option<f64>,
    inertia: Option<Matrix3<f64>>,
    rotors: Vec<Rotor>,
    aero: AeroCoefficients,
    motor_map: Option<motor_map::MotorMap>,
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
    /// The file needs a cargo feature of rotor-ftc that this build leaves off (a `.toml`
    /// airframe without `formats`): the file itself may be fine.
    #[error(
        "{origin}: reading {what} needs rotor-ftc's `{feature}` feature, which is off in this build \
         (enable it: rotor-ftc = {{ …, features = [\"{feature}\"] }})"
    )]
    FeatureOff {
        /// The path.
        origin: String,
        /// What the feature reads (`a TOML airframe`).
        what: &'static str,
        /// The feature's name (`formats`).
        feature: &'static str,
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
    /// Validate and build an airframe from its parts. `origin` names where it came from
    /// (a path or a preset) for error messages.
    ///
    /// Checks: 1 to [`MAX_ROTORS`] rotors, each passing [`validate_rotor`] (finite
    /// numbers within the limits of the module docs, `k_t > 0`, `k_d ≥ 0`,
    /// `0 ≤ min_speed < max_speed` when a top speed is given, an axis of non-zero length,
    /// normalised here); mass `> 0`; inertia symmetric positive definite. Rotors at the
    /// same position are allowed ([`Airframe::coincident_pairs`]). The aerodynamic
    /// coefficients are the defaults of [`AeroCoefficients::defaults_for`] these rotors;
    /// [`Airframe::with_aero`] replaces them.
    ///
    /// Deprecated: two leading strings are easy to swap. [`Airframe::builder`] names each
    /// part (`Airframe::builder(name).origin(origin).mass(m).rotors(rotors).build()`) and
    /// validates exactly as this does, with the same messages.
    #[deprecated(
        since = "0.2.0",
        note = "use `Airframe::builder(name)` (`.origin(..)`, `.mass(..)`, `.inertia(..)`, `.rotors(..)`, `.build()`): the same checks, each part named"
    )]
    pub fn new(
        origin: &str,
        name: impl Into<String>,
        mass: Option<f64>,
        inertia: Option<Matrix3<f64>>,
        rotors: Vec<Rotor>,
    ) -> Result<Self, AirframeError> {
        Self::validated(origin, name, mass, inertia, rotors)
    }

    /// The validation of [`AirframeBuilder::build`] (module docs; the checks of the
    /// deprecated [`Airframe::new`]), `origin` naming the source in messages.
    pub(crate) fn validated(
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
        if rotors.len() > MAX_ROTORS {
            return Err(err(
                "`rotor`".into(),
                format!("at most {MAX_ROTORS} [[rotor]] tables, found {}", rotors.len()),
            ));
        }
        for (i, r) in rotors.iter_mut().enumerate() {
            validate_rotor(r).map_err(|e| err(rotor_field(i, e.field), e.expected))?;
        }
        let aero = AeroCoefficients::defaults_for(&rotors);
        Ok(Airframe { name: name.into(), mass, inertia, rotors, aero, motor_map: None })
    }

    /// This airframe with the aerodynamic coefficients `aero`, checked by
    /// [`AeroCoefficients::check`] (the error names the field `` `aero.<key>` ``).
    pub fn with_aero(mut self, aero: AeroCoefficients) -> Result<Airframe, AirframeError> {
        self.aero = aero.validated(&self.name)?;
        Ok(self)
    }

    /// This airframe with the motor map `map` (the file's `[motor]` table,
    /// [`motor_map`]): its `outputs`, if given, must name one distinct channel (0-based,
    /// below 64) per rotor.
    pub fn with_motor_map(mut self, map: motor_map::MotorMap) -> Result<Airframe, AirframeError> {
        if let Some(outputs) = &map.outputs {
            let n = self.rotors.len();
            let distinct = outputs.iter().enumerate().all(|(k, c)| !outputs[..k].contains(c));
            if outputs.len() != n || !distinct || outputs.iter().any(|&c| c >= MAX_ROTORS) {
                return Err(AirframeError::field(
                    &self.name,
                    "`motor.outputs`",
                    format!(
                        "{n} distinct output channels from 1 to {MAX_ROTORS}, one per rotor, got {:?}",
                        outputs.iter().map(|c| c + 1).collect::<Vec<_>>()
                    ),
                ));
            }
        }
        self.motor_map = Some(map);
        Ok(self)
    }

    /// The motor map (`[motor]` table), if the airframe file has one.
    pub fn motor_map(&self) -> Option<&motor_map::MotorMap> {
        self.motor_map.as_ref()
    }

    /// The aerodynamic coefficients ([`aero`]): the airframe file's `[aero]` table, each key
    /// it leaves out from the law of [`AeroCoefficients::defaults_for`]. A mismatch copy
    /// ([`Airframe::scaled_parameters`]) and the simulated truth's drawn rotors keep them.
    pub fn aero(&self) -> AeroCoefficients {
        self.aero
    }

    /// The way to build an airframe in code, each part named:
    /// `Airframe::builder("hexarotor").mass(6.05).rotors(rotors).build()?`. `build()`
    /// validates exactly as the files and the deprecated [`Airframe::new`] do, with the
    /// same messages (the origin in them is [`AirframeBuilder::origin`], by default the
    /// name).
    ///
    /// Checks: 1 to [`MAX_ROTORS`] rotors, each passing [`validate_rotor`] (finite
    /// numbers within the limits of the module docs, `k_t > 0`, `k_d ≥ 0`,
    /// `0 ≤ min_speed < max_speed` when a top speed is given, an axis of non-zero length,
    /// normalised here); mass `> 0`; inertia symmetric positive definite. Rotors at the
    /// same position are allowed ([`Airframe::coincident_pairs`]). The aerodynamic
    /// coefficients are the defaults of [`AeroCoefficients::defaults_for`] these rotors
    /// unless [`AirframeBuilder::aero`] gives them.
    pub fn builder(name: impl Into<String>) -> AirframeBuilder {
        AirframeBuilder { name: name.into(), origin: None, mass: None, inertia: None, rotors: Vec::new(), aero: None }
    }

    /// 0-based pairs `[i, j]`, `i < j`, of rotors within [`SAME_POSITION_TOLERANCE_M`] of
    /// each other (coaxial pairs of a motor table that gives no heights).
    pub fn coincident_pairs(&self) -> Vec<[usize; 2]> {
        let r = &self.rotors;
        let mut out = Vec::new();
        for i in 0..r.len() {
            for j in i + 1..r.len() {
                if (r[i].position - r[j].position).norm() < SAME_POSITION_TOLERANCE_M {
                    out.push([i, j]);
                }
            }
        }
        out
    }

    /// Every rotor's `[min_speed², max_speed²]`, the range of its effect `W_i` (eq. 3), or an
    /// error naming the first rotor without a `max_speed` (simulation and the
    /// controllability index need it).
    pub fn effect_limits(&self) -> Result<Vec<[f64; 2]>, AirframeError> {
        self.rotors
            .iter()
            .enumerate()
            .map(|(i, r)| match r.max_speed {
                Some(max) => Ok([r.min_speed * r.min_speed, max * max]),
                None => Err(AirframeError::field(
                    &self.name,
                    rotor_field(i, "max_speed"),
                    "a top speed (rad/s), needed for the speed limits; it is missing",
                )),
            })
            .collect()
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
    ///
    /// # Panics
    /// If `factor` is not a finite number `> 0` (a negative mass is no airframe);
    /// [`Airframe::try_scaled_parameters`] returns an error instead.
    pub fn scaled(&self, factor: f64) -> Airframe {
        self.scaled_parameters(factor, factor, factor, factor)
    }

    /// A copy with each parameter scaled by its own factor: mass, inertia, every
    /// rotor's `k_t` and `k_d` (a non-uniform mismatch; [`Airframe::scaled`] is the
    /// uniform one).
    ///
    /// # Panics
    /// If a factor is not a finite number `> 0`; see [`Airframe::try_scaled_parameters`].
    pub fn scaled_parameters(
        &self,
        mass: f64,
        inertia: f64,
        thrust_coefficient: f64,
        torque_coefficient: f64,
    ) -> Airframe {
        match self.try_scaled_parameters(mass, inertia, thrust_coefficient, torque_coefficient) {
            Ok(a) => a,
            Err(e) => panic!("Airframe::scaled_parameters: {e}"),
        }
    }

    /// [`Airframe::scaled_parameters`], or [`AirframeError::Field`] naming the factor when
    /// one is not a finite number `> 0` or a scaled value is not finite, so the copy
    /// passes the same validation as the original.
    pub fn try_scaled_parameters(
        &self,
        mass: f64,
        inertia: f64,
        thrust_coefficient: f64,
        torque_coefficient: f64,
    ) -> Result<Airframe, AirframeError> {
        let factors = [
            ("mass", mass),
            ("inertia", inertia),
            ("thrust_coefficient", thrust_coefficient),
            ("torque_coefficient", torque_coefficient),
        ];
        for (name, f) in factors {
            if !(f.is_finite() && f > 0.0) {
                return Err(AirframeError::field(
                    &self.name,
                    format!("scale factor of `{name}`"),
                    format!("a finite number > 0, got {f}"),
                ));
            }
        }
        let out = self.scaled_unchecked(mass, inertia, thrust_coefficient, torque_coefficient);
        let finite = out.mass.is_none_or(f64::is_finite)
            && out.inertia.is_none_or(|j| j.iter().all(|x| x.is_finite()))
            && out.rotors.iter().all(|r| r.thrust_coefficient.is_finite() && r.torque_coefficient.is_finite());
        if !finite {
            return Err(AirframeError::field(
                &self.name,
                "scale factors",
                "scaled values that stay finite (an overflow)",
            ));
        }
        Ok(out)
    }

    fn scaled_unchecked(&self, mass: f64, inertia: f64, thrust_coefficient: f64, torque_coefficient: f64) -> Airframe {
        let mut out = self.clone();
        out.mass = self.mass.map(|m| m * mass);
        out.inertia = self.inertia.map(|j| j * inertia);
        for r in &mut out.rotors {
            r.thrust_coefficient *= thrust_coefficient;
            r.torque_coefficient *= torque_coefficient;
        }
        out
    }

    /// A copy with `rotors` in place of its rotors (the same number, already valid): the
    /// simulated truth's per-rotor coefficients and hub positions
    /// ([`crate::simulation::world::VehicleDraws::apply`]).
    pub(crate) fn with_rotors(&self, rotors: Vec<Rotor>) -> Airframe {
        Airframe { rotors, ..self.clone() }
    }

    /// Load an airframe by preset name (see [`presets::NAMES`]) or from a file:
    /// `.toml` is the airframe format of `docs/src/airframes.md`; a PX4 airframe script or a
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
        let text = crate::files::read_text(path, crate::files::MAX_TEXT_BYTES)
            .map_err(|e| AirframeError::Io { origin: name_or_path.to_string(), message: e.to_string() })?;
        if path.extension().is_some_and(|e| e == "toml") {
            #[cfg(feature = "formats")]
            return file::from_toml_str(&text, name_or_path);
            #[cfg(not(feature = "formats"))]
            return Err(AirframeError::FeatureOff {
                origin: name_or_path.to_string(),
                what: "a TOML airframe",
                feature: "formats",
            });
        }
        px4::from_px4_str(&text, name_or_path)
    }
}

/// Builds an [`Airframe`] step by step ([`Airframe::builder`]); [`AirframeBuilder::build`]
/// validates it.
#[derive(Debug, Clone)]
pub struct AirframeBuilder {
    name: String,
    origin: Option<String>,
    mass: Option<f64>,
    inertia: Option<Matrix3<f64>>,
    rotors: Vec<Rotor>,
    aero: Option<AeroCoefficients>,
}

impl AirframeBuilder {
    /// Where the airframe comes from (a path, a preset, a program's name), for error
    /// messages; default: the name.
    pub fn origin(mut self, origin: impl Into<String>) -> Self {
        self.origin = Some(origin.into());
        self
    }

    /// The mass, kg.
    pub fn mass(mut self, mass: f64) -> Self {
        self.mass = Some(mass);
        self
    }

    /// The inertia tensor, kg·m² (body frame).
    pub fn inertia(mut self, inertia: Matrix3<f64>) -> Self {
        self.inertia = Some(inertia);
        self
    }

    /// Append a rotor (it becomes the next rotor number).
    pub fn rotor(mut self, rotor: Rotor) -> Self {
        self.rotors.push(rotor);
        self
    }

    /// Append rotors, in order (each becomes the next rotor number).
    pub fn rotors(mut self, rotors: impl IntoIterator<Item = Rotor>) -> Self {
        self.rotors.extend(rotors);
        self
    }

    /// The aerodynamic coefficients (default: [`AeroCoefficients::defaults_for`] the rotors).
    pub fn aero(mut self, aero: AeroCoefficients) -> Self {
        self.aero = Some(aero);
        self
    }

    /// Validate and build (the checks of [`Airframe::builder`], messages naming the
    /// origin, by default the name; then [`Airframe::with_aero`] if coefficients were
    /// given).
    pub fn build(self) -> Result<Airframe, AirframeError> {
        let origin = self.origin.unwrap_or_else(|| self.name.clone());
        let a = Airframe::validated(&origin, self.name, self.mass, self.inertia, self.rotors)?;
        match self.aero {
            Some(c) => a.with_aero(c),
            None => Ok(a),
        }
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
