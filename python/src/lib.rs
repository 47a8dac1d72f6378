//! `rotor_ftc._core`: the Python bindings of rotor-ftc (PyO3, abi3). The Python package
//! `rotor_ftc` re-exports everything here with its docstrings and type stubs; see
//! `docs/src/python.md`.
//!
//! Conventions at this boundary: rotors are numbered 1..n, as on the command line and
//! in every file (the library's indices are 0-based); arrays are numpy `float64`; every
//! failure is a `RotorFtcError` (a `ValueError`) subclass naming the cause, and a panic
//! inside the library is caught ([`guard`]) and raised as `InternalError`, never
//! unwound across the boundary.

use std::io::Cursor;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::Mutex;

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};

use rotor_ftc::airframe::{file as airframe_file, presets, Airframe};
use rotor_ftc::campaign::grid::RunSpec;
use rotor_ftc::campaign::{files as campaign_files, parallel, Campaign, CampaignSpec};
use rotor_ftc::design::{self, DesignError, DesignSpace, SpinSearch, TiltAxes, TiltPattern};
use rotor_ftc::ftc::log_detector::{LogDetector, LogDetectorError};
use rotor_ftc::ftc::{FaultTolerantLoop, FtcError};
use rotor_ftc::identification::log::{LogReader, Row};
use rotor_ftc::identification::px4_log::{read_px4_log, Px4Flight};
use rotor_ftc::identification::ulog;
use rotor_ftc::identification::{Identifier, RiccatiParams};
use rotor_ftc::isolation::detector::{
    DetectorConfig, DetectorError as LibDetectorError, DetectorEvent, SequentialDetector, MAX_DECISION_STEP,
};
use rotor_ftc::isolation::monitor::Declaration;
use rotor_ftc::isolation::review::DesignReview;
use rotor_ftc::isolation::{Isolation, Isolator, Outcome};
use rotor_ftc::nalgebra::Vector3;
use rotor_ftc::simulation::output::record::{self, RecordOptions, RunLabels};
use rotor_ftc::simulation::runner::NoFaultTolerance;
use rotor_ftc::simulation::scenario::Scenario;

create_exception!(
    rotor_ftc,
    RotorFtcError,
    PyValueError,
    "Every error of rotor_ftc: a bad input, named with what was expected."
);
create_exception!(
    rotor_ftc,
    AirframeError,
    RotorFtcError,
    "An airframe could not be read or built (preset, file, dict)."
);
create_exception!(rotor_ftc, InputError, RotorFtcError, "An argument has the wrong shape, length, type or value.");
create_exception!(rotor_ftc, SettingsError, RotorFtcError, "A setting is unknown or out of range.");
create_exception!(
    rotor_ftc,
    IsolationError,
    RotorFtcError,
    "The isolator (Algorithm 1) refused the airframe or the data."
);
create_exception!(rotor_ftc, DetectorError, RotorFtcError, "The sequential detector refused a row or its settings.");
create_exception!(rotor_ftc, LogError, RotorFtcError, "A flight log (CSV or dict of arrays) is malformed.");
create_exception!(rotor_ftc, IdentificationError, RotorFtcError, "The H-infinity identifier could not go on.");
create_exception!(rotor_ftc, ScenarioError, RotorFtcError, "A scenario (or one of its `set` overrides) is bad.");
create_exception!(rotor_ftc, SimulationError, RotorFtcError, "A simulation could not be built or run.");
create_exception!(rotor_ftc, CampaignError, RotorFtcError, "A campaign could not be planned or flown.");
create_exception!(rotor_ftc, InternalError, RotorFtcError, "A bug in rotor-ftc (a caught panic): please report it.");
create_exception!(
    rotor_ftc,
    RateWarning,
    pyo3::exceptions::PyUserWarning,
    "Rows farther apart than the detector's decision uses (15 ms: rows of 100 Hz to 1 kHz)."
);

/// A library message in Python's words: the command line's flags (`--set`, `--alpha`,
/// `--seeds A:B`, `--min-loss`) become the argument names (`set`, `alpha`, `seeds A:B`,
/// `min_loss`).
fn pythonic(message: impl std::fmt::Display) -> String {
    let text = message.to_string();
    let mut out = String::with_capacity(text.len());
    let mut chars = text.chars().peekable();
    let mut previous = ' ';
    while let Some(c) = chars.next() {
        let flag_start = c == '-'
            && matches!(previous, ' ' | '`' | '(' | '"' | '\'')
            && chars.peek() == Some(&'-')
            && chars.clone().nth(1).is_some_and(|x| x.is_ascii_lowercase());
        if flag_start {
            chars.next();
            while let Some(&x) = chars.peek() {
                if x.is_ascii_lowercase() || x.is_ascii_digit() {
                    out.push(x);
                } else if x == '-' && chars.clone().nth(1).is_some_and(|y| y.is_ascii_lowercase()) {
                    out.push('_');
                } else {
                    break;
                }
                chars.next();
            }
            previous = 'a';
            continue;
        }
        out.push(c);
        previous = c;
    }
    out
}

/// Raise `E` with `message` in Python's words ([`pythonic`]).
fn py_err<E: pyo3::type_object::PyTypeInfo>(message: impl std::fmt::Display) -> PyErr {
    PyErr::new::<E, _>(pythonic(message))
}

/// Raise `E` with `message`.
fn err<E: pyo3::type_object::PyTypeInfo>(message: impl std::fmt::Display) -> PyErr {
    PyErr::new::<E, _>(message.to_string())
}

/// Run `f`, turning a panic into `InternalError` (a panic never unwinds into Python).
fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(err::<InternalError>(format!("internal error (a bug in rotor-ftc): {what}")))
        }
    }
}

/// A JSON text as Python objects (`json.loads`), so that a dict equals the CLI's JSON.
fn from_json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A Python value (dict with string keys, list or tuple, str, bool, int, float, numpy
/// scalar) as a TOML value, number for number (no text in between: exact).
fn to_toml(value: &Bound<'_, PyAny>, what: &str) -> PyResult<toml::Value> {
    if let Ok(d) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in d.iter() {
            let key: String =
                k.extract().map_err(|_| err::<InputError>(format!("{what}: expected string keys, got {k}")))?;
            let inner = to_toml(&v, &format!("{what}.{key}"))?;
            table.insert(key, inner);
        }
        return Ok(toml::Value::Table(table));
    }
    if let Ok(s) = value.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_string()));
    }
    if let Ok(b) = value.cast::<pyo3::types::PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if let Ok(i) = value.cast::<pyo3::types::PyInt>() {
        let i: i64 = i.extract().map_err(|_| err::<InputError>(format!("{what}: integer {value} out of range")))?;
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(x) = value.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    if let Ok(items) = value.try_iter() {
        let mut array = Vec::new();
        for (k, item) in items.enumerate() {
            array.push(to_toml(&item?, &format!("{what}[{k}]"))?);
        }
        return Ok(toml::Value::Array(array));
    }
    Err(err::<InputError>(format!("{what}: expected a dict, list, string, bool or number, got {value}")))
}

/// A 1-D float array from a numpy array or any sequence of numbers.
fn vector(value: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = value.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().to_vec());
    }
    value.extract::<Vec<f64>>().map_err(|_| err::<InputError>(format!("{what}: expected a 1-D array of numbers")))
}

/// A 2-D float array with `columns` columns (`None`: any), from numpy or nested sequences.
fn matrix(value: &Bound<'_, PyAny>, what: &str, columns: Option<usize>) -> PyResult<Array2<f64>> {
    let a: Array2<f64> = if let Ok(a) = value.extract::<PyReadonlyArray2<'_, f64>>() {
        a.as_array().to_owned()
    } else {
        let np = value.py().import("numpy")?;
        let converted = np
            .call_method1("asarray", (value, "float64"))
            .map_err(|_| err::<InputError>(format!("{what}: expected a 2-D array of numbers")))?;
        let a: PyReadonlyArray2<'_, f64> = converted.extract().map_err(|_| {
            let shape = converted.getattr("shape").map(|s| s.to_string()).unwrap_or_default();
            err::<InputError>(format!("{what}: expected a 2-D array of numbers, got shape {shape}"))
        })?;
        a.as_array().to_owned()
    };
    if let Some(c) = columns {
        if a.ncols() != c {
            return Err(err::<InputError>(format!(
                "{what}: expected {c} columns, got an array of shape ({}, {})",
                a.nrows(),
                a.ncols()
            )));
        }
    }
    Ok(a)
}

/// An airframe: rotors (position, axis, spin, coefficients, speed limits), mass and
/// inertia. Build one with `Airframe.preset`, `Airframe.from_file` or `Airframe.from_dict`.
#[pyclass(name = "Airframe", module = "rotor_ftc", frozen)]
#[derive(Clone)]
struct PyAirframe {
    inner: Airframe,
    /// `preset`, the path it was read from, or `dict` (the `source` of `check`).
    source: String,
}

#[pymethods]
impl PyAirframe {
    /// A built-in airframe by name: `paper-hexarotor`, `paper-octorotor`, `x8-octorotor`.
    #[staticmethod]
    fn preset(name: &str) -> PyResult<PyAirframe> {
        match presets::by_name(name) {
            Some(inner) => Ok(PyAirframe { inner, source: "preset".into() }),
            None => Err(err::<AirframeError>(format!(
                "no preset named '{name}': expected one of {}",
                presets::NAMES.join(", ")
            ))),
        }
    }

    /// The airframe in a file: native TOML (`.toml`) or PX4 parameters (airframe script
    /// or QGroundControl `.params`).
    #[staticmethod]
    fn from_file(path: &Bound<'_, PyAny>) -> PyResult<PyAirframe> {
        let path: String = path.py().import("os")?.call_method1("fspath", (path,))?.extract()?;
        if !std::path::Path::new(&path).exists() {
            return Err(err::<AirframeError>(format!(
                "{path}: no such file (expected an airframe .toml or PX4 parameters)"
            )));
        }
        guard(|| {
            let inner = Airframe::load(&path).map_err(err::<AirframeError>)?;
            Ok(PyAirframe { inner, source: path.clone() })
        })
    }

    /// The airframe of a dict with the keys of the TOML format (`name`, `mass`,
    /// `inertia`, `[[rotor]]` as a list `rotor` of dicts…); `to_dict()` gives one.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<PyAirframe> {
        let toml::Value::Table(table) = to_toml(d.as_any(), "dict")? else {
            return Err(err::<InternalError>("a dict did not become a TOML table"));
        };
        guard(|| {
            let inner = airframe_file::from_table(&table, "dict").map_err(err::<AirframeError>)?;
            Ok(PyAirframe { inner, source: "dict".into() })
        })
    }

    /// The airframe as a dict with the keys of the TOML format (`from_dict` reads it back),
    /// the aerodynamic coefficients under `aero` (given or derived from the size).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = airframe_file::to_toml_string(&self.inner);
        let table: toml::Table = toml::from_str(&text).map_err(err::<InternalError>)?;
        let json = serde_json::to_string(&table).map_err(err::<InternalError>)?;
        from_json(py, &json)
    }

    /// The allocation matrix A of eq. (3), shape (4, n): rows τx, τy, τz (N·m), T (N);
    /// column i is rotor i + 1, `[τ; T] = A W` with W the squared rotor speeds.
    fn allocation_matrix<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let a = self.inner.allocation_matrix();
        let n = a.rotor_count();
        Array2::from_shape_fn((4, n), |(r, c)| a.get(r, c)).into_pyarray(py)
    }

    /// An orthonormal basis N of the null space of A (eq. 17), shape (n, n − rank A),
    /// from the SVD of the row-equilibrated matrix (same null space).
    fn null_space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let a = self.inner.allocation_matrix();
        let f = guard(|| a.factorize().map_err(err::<RotorFtcError>))?;
        let nb = f.null_basis();
        Ok(Array2::from_shape_fn((nb.nrows(), nb.ncols()), |(r, c)| nb[(r, c)]).into_pyarray(py))
    }

    /// The airframe's name.
    #[getter]
    fn name(&self) -> &str {
        self.inner.name()
    }

    /// The number of rotors n.
    #[getter]
    fn rotor_count(&self) -> usize {
        self.inner.rotor_count()
    }

    /// The mass in kg, or None.
    #[getter]
    fn mass(&self) -> Option<f64> {
        self.inner.mass()
    }

    fn __repr__(&self) -> String {
        format!("Airframe({:?}, {} rotors, source={:?})", self.inner.name(), self.inner.rotor_count(), self.source)
    }

    /// Pickle as the airframe's TOML text and its source (read back by the same reader).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let restore = py.import("rotor_ftc")?.getattr("_restore_airframe")?;
        let text = airframe_file::to_toml_string(&self.inner);
        Ok((restore, (text, self.source.clone())).into_pyobject(py)?.into_any())
    }

    /// The airframe of its TOML text (`__reduce__`'s), with `source` as its source.
    #[staticmethod]
    fn _from_toml(text: &str, source: &str) -> PyResult<PyAirframe> {
        guard(|| {
            let inner = airframe_file::from_toml_str(text, source).map_err(err::<AirframeError>)?;
            Ok(PyAirframe { inner, source: source.to_string() })
        })
    }
}

/// The design review of an airframe. Returns a dict with the same keys and values as
/// `rotor-ftc check --json`: `name`, `source` (`preset`, the file's path or `dict`), the
/// checker's `rotors`, `rank`, `surjective`, `pairwise_independent`, `parallel_pairs`,
/// `row_deletion_full_rank`, `isolable`, `margins`, …, then `isolable_in_exact_arithmetic`,
/// `isolable_by_loop`, `min_confidence`, `separation`, `nearest_rotor`, `noise_margin`,
/// `noise_margin_hover`, `acai`, `acai_after_loss`, `alpha`, `acai_with_alpha`,
/// `acai_after_loss_without_yaw`, `needs_yaw_given_up`, `spin_rate_at_hover_rad_s`,
/// `double_fault_ambiguous_pairs`, `double_fault_algebraic_pairs` and `notes` (rotors
/// 1-based). `alpha` in [0, 1] adds the controllability index with each rotor at that
/// fraction of its effect; outside it raises `InputError`.
#[pyfunction]
#[pyo3(signature = (airframe, alpha=None))]
fn check<'py>(py: Python<'py>, airframe: &PyAirframe, alpha: Option<f64>) -> PyResult<Bound<'py, PyAny>> {
    let review = guard(|| {
        let rotor_drag = airframe.inner.aero().rotor_drag;
        DesignReview::with_rotor_drag(&airframe.inner, &airframe.source, alpha, Some(rotor_drag)).map_err(|e| match e {
            rotor_ftc::isolation::review::ReviewError::Alpha(_) => err::<InputError>(e),
            other => err::<RotorFtcError>(other),
        })
    })?;
    let text = serde_json::to_string(&review).map_err(err::<InternalError>)?;
    from_json(py, &text)
}

/// The isolator with its airframe (built once for a batch).
fn isolator(airframe: &Airframe) -> PyResult<Isolator> {
    guard(|| Isolator::new(&airframe.allocation_matrix()).map_err(err::<IsolationError>))
}

/// Validate one (effect, wrench) pair: finite entries, effects ≥ 0.
fn check_row(effect: &[f64], wrench: &[f64], row: Option<usize>) -> PyResult<()> {
    let at = row.map(|r| format!(" (row {r})")).unwrap_or_default();
    if let Some((k, w)) = effect.iter().enumerate().find(|(_, w)| !(w.is_finite() && **w >= 0.0)) {
        return Err(err::<InputError>(format!(
            "effect{at}: rotor {} is {w}, expected a finite effect >= 0 (a squared rotor speed, rad^2/s^2)",
            k + 1
        )));
    }
    if let Some((k, w)) = wrench.iter().enumerate().find(|(_, w)| !w.is_finite()) {
        return Err(err::<InputError>(format!("wrench{at}: entry {} is {w}, expected a finite number", k + 1)));
    }
    Ok(())
}

/// `(outcome name, rotor 1-based, alpha)` of an isolation.
fn outcome_fields(o: &Outcome) -> (&'static str, Option<usize>, Option<f64>, Vec<usize>) {
    match *o {
        Outcome::Healthy => ("healthy", None, None, vec![]),
        Outcome::Isolated { rotor, alpha } => ("isolated", Some(rotor + 1), Some(alpha), vec![rotor + 1]),
        Outcome::NotIdentifiable { rotor, .. } => ("not_identifiable", Some(rotor + 1), None, vec![rotor + 1]),
        Outcome::Ambiguous { rotors, .. } => ("ambiguous", None, None, vec![rotors[0] + 1, rotors[1] + 1]),
    }
}

/// Algorithm 1 on one pair: `effect` the commanded effect W̄ (n,), `wrench` the identified
/// (τx, τy, τz, T) (4,); a dict with the keys of `rotor-ftc isolate --json`.
#[pyfunction]
fn isolate<'py>(
    py: Python<'py>,
    airframe: &PyAirframe,
    effect: &Bound<'py, PyAny>,
    wrench: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = airframe.inner.rotor_count();
    let effect = vector(effect, "effect")?;
    let wrench = vector(wrench, "wrench")?;
    if effect.len() != n {
        return Err(err::<InputError>(format!("effect: expected {n} entries (one per rotor), got {}", effect.len())));
    }
    if wrench.len() != 4 {
        return Err(err::<InputError>(format!(
            "wrench: expected 4 entries (tau_x, tau_y, tau_z, thrust), got {}",
            wrench.len()
        )));
    }
    check_row(&effect, &wrench, None)?;
    let iso = isolator(&airframe.inner)?;
    let mut out = iso.new_result();
    guard(|| {
        iso.isolate(&effect, &[wrench[0], wrench[1], wrench[2], wrench[3]], &mut out).map_err(err::<IsolationError>)
    })?;
    isolation_dict(py, airframe.inner.name(), &iso, &effect, &out)
}

fn isolation_dict<'py>(
    py: Python<'py>,
    name: &str,
    iso: &Isolator,
    effect: &[f64],
    out: &Isolation,
) -> PyResult<Bound<'py, PyDict>> {
    let (outcome, rotor, alpha, candidates) = outcome_fields(&out.outcome);
    let d = PyDict::new(py);
    d.set_item("airframe", name)?;
    d.set_item("outcome", outcome)?;
    d.set_item("rotor", rotor)?;
    d.set_item("alpha", alpha)?;
    d.set_item("candidates", candidates)?;
    d.set_item("confidence", out.confidence)?;
    d.set_item("separation", iso.separation(out.best))?;
    d.set_item("best", out.best + 1)?;
    d.set_item("runner_up", out.runner_up + 1)?;
    d.set_item("commanded", effect.to_vec().into_pyarray(py))?;
    d.set_item("residuals", out.residuals.clone().into_pyarray(py))?;
    d.set_item("alphas", out.alphas.clone().into_pyarray(py))?;
    d.set_item("effect", out.effect.clone().into_pyarray(py))?;
    d.set_item("factors", out.factors.clone().into_pyarray(py))?;
    d.set_item("deficit_norm", out.deficit_norm)?;
    Ok(d)
}

/// Outcome codes of `isolate_batch`, by index.
const OUTCOMES: [&str; 4] = ["healthy", "isolated", "not_identifiable", "ambiguous"];

/// Algorithm 1 on every row: `effects` (m, n), `wrenches` (m, 4); a dict of arrays
/// `outcome` (m,) codes into `OUTCOMES`, `rotor` (m,) 1-based (0 for none), `alpha` (m,)
/// (NaN unless isolated), `confidence` (m,), `best` (m,) 1-based.
#[pyfunction]
fn isolate_batch<'py>(
    py: Python<'py>,
    airframe: &PyAirframe,
    effects: &Bound<'py, PyAny>,
    wrenches: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let n = airframe.inner.rotor_count();
    let effects = matrix(effects, "effects", Some(n))?;
    let wrenches = matrix(wrenches, "wrenches", Some(4))?;
    let m = effects.nrows();
    if wrenches.nrows() != m {
        return Err(err::<InputError>(format!(
            "wrenches: expected {m} rows (one per row of effects), got {}",
            wrenches.nrows()
        )));
    }
    let iso = isolator(&airframe.inner)?;
    let result = py.detach(|| {
        guard(|| {
            let mut code = Array1::<u8>::zeros(m);
            let mut rotor = Array1::<i64>::zeros(m);
            let mut alpha = Array1::<f64>::from_elem(m, f64::NAN);
            let mut confidence = Array1::<f64>::zeros(m);
            let mut best = Array1::<i64>::zeros(m);
            let mut out = iso.new_result();
            let mut effect = vec![0.0; n];
            for k in 0..m {
                for (e, x) in effect.iter_mut().zip(effects.row(k)) {
                    *e = *x;
                }
                let w = wrenches.row(k);
                let w = [w[0], w[1], w[2], w[3]];
                check_row(&effect, &w, Some(k))?;
                iso.isolate(&effect, &w, &mut out).map_err(|e| err::<IsolationError>(format!("row {k}: {e}")))?;
                let (name, r, a, _) = outcome_fields(&out.outcome);
                code[k] = OUTCOMES.iter().position(|o| *o == name).unwrap_or(0) as u8;
                rotor[k] = r.unwrap_or(0) as i64;
                if let Some(a) = a {
                    alpha[k] = a;
                }
                confidence[k] = out.confidence;
                best[k] = (out.best + 1) as i64;
            }
            Ok((code, rotor, alpha, confidence, best))
        })
    });
    let (code, rotor, alpha, confidence, best) = result?;
    let d = PyDict::new(py);
    d.set_item("outcome", code.into_pyarray(py))?;
    d.set_item("rotor", rotor.into_pyarray(py))?;
    d.set_item("alpha", alpha.into_pyarray(py))?;
    d.set_item("confidence", confidence.into_pyarray(py))?;
    d.set_item("best", best.into_pyarray(py))?;
    Ok(d)
}

/// The settings of a log detector beyond [`DetectorConfig`]: the gyro's delay and the
/// time from the first row before decisions are taken (as `rotor-ftc identify`).
#[derive(Clone, Copy)]
struct LogSettings {
    gyro_delay: f64,
    isolate_after: f64,
}

/// `identify`'s defaults: the paper's gyro delay 0.02 s, decisions from 1 s.
const LOG_SETTINGS: LogSettings = LogSettings { gyro_delay: 0.02, isolate_after: 1.0 };

/// `**settings` onto [`DetectorConfig`] (by its field names, through serde, so that the
/// bindings follow the library's fields) and [`LogSettings`]; an unknown key is refused
/// by name with the list of known ones.
fn detector_settings(settings: Option<&Bound<'_, PyDict>>) -> PyResult<(DetectorConfig, LogSettings)> {
    let mut log = LOG_SETTINGS;
    let defaults = serde_json::to_value(DetectorConfig::default()).map_err(err::<InternalError>)?;
    let serde_json::Value::Object(mut fields) = defaults else {
        return Err(err::<InternalError>("DetectorConfig does not serialise to a map"));
    };
    let mut known: Vec<String> = fields.keys().cloned().collect();
    known.extend(["gyro_delay".to_string(), "isolate_after".to_string()]);
    if let Some(s) = settings {
        for (key, value) in s.iter() {
            let key: String = key.extract()?;
            // A setting takes the type of its default: a boolean (`learn_gain=True`) or a
            // number (a bool is not taken for a number, nor a number for a bool).
            let is_bool = value.is_instance_of::<pyo3::types::PyBool>() || value.extract::<bool>().is_ok();
            let number = || -> PyResult<f64> {
                match value.extract::<f64>() {
                    Ok(x) if !is_bool => Ok(x),
                    _ => Err(err::<SettingsError>(format!("setting `{key}`: expected a number, got {value}"))),
                }
            };
            match key.as_str() {
                "gyro_delay" => log.gyro_delay = number()?,
                "isolate_after" => log.isolate_after = number()?,
                k if matches!(fields.get(k), Some(serde_json::Value::Bool(_))) => {
                    let flag: bool = value.extract().ok().filter(|_| is_bool).ok_or_else(|| {
                        err::<SettingsError>(format!("setting `{key}`: expected True or False, got {value}"))
                    })?;
                    fields.insert(key.clone(), serde_json::Value::Bool(flag));
                }
                k if fields.contains_key(k) => {
                    let value = number()?;
                    let number = serde_json::Number::from_f64(value).ok_or_else(|| {
                        err::<SettingsError>(format!("setting `{key}` is {value}, expected a finite number"))
                    })?;
                    fields.insert(key.clone(), serde_json::Value::Number(number));
                }
                _ => {
                    return Err(err::<SettingsError>(format!(
                        "unknown setting `{key}`: expected one of {}",
                        known.join(", ")
                    )))
                }
            }
        }
    }
    let config: DetectorConfig =
        serde_json::from_value(serde_json::Value::Object(fields)).map_err(err::<SettingsError>)?;
    config.validate().map_err(err::<SettingsError>)?;
    if !(log.isolate_after.is_finite() && log.isolate_after >= 0.0) {
        return Err(err::<SettingsError>(format!(
            "setting `isolate_after` is {}, expected a finite number of seconds >= 0",
            log.isolate_after
        )));
    }
    Ok((config, log))
}

fn declaration_dict<'py>(py: Python<'py>, d: &Declaration) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("rotor", d.rotor + 1)?;
    out.set_item("time", d.time)?;
    out.set_item("onset", d.onset)?;
    out.set_item("alpha", d.alpha)?;
    out.set_item("factor", d.factor)?;
    out.set_item("partner", d.partner.map(|p| p + 1))?;
    Ok(out)
}

/// Declarations as a list of dicts ([`declaration_dict`]).
fn declaration_list<'py>(py: Python<'py>, declarations: &[Declaration]) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for d in declarations {
        list.append(declaration_dict(py, d)?)?;
    }
    Ok(list)
}

/// A library event as a dict (rotors 1-based): `event` (`declared`, `refined`,
/// `withdrawn`, `settled`), `rotor`, `time` (of this row), `factor` (the rotor's factor
/// relative to the healthy airframe after the event), `partner` (the parallel rotor
/// declared with it, or None); a declaration adds `onset` and `alpha` (relative to the
/// factor before it), a settling `sd`, a withdrawal `declared` (when the withdrawn
/// declaration was made). None for no event.
fn event_dict<'py>(
    py: Python<'py>,
    t: f64,
    event: &DetectorEvent,
    detector: Option<&SequentialDetector>,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    let partner = |rotor: usize| detector.and_then(|d| d.parallel_partner(rotor)).map(|p| p + 1);
    let (name, rotor, factor, out) = match *event {
        DetectorEvent::None => return Ok(None),
        DetectorEvent::Declared(d) => {
            let out = declaration_dict(py, &d)?;
            out.set_item("time", d.time)?;
            ("declared", d.rotor, d.factor, out)
        }
        DetectorEvent::Refined { rotor, factor } => ("refined", rotor, factor, PyDict::new(py)),
        DetectorEvent::Withdrawn { rotor, factor } => {
            let out = PyDict::new(py);
            out.set_item("declared", detector.and_then(|d| d.withdrawn().last()).map(|w| w.time))?;
            ("withdrawn", rotor, factor, out)
        }
        DetectorEvent::Settled { rotor, factor, sd } => {
            let out = PyDict::new(py);
            out.set_item("sd", sd)?;
            ("settled", rotor, factor, out)
        }
    };
    out.set_item("event", name)?;
    out.set_item("rotor", rotor + 1)?;
    if !out.contains("time")? {
        out.set_item("time", t)?;
    }
    out.set_item("factor", factor)?;
    out.set_item("partner", partner(rotor))?;
    Ok(Some(out))
}

/// The estimates `rotor-ftc identify` prints at the end, and the detector's margins: a
/// dict (None before the second row).
fn estimates_dict<'py>(py: Python<'py>, d: Option<&SequentialDetector>) -> PyResult<Bound<'py, PyAny>> {
    let Some(d) = d else { return Ok(py.None().into_bound(py)) };
    let out = PyDict::new(py);
    let v = |x: Vector3<f64>| vec![x.x, x.y, x.z];
    out.set_item("noise_scale", d.noise_scale())?;
    out.set_item("gain", v(d.nuisance_gain()))?;
    out.set_item("motor_lag_error", d.motor_lag_error())?;
    out.set_item("disturbance", v(d.disturbance()))?;
    out.set_item("thrust_residual", d.thrust_residual())?;
    out.set_item("max_statistic", d.max_statistic())?;
    out.set_item("refining", d.refining())?;
    out.set_item("loss_estimates", d.loss_estimates().to_vec())?;
    out.set_item("composite_statistics", d.composite_statistics().to_vec())?;
    Ok(out.into_any())
}

/// A library detector error as the Python exception: a bad value in the row
/// (`InputError`), a time that does not follow or too long a step (`DetectorError`), an
/// airframe the detector cannot carry (`AirframeError`), a bad setting (`SettingsError`).
fn detector_error(e: LogDetectorError, at: &str) -> PyErr {
    match e {
        LogDetectorError::Row(
            r @ (LibDetectorError::TimeOutOfRange { .. }
            | LibDetectorError::NotFinite { .. }
            | LibDetectorError::NegativeEffect { .. }
            | LibDetectorError::EffectLength { .. }),
        ) => err::<InputError>(format!("{at}{r}")),
        LogDetectorError::Row(r) => err::<DetectorError>(format!("{at}{r}")),
        LogDetectorError::Build(b @ FtcError::Setting { name: "inertia" | "max_speed", .. }) => {
            err::<AirframeError>(format!("{at}{b}"))
        }
        other => err::<SettingsError>(format!("{at}{other}")),
    }
}

/// A `RateWarning` when rows `step` s apart are slower than the decision uses: it is not
/// made across a step longer than `MAX_DECISION_STEP` (15 ms, `isolation::detector`:
/// rows of 100 Hz to 1 kHz, uneven steps), so rows that far apart give no declaration.
fn warn_rate(py: Python<'_>, step: f64, what: &str) -> PyResult<()> {
    if step.is_finite() && step > MAX_DECISION_STEP {
        let message = format!(
            "{what}: rows {step:.4} s apart ({:.0} Hz), slower than the decision uses (steps of at most \
             {} s, rows of 100 Hz to 1 kHz): it is not made across such steps, expect no declaration; \
             feed rows of 100 Hz or faster (e.g. simulate(..., set={{\"output_rate\": 1000}}))",
            1.0 / step,
            MAX_DECISION_STEP
        );
        PyErr::warn(py, &py.get_type::<RateWarning>(), &std::ffi::CString::new(message)?, 1)?;
    }
    Ok(())
}

/// Detector(airframe, **settings): the sequential fault detector on the gyro, fed row by
/// row as `rotor-ftc identify` feeds it from a flight log (the same library loop,
/// `LogDetector`: row k's rate with row k − 1's command, the nominal motor model, the gyro
/// delay line), optionally with the accelerometer's specific force (the thrust
/// confirmation). Settings: every field of the library's `DetectorConfig` by name, of
/// its type (`gyro_noise`, `threshold`, `window`, … numbers; `learn_gain`,
/// `learn_motor_lag` booleans), `gyro_delay` (s, default 0.02) and `isolate_after` (s
/// after the first row before decisions, default 1); an unknown name raises
/// `SettingsError` listing the known ones. An airframe without an inertia or a top speed
/// raises `AirframeError` here.
#[pyclass(name = "Detector", module = "rotor_ftc")]
struct PyDetector {
    airframe: PyAirframe,
    config: DetectorConfig,
    log: LogSettings,
    inner: LogDetector,
    first_time: Option<f64>,
    /// The first row's time, until the rate has been checked at the second.
    rate_pending: Option<f64>,
    omega: Vector3<f64>,
    effect: Vec<f64>,
    force: Vector3<f64>,
}

impl PyDetector {
    fn fresh(airframe: &Airframe, config: DetectorConfig, log: LogSettings) -> PyResult<LogDetector> {
        guard(|| LogDetector::new(airframe, config, log.gyro_delay).map_err(|e| detector_error(e, "")))
    }

    /// One row from the filled `omega`/`effect` (and `force`, when `with_force`) buffers.
    fn step(&mut self, t: f64, with_force: bool) -> PyResult<DetectorEvent> {
        let (inner, omega, effect) = (&mut self.inner, &self.omega, &self.effect);
        let force = with_force.then_some(&self.force);
        let armed = self.first_time.is_some_and(|first| t - first >= self.log.isolate_after);
        let event = guard(|| {
            inner.step(t, omega, effect, force, armed).map_err(|e| {
                let at = match e {
                    LogDetectorError::Row(LibDetectorError::TimeOutOfRange { .. }) => String::new(),
                    _ => format!("t = {t} s: "),
                };
                detector_error(e, &at)
            })
        })?;
        // The first accepted row starts the clock of `isolate_after` (a refused one does not).
        self.first_time.get_or_insert(t);
        Ok(event)
    }
}

#[pymethods]
impl PyDetector {
    #[new]
    #[pyo3(signature = (airframe, **settings))]
    fn new(airframe: &PyAirframe, settings: Option<&Bound<'_, PyDict>>) -> PyResult<PyDetector> {
        let (config, log) = detector_settings(settings)?;
        let inner = Self::fresh(&airframe.inner, config, log)?;
        let n = airframe.inner.rotor_count();
        Ok(PyDetector {
            airframe: airframe.clone(),
            config,
            log,
            inner,
            first_time: None,
            rate_pending: None,
            omega: Vector3::zeros(),
            effect: vec![0.0; n],
            force: Vector3::zeros(),
        })
    }

    /// One row: time `t` (s), the gyro's body rates `omega` (3,) rad/s, the effect
    /// commanded at t (n,) rad²/s², and optionally the accelerometer's specific force
    /// `specific_force` (3,) m/s² (FRD body frame, about (0, 0, −9.81) at hover) read at
    /// the gyro's instant, which turns on the thrust confirmation. Returns what the
    /// detector did at this row, a dict (`event`: `declared`, `refined`, `withdrawn` or
    /// `settled`; `rotor` 1-based, `time`, `factor`, `partner`; a declaration adds
    /// `onset`, `alpha`; a settling `sd`; a withdrawal `declared`), or None. Raises
    /// `InputError` for a wrong length, a non-finite or out-of-range time, a non-finite
    /// rate, a non-finite or negative effect; `DetectorError` for a time that does not
    /// follow the previous row's or a step over 0.1 s (the detector is unchanged by a
    /// refused row). Warns (`RateWarning`) at the second row when the rows are farther
    /// apart than the decision uses (15 ms).
    #[pyo3(signature = (t, omega, effect, specific_force=None))]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        omega: &Bound<'py, PyAny>,
        effect: &Bound<'py, PyAny>,
        specific_force: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        fill(&mut self.omega.as_mut_slice()[..], omega, "omega")?;
        fill(&mut self.effect, effect, "effect")?;
        let with_force = match specific_force {
            Some(f) if !f.is_none() => {
                fill(&mut self.force.as_mut_slice()[..], f, "specific_force")?;
                if let Some(k) = self.force.iter().position(|x| !x.is_finite()) {
                    return Err(err::<InputError>(format!(
                        "specific_force: entry {} is {}, expected a finite number (m/s^2) or None",
                        k + 1,
                        self.force[k]
                    )));
                }
                true
            }
            _ => false,
        };
        let fresh = self.first_time.is_none();
        let event = self.step(t, with_force)?;
        if fresh {
            self.rate_pending = Some(t);
        } else if let Some(first) = self.rate_pending.take() {
            warn_rate(py, t - first, "Detector.update")?;
        }
        event_dict(py, t, &event, self.inner.detector())
    }

    /// Every row at once: `t` (m,), `omega` (m, 3), `effect` (m, n), optionally
    /// `specific_force` (m, 3) (rows with a non-finite specific force go without it). Rows
    /// with a non-finite time, rate or effect are skipped (as `identify` skips them); a
    /// negative effect raises `InputError`. Returns a dict: `declarations` made in this
    /// call (as they stand now, refined), `events` (every event, as `update` returns
    /// them), `withdrawn` (declarations withdrawn in this call), `fault_rotor` (m,) the
    /// last declared rotor after each row (0 while none), `alpha` (m,) its factor (NaN
    /// while none), `factors` (m, n) every rotor's believed factor after each row (NaN
    /// before the second row), `skipped`, `estimates` (as the property, at the end).
    /// Warns (`RateWarning`) when the median step is longer than the decision uses (15 ms).
    #[pyo3(signature = (t, omega, effect, specific_force=None))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        omega: &Bound<'py, PyAny>,
        effect: &Bound<'py, PyAny>,
        specific_force: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.airframe.inner.rotor_count();
        let t = vector(t, "t")?;
        let omega = matrix(omega, "omega", Some(3))?;
        let effect = matrix(effect, "effect", Some(n))?;
        let force = match specific_force {
            Some(f) if !f.is_none() => Some(matrix(f, "specific_force", Some(3))?),
            _ => None,
        };
        let m = t.len();
        if omega.nrows() != m || effect.nrows() != m || force.as_ref().is_some_and(|f| f.nrows() != m) {
            return Err(err::<InputError>(format!(
                "t, omega, effect (and specific_force): expected the same number of rows, got {m}, {}, {}{}",
                omega.nrows(),
                effect.nrows(),
                force.as_ref().map(|f| format!(" and {}", f.nrows())).unwrap_or_default()
            )));
        }
        let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).filter(|d| d.is_finite()).collect();
        if !steps.is_empty() {
            let mid = steps.len() / 2;
            let median = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
            warn_rate(py, median, "Detector.run")?;
        }
        let before = self.inner.declarations().len();
        let withdrawn_before = self.inner.withdrawn().len();
        let result = py.detach(|| -> PyResult<_> {
            let mut rotor = Array1::<i64>::zeros(m);
            let mut alpha = Array1::<f64>::from_elem(m, f64::NAN);
            let mut factors = Array2::<f64>::from_elem((m, n), f64::NAN);
            let mut events: Vec<(f64, DetectorEvent, Option<f64>)> = Vec::new();
            let mut skipped = 0usize;
            for k in 0..m {
                let (w, e) = (omega.row(k), effect.row(k));
                if t[k].is_finite() && w.iter().chain(e.iter()).all(|x| x.is_finite()) {
                    for i in 0..3 {
                        self.omega[i] = w[i];
                    }
                    for (dst, src) in self.effect.iter_mut().zip(e) {
                        *dst = *src;
                    }
                    let with_force = match &force {
                        Some(f) if f.row(k).iter().all(|x| x.is_finite()) => {
                            for i in 0..3 {
                                self.force[i] = f[(k, i)];
                            }
                            true
                        }
                        _ => false,
                    };
                    let event = self.step(t[k], with_force).map_err(|e| {
                        Python::attach(|py| {
                            let kind = e.get_type(py);
                            PyErr::from_type(kind, format!("row {k}: {}", e.value(py)))
                        })
                    })?;
                    if event != DetectorEvent::None {
                        let declared = match event {
                            DetectorEvent::Withdrawn { .. } => self.inner.withdrawn().last().map(|w| w.time),
                            _ => None,
                        };
                        events.push((t[k], event, declared));
                    }
                } else {
                    skipped += 1;
                }
                if let Some(f) = self.inner.factors() {
                    for (dst, src) in factors.row_mut(k).iter_mut().zip(f) {
                        *dst = *src;
                    }
                    if let Some(d) = self.inner.declarations().last() {
                        rotor[k] = (d.rotor + 1) as i64;
                        alpha[k] = f[d.rotor];
                    }
                }
            }
            Ok((rotor, alpha, factors, skipped, events))
        });
        let (rotor, alpha, factors, skipped, events) = result?;
        let out = PyDict::new(py);
        let declarations = declaration_list(py, self.inner.declarations().get(before..).unwrap_or(&[]))?;
        let event_list = PyList::empty(py);
        let detector = self.inner.detector();
        for (time, event, declared) in &events {
            if let Some(d) = event_dict(py, *time, event, detector)? {
                if declared.is_some() {
                    d.set_item("declared", *declared)?;
                }
                event_list.append(d)?;
            }
        }
        let withdrawn = declaration_list(py, self.inner.withdrawn().get(withdrawn_before..).unwrap_or(&[]))?;
        out.set_item("declarations", declarations)?;
        out.set_item("events", event_list)?;
        out.set_item("withdrawn", withdrawn)?;
        out.set_item("fault_rotor", rotor.into_pyarray(py))?;
        out.set_item("alpha", alpha.into_pyarray(py))?;
        out.set_item("factors", factors.into_pyarray(py))?;
        out.set_item("skipped", skipped)?;
        out.set_item("estimates", estimates_dict(py, self.inner.detector())?)?;
        Ok(out)
    }

    /// Forget every row (the settings stay).
    fn reset(&mut self) -> PyResult<()> {
        self.inner = Self::fresh(&self.airframe.inner, self.config, self.log)?;
        self.first_time = None;
        self.rate_pending = None;
        Ok(())
    }

    /// Every declaration in force (dicts: rotor 1-based, time, onset, alpha, factor as
    /// refined since, partner); withdrawn ones are in `withdrawn`.
    #[getter]
    fn declarations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        declaration_list(py, self.inner.declarations())
    }

    /// The declarations withdrawn so far (their refined loss fell below the minimum of
    /// interest; factor restored, alpha 1).
    #[getter]
    fn withdrawn<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        declaration_list(py, self.inner.withdrawn())
    }

    /// What the detector has estimated (None before the second row): `noise_scale`
    /// (rad/s), `gain` (3,), `motor_lag_error` (s), `disturbance` (3,) rad/s² (what
    /// `rotor-ftc identify` prints at the end), `thrust_residual` (level, scale) in N or
    /// None (when the thrust confirmation runs), `max_statistic`, `refining`,
    /// `loss_estimates` (n,) and `composite_statistics` (n,) of the last row.
    #[getter]
    fn estimates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        estimates_dict(py, self.inner.detector())
    }

    /// Each rotor's believed factor (n,), relative to the healthy airframe (ones before
    /// the second row).
    #[getter]
    fn factors<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let f = self.inner.factors().map_or_else(|| vec![1.0; self.airframe.inner.rotor_count()], <[f64]>::to_vec);
        f.into_pyarray(py)
    }

    /// The settings in force (every detector setting, `gyro_delay`, `isolate_after`).
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut v = serde_json::to_value(self.config).map_err(err::<InternalError>)?;
        if let serde_json::Value::Object(m) = &mut v {
            m.insert("gyro_delay".into(), self.log.gyro_delay.into());
            m.insert("isolate_after".into(), self.log.isolate_after.into());
        }
        from_json(py, &v.to_string())
    }

    /// Pickle as (airframe, settings): a Detector that has taken no row (fresh or after
    /// `reset()`); one that has taken rows is refused (its state is not serialised, and
    /// a silent reset would lose the flight so far).
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        if self.first_time.is_some() {
            return Err(err::<DetectorError>(
                "a Detector that has taken rows cannot be pickled (its running state is not serialised): \
                 pickle it before the first row or after reset()",
            ));
        }
        let restore = py.import("rotor_ftc")?.getattr("_restore_detector")?;
        let airframe = Py::new(py, self.airframe.clone())?;
        Ok((restore, (airframe, self.settings(py)?)).into_pyobject(py)?.into_any())
    }
}

/// Copy a numpy array or sequence of `dst.len()` numbers into `dst` (no allocation for
/// a contiguous float64 numpy array).
fn fill(dst: &mut [f64], value: &Bound<'_, PyAny>, what: &str) -> PyResult<()> {
    if let Ok(a) = value.cast::<PyArray1<f64>>() {
        // SAFETY: the slice is read at once, while the GIL is held, and copied out: no
        // Python code runs in between, and this crate never holds a mutable view of a
        // caller's array (rust-numpy's borrow tracking costs more than the copy here).
        if let Ok(s) = unsafe { a.as_slice() } {
            if s.len() != dst.len() {
                return Err(err::<InputError>(format!("{what}: expected {} entries, got {}", dst.len(), s.len())));
            }
            dst.copy_from_slice(s);
            return Ok(());
        }
    }
    let v = vector(value, what)?;
    if v.len() != dst.len() {
        return Err(err::<InputError>(format!("{what}: expected {} entries, got {}", dst.len(), v.len())));
    }
    dst.copy_from_slice(&v);
    Ok(())
}

/// The longest time step between two used log rows, s (as `rotor-ftc identify`).
const MAX_LOG_STEP_S: f64 = 0.1;

/// Where `identify`'s rows come from: CSV text (a dict of arrays written as CSV, or a
/// CSV file), or a PX4 ULog read and aligned by [`read_px4_log`].
enum LogSource {
    /// The origin (path or `log`) and the text.
    Csv(String, String),
    /// The path of a ULog file.
    Ulog(String),
}

/// A log: a dict of equal-length arrays (written as CSV with the shortest round-trip form
/// of each number, read back exactly), or a path to a CSV file or a ULog (by its magic
/// bytes, or a `.ulg` name, as `rotor-ftc identify` tells them apart).
fn log_source(log: &Bound<'_, PyAny>) -> PyResult<LogSource> {
    if let Ok(d) = log.cast::<PyDict>() {
        let mut names = Vec::new();
        let mut columns = Vec::new();
        for (k, v) in d.iter() {
            let k: String = k.extract().map_err(|_| err::<LogError>("log: expected column names as strings"))?;
            columns.push(vector(&v, &format!("log column `{k}`"))?);
            names.push(k);
        }
        let rows = columns.first().map_or(0, Vec::len);
        if let Some((k, c)) = names.iter().zip(&columns).find(|(_, c)| c.len() != rows) {
            return Err(err::<LogError>(format!(
                "log column `{k}`: {} rows, expected {rows} (as `{}`)",
                c.len(),
                names[0]
            )));
        }
        let mut text = names.join(",") + "\n";
        for r in 0..rows {
            let line: Vec<String> = columns.iter().map(|c| format!("{}", c[r])).collect();
            text.push_str(&line.join(","));
            text.push('\n');
        }
        return Ok(LogSource::Csv("log".into(), text));
    }
    let path: String = log
        .py()
        .import("os")?
        .call_method1("fspath", (log,))
        .map_err(|_| err::<LogError>("log: expected a dict of arrays or a CSV path, or a ULog (.ulg) path"))?
        .extract()?;
    let bytes = std::fs::read(&path).map_err(|e| err::<LogError>(format!("{path}: cannot read: {e}")))?;
    if ulog::has_magic(&bytes) || path.ends_with(".ulg") {
        return Ok(LogSource::Ulog(path));
    }
    let text = String::from_utf8(bytes).map_err(|_| {
        err::<LogError>(format!("{path}: neither a ULog (no ULog magic bytes) nor a CSV log (not UTF-8 text)"))
    })?;
    Ok(LogSource::Csv(path, text))
}

/// `identify`'s rows, from CSV text or an aligned PX4 flight (as `rotor-ftc identify`).
enum Rows<'a> {
    Csv(Box<LogReader<Cursor<&'a [u8]>>>),
    Px4 {
        flight: Box<Px4Flight>,
        /// The next row.
        next: usize,
        /// `W̄ = ω²` of the last row.
        commanded: Vec<f64>,
    },
}

impl Rows<'_> {
    fn has_commands(&self) -> bool {
        match self {
            Rows::Csv(r) => r.has_commands(),
            Rows::Px4 { flight, .. } => !flight.speeds.is_empty(),
        }
    }

    fn commanded_effect(&self) -> &[f64] {
        match self {
            Rows::Csv(r) => r.commanded_effect(),
            Rows::Px4 { commanded, .. } => commanded,
        }
    }

    /// The last row, for messages: `line 12` of a CSV, `row 12` of a ULog (1-based).
    fn place(&self) -> String {
        match self {
            Rows::Csv(r) => format!("line {}", r.line()),
            Rows::Px4 { flight, next, .. } => format!("row {next} (a `{}` sample)", flight.rate_topic),
        }
    }

    fn next_row(&mut self) -> PyResult<Option<Row>> {
        let (flight, next, commanded) = match self {
            Rows::Csv(r) => return r.next_row().map_err(err::<LogError>),
            Rows::Px4 { flight, next, commanded } => (flight, next, commanded),
        };
        let row = flight.log_row(*next, commanded);
        *next += 1;
        Ok(row)
    }
}

/// The identifier over a flight log (a dict of arrays or a CSV path, the columns of
/// `rotor-ftc identify`, or a PX4 ULog path, `.ulg`), and the fault decision when the log
/// has `cmd` columns (a ULog: motor outputs): a dict of arrays, the EST columns
/// `t, tau_x, tau_y, tau_z, thrust, fault_rotor, alpha`.
#[pyfunction]
#[pyo3(signature = (airframe, log, **settings))]
fn identify<'py>(
    py: Python<'py>,
    airframe: &PyAirframe,
    log: &Bound<'py, PyAny>,
    settings: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let (config, log_settings) = detector_settings(settings)?;
    let source = log_source(log)?;
    let a = &airframe.inner;
    let n = a.rotor_count();
    let columns = py.detach(|| {
        guard(|| {
            let mut identifier = Identifier::from_airframe(a, RiccatiParams::default())
                .map_err(|e| err::<IdentificationError>(format!("{}: {e}", airframe.source)))?;
            let (origin, mut reader) = match &source {
                LogSource::Csv(origin, text) => (
                    origin.as_str(),
                    Rows::Csv(Box::new(
                        LogReader::new(origin, Cursor::new(text.as_bytes()), n).map_err(err::<LogError>)?,
                    )),
                ),
                LogSource::Ulog(path) => {
                    let flight = read_px4_log(path, a).map_err(err::<LogError>)?;
                    (path.as_str(), Rows::Px4 { flight: Box::new(flight), next: 0, commanded: vec![0.0; n] })
                }
            };
            let mut detector = if reader.has_commands() {
                Some(LogDetector::new(a, config, log_settings.gyro_delay).map_err(err::<SettingsError>)?)
            } else {
                None
            };
            let mut cols: [Vec<f64>; 7] = Default::default();
            let (mut previous, mut first): (Option<f64>, Option<f64>) = (None, None);
            while let Some(row) = reader.next_row()? {
                let (t, wrench) = match row {
                    Row::Missing { t, .. } => (t, [f64::NAN; 4]),
                    Row::Sample { t, omega, velocity, rotation } => {
                        let dt = previous.map_or(0.0, |p| t - p);
                        if dt > MAX_LOG_STEP_S {
                            return Err(err::<LogError>(format!(
                                "{origin}: {}: a time step of {dt} s; expected at most {MAX_LOG_STEP_S} s between rows",
                                reader.place()
                            )));
                        }
                        let wrench = *identifier.step(dt, &omega, &velocity, &rotation).map_err(|e| {
                            err::<IdentificationError>(format!("{origin}: {} (t = {t} s): {e}", reader.place()))
                        })?;
                        previous = Some(t);
                        let armed = t - *first.get_or_insert(t) >= log_settings.isolate_after;
                        if let Some(d) = detector.as_mut() {
                            d.update(t, &omega, reader.commanded_effect(), armed).map_err(|e| {
                                err::<DetectorError>(format!("{origin}: {} (t = {t} s): {e}", reader.place()))
                            })?;
                        }
                        (t, wrench)
                    }
                };
                let (rotor, alpha) =
                    match detector.as_ref().and_then(|d| Some((d.declarations().last()?, d.factors()?))) {
                        Some((d, f)) => ((d.rotor + 1) as f64, f[d.rotor]),
                        None => (0.0, f64::NAN),
                    };
                for (c, x) in cols.iter_mut().zip([t, wrench[0], wrench[1], wrench[2], wrench[3], rotor, alpha]) {
                    c.push(x);
                }
            }
            if previous.is_none() {
                return Err(err::<LogError>(format!("{origin}: no usable rows; expected at least two samples")));
            }
            Ok(cols)
        })
    })?;
    let out = PyDict::new(py);
    let names = ["t", "tau_x", "tau_y", "tau_z", "thrust", "fault_rotor", "alpha"];
    for (name, c) in names.iter().zip(columns) {
        if *name == "fault_rotor" {
            let ints: Vec<i64> = c.iter().map(|x| *x as i64).collect();
            out.set_item(name, ints.into_pyarray(py))?;
        } else {
            out.set_item(name, c.into_pyarray(py))?;
        }
    }
    Ok(out)
}

/// `set=` as `(key, value)` pairs: a dict `{key: value}` (a str value is TOML text,
/// other values are written as TOML) or a list of `"KEY=VALUE"` strings.
fn overrides(set: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<(String, String)>> {
    let Some(set) = set else { return Ok(Vec::new()) };
    if set.is_none() {
        return Ok(Vec::new());
    }
    let mut out = Vec::new();
    if let Ok(d) = set.cast::<PyDict>() {
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| err::<ScenarioError>("set: expected string keys"))?;
            out.push((key, toml_text(&v)?));
        }
        return Ok(out);
    }
    let items: Vec<String> =
        set.extract().map_err(|_| err::<ScenarioError>("set: expected a dict or a list of \"KEY=VALUE\" strings"))?;
    for item in items {
        match item.split_once('=') {
            Some((k, v)) if !k.trim().is_empty() => out.push((k.trim().to_string(), v.trim().to_string())),
            _ => {
                return Err(err::<ScenarioError>(format!(
                    "set: `{item}`: expected KEY=VALUE, e.g. noise.velocity=0.04"
                )))
            }
        }
    }
    Ok(out)
}

/// A Python value as TOML text (a str is taken as TOML already: `"glr"` needs quotes
/// inside, e.g. `'"glr"'`, as on the command line).
fn toml_text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(s.to_string());
    }
    Ok(to_toml(v, "set").map_err(|e| err::<ScenarioError>(e.value(v.py()).to_string()))?.to_string())
}

fn load_scenario(scenario: &str, set: Option<&Bound<'_, PyAny>>) -> PyResult<Scenario> {
    let overrides = overrides(set)?;
    guard(|| Scenario::load_with_overrides(scenario, &overrides).map_err(py_err::<ScenarioError>))
}

/// Run a scenario (built-in name or file) in closed loop; `set` overrides keys as
/// `--set` does; `ftc=False` flies the baseline controller alone. Returns
/// `(timeseries, summary)`: a dict of arrays (the columns of `timeseries.csv`) and the
/// dict of `summary.json`.
#[pyfunction]
#[pyo3(signature = (scenario, set=None, ftc=true))]
fn simulate<'py>(
    py: Python<'py>,
    scenario: &str,
    set: Option<&Bound<'py, PyAny>>,
    ftc: bool,
) -> PyResult<(Bound<'py, PyDict>, Bound<'py, PyAny>)> {
    let sc = load_scenario(scenario, set)?;
    let options =
        RecordOptions { duration: sc.duration, output_rate: sc.output_rate, flight_log: false, alpha_window: 5.0 };
    let record = py.detach(|| {
        guard(|| {
            let on = sc.ftc.enabled && ftc;
            let labels = RunLabels { scenario: &sc.name, ftc: on, seed: sc.seed };
            let mut quiet = |_t: f64| {};
            if on {
                let l = FaultTolerantLoop::for_scenario(&sc).map_err(py_err::<SimulationError>)?;
                let mut sim = sc.build(l).map_err(py_err::<ScenarioError>)?;
                record::run(&mut sim, &options, &labels, &mut quiet).map_err(py_err::<SimulationError>)
            } else {
                let mut sim = sc.build(NoFaultTolerance).map_err(py_err::<ScenarioError>)?;
                record::run(&mut sim, &options, &labels, &mut quiet).map_err(py_err::<SimulationError>)
            }
        })
    })?;
    let series = PyDict::new(py);
    let w = record.timeseries_columns.len();
    let rows = record.timeseries_rows();
    let data = Array2::from_shape_vec((rows, w), record.timeseries).map_err(err::<InternalError>)?;
    for (c, name) in record.timeseries_columns.iter().enumerate() {
        series.set_item(name, data.column(c).to_owned().into_pyarray(py))?;
    }
    let summary = serde_json::to_string(&record.summary).map_err(err::<InternalError>)?;
    Ok((series, from_json(py, &summary)?))
}

/// A list of numbers or a text (`"0,0.3"`, `"0:1:0.25"`) as the CLI's text.
fn grid_text(v: &Bound<'_, PyAny>, what: &str) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(s.to_string());
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(format!("{x}"));
    }
    let items: Vec<f64> =
        v.extract().map_err(|_| err::<CampaignError>(format!("{what}: expected a list of numbers or a text")))?;
    Ok(items.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(","))
}

/// A `runs.csv` field as a Python value: empty → None, `true`/`false` → bool, integers,
/// floats, else the text.
fn field<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    Ok(if text.is_empty() {
        py.None().into_bound(py)
    } else if text == "true" || text == "false" {
        pyo3::types::PyBool::new(py, text == "true").to_owned().into_any()
    } else if let Ok(i) = text.parse::<i64>() {
        i.into_pyobject(py)?.into_any()
    } else if let Ok(x) = text.parse::<f64>() {
        x.into_pyobject(py)?.into_any()
    } else {
        PyString::new(py, text).into_any()
    })
}

/// Fly a fault campaign (every rotor × alpha × onset × seed, plus the fault-free runs) on
/// `jobs` threads; a list of row dicts with the columns of `runs.csv`, in grid order.
#[pyfunction]
#[pyo3(signature = (scenario, rotors=None, alpha=None, onset=None, seeds=None, set=None, ftc=true, jobs=None))]
#[allow(clippy::too_many_arguments)]
fn campaign<'py>(
    py: Python<'py>,
    scenario: &str,
    rotors: Option<&Bound<'py, PyAny>>,
    alpha: Option<&Bound<'py, PyAny>>,
    onset: Option<&Bound<'py, PyAny>>,
    seeds: Option<&Bound<'py, PyAny>>,
    set: Option<&Bound<'py, PyDict>>,
    ftc: bool,
    jobs: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let mut sweeps = Vec::new();
    if let Some(set) = set {
        for (k, v) in set.iter() {
            let key: String = k.extract().map_err(|_| err::<CampaignError>("set: expected string keys"))?;
            let values: Vec<String> = if let Ok(list) = v.cast::<PyList>() {
                list.iter().map(|x| toml_text(&x)).collect::<PyResult<_>>()?
            } else {
                vec![toml_text(&v)?]
            };
            sweeps.push((key, values));
        }
    }
    let spec = CampaignSpec {
        scenario: scenario.to_string(),
        sweeps,
        rotors: rotors.map(|r| grid_text(r, "rotors")).transpose()?.unwrap_or_else(|| "all".into()),
        alphas: alpha.map(|a| grid_text(a, "alpha")).transpose()?.unwrap_or_else(|| "0,0.3,0.6".into()),
        onsets: onset.map(|o| grid_text(o, "onset")).transpose()?,
        seeds: seeds.map(|s| grid_text(s, "seeds")).transpose()?.unwrap_or_else(|| "1:1".into()),
        ftc,
    };
    if jobs == Some(0) {
        return Err(err::<CampaignError>("jobs: expected at least 1 thread"));
    }
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let rows = py.detach(|| {
        guard(|| {
            let plan = Campaign::plan(&spec).map_err(py_err::<CampaignError>)?;
            let runs: Vec<RunSpec> = plan.grid.runs();
            let keys: Vec<String> = runs.iter().map(|r| plan.key(r)).collect();
            let done = Mutex::new(Vec::with_capacity(runs.len()));
            parallel::run_all(&plan, &runs, jobs, &|row| {
                done.lock().map_err(|e| e.to_string())?.push(row);
                Ok(())
            })
            .map_err(py_err::<CampaignError>)?;
            let mut rows = done.into_inner().map_err(err::<InternalError>)?;
            rows.sort_by_key(|r| keys.iter().position(|k| *k == r.key()).unwrap_or(usize::MAX));
            Ok(rows)
        })
    })?;
    let list = PyList::empty(py);
    for row in &rows {
        let d = PyDict::new(py);
        for (name, text) in campaign_files::COLUMNS.iter().zip(campaign_files::row_fields(row)) {
            d.set_item(name, field(py, &text)?)?;
        }
        list.append(d)?;
    }
    Ok(list)
}

/// One of `choices` (the CLI's value names) for the argument `what`, or `InputError`
/// naming the argument and the choices.
fn choice<T: Copy>(value: &str, what: &str, choices: &[(&str, T)]) -> PyResult<T> {
    choices.iter().find(|(name, _)| *name == value).map(|(_, v)| *v).ok_or_else(|| {
        let names: Vec<&str> = choices.iter().map(|(name, _)| *name).collect();
        err::<InputError>(format!("{what}: expected one of {}, got {value:?}", names.join(", ")))
    })
}

/// A design-search error in Python's words: a setting by its argument name
/// (`tilt-max` → `tilt_max`, the space's `keep` → `top`) as `SettingsError`, a base the
/// search cannot take as `AirframeError`.
fn design_error(e: DesignError) -> PyErr {
    match e {
        DesignError::Setting { name, value, expected } => {
            let name = if name == "keep" { "top".to_string() } else { name.replace('-', "_") };
            err::<SettingsError>(format!("{name}: is {value}, expected {}", expected.replace("tilt-max", "tilt_max")))
        }
        e @ (DesignError::Base { .. } | DesignError::Airframe(_)) => py_err::<AirframeError>(e),
        other => py_err::<RotorFtcError>(other),
    }
}

/// The design search of `rotor-ftc design` (`rotor_ftc::design::search`): spin pattern,
/// rotor tilt and reversible motors on the arms of `base` (a preset name, an airframe
/// file or an `Airframe`) for the best worst-case control after any single loss. The
/// keyword arguments are the command's options with its defaults (`tilt_max` for
/// `--tilt-max`, …). Returns the ranked designs, best first: each a dict with the keys of
/// a design in `rotor-ftc design BASE --json` (`spins`, `tilt_arm_deg`, `tilt_tangent_deg`,
/// `reversible`, `objectives`), plus `rank` (1-based), `worst_rotor` (the 1-based rotor
/// whose loss leaves the least ACAI with yaw) and `toml` (the airframe file, as
/// `design-K.toml`, which `Airframe.from_file` and `check` read).
#[pyfunction(name = "design")]
#[pyo3(signature = (
    base, *, spins="all", tilt="both", tilt_pattern="per-rotor", tilt_max=design::DEFAULT_TILT_MAX_DEG,
    tilt_step=design::DEFAULT_TILT_STEP_DEG, no_refine=false, refine_starts=design::REFINED, reversible=None,
    min_efficiency=0.0, top=design::DEFAULT_KEEP, jobs=None
))]
#[allow(clippy::too_many_arguments)]
fn design_search<'py>(
    py: Python<'py>,
    base: &Bound<'py, PyAny>,
    spins: &str,
    tilt: &str,
    tilt_pattern: &str,
    tilt_max: f64,
    tilt_step: f64,
    no_refine: bool,
    refine_starts: usize,
    reversible: Option<f64>,
    min_efficiency: f64,
    top: usize,
    jobs: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let base: Airframe =
        if let Ok(a) = base.cast::<PyAirframe>() {
            a.get().inner.clone()
        } else {
            let name: String =
                base.py().import("os")?.call_method1("fspath", (base,)).and_then(|p| p.extract()).map_err(|_| {
                    err::<InputError>("base: expected a preset name, an airframe file path or an Airframe")
                })?;
            guard(|| Airframe::load(&name).map_err(|e| err::<AirframeError>(format!("base: {e}"))))?
        };
    let mut space = DesignSpace::new(base);
    space.spins = choice(spins, "spins", &[("all", SpinSearch::All), ("keep", SpinSearch::Keep)])?;
    space.tilt_axes = choice(
        tilt,
        "tilt",
        &[("none", TiltAxes::None), ("arm", TiltAxes::Arm), ("tangent", TiltAxes::Tangent), ("both", TiltAxes::Both)],
    )?;
    space.tilt_pattern = choice(
        tilt_pattern,
        "tilt_pattern",
        &[("alternating", TiltPattern::Alternating), ("per-rotor", TiltPattern::PerRotor)],
    )?;
    space.tilt_max_deg = tilt_max;
    space.tilt_step_deg = tilt_step;
    space.refine = !no_refine;
    space.refine_starts = refine_starts;
    space.reversible = reversible;
    space.min_efficiency = min_efficiency;
    space.keep = top;
    space.validate().map_err(design_error)?;
    let jobs = match jobs {
        Some(0) => return Err(err::<SettingsError>("jobs: expected at least 1 thread, got 0")),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let report = py.detach(|| {
        guard(|| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(jobs)
                .build()
                .map_err(|e| err::<SettingsError>(format!("jobs: cannot start {jobs} threads: {e}")))?;
            pool.install(|| design::search(&space, &|_, _| {})).map_err(design_error)
        })
    })?;
    let list = PyList::empty(py);
    for (k, d) in report.designs.iter().enumerate() {
        let json = serde_json::to_string(d).map_err(err::<InternalError>)?;
        let item = from_json(py, &json)?;
        let o = &d.objectives;
        let worst = o.acai_after_loss.iter().position(|a| a.to_bits() == o.worst_acai_after_loss.to_bits());
        item.set_item("rank", k + 1)?;
        item.set_item("worst_rotor", worst.map(|i| i + 1))?;
        item.set_item("toml", airframe_file::to_toml_string(&d.airframe))?;
        list.append(item)?;
    }
    Ok(list)
}

/// The Python module `rotor_ftc._core`.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<PyAirframe>()?;
    m.add_class::<PyDetector>()?;
    m.add_function(wrap_pyfunction!(check, m)?)?;
    m.add_function(wrap_pyfunction!(isolate, m)?)?;
    m.add_function(wrap_pyfunction!(isolate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(campaign, m)?)?;
    m.add_function(wrap_pyfunction!(design_search, m)?)?;
    m.add("OUTCOMES", OUTCOMES.to_vec())?;
    m.add("PRESETS", presets::NAMES.to_vec())?;
    m.add("RotorFtcError", py.get_type::<RotorFtcError>())?;
    m.add("AirframeError", py.get_type::<AirframeError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("SettingsError", py.get_type::<SettingsError>())?;
    m.add("IsolationError", py.get_type::<IsolationError>())?;
    m.add("DetectorError", py.get_type::<DetectorError>())?;
    m.add("LogError", py.get_type::<LogError>())?;
    m.add("IdentificationError", py.get_type::<IdentificationError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("CampaignError", py.get_type::<CampaignError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    m.add("RateWarning", py.get_type::<RateWarning>())?;
    // The package's version (python/Cargo.toml, the same as pyproject.toml's).
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
