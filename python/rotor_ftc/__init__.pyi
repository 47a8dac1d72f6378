"""Type stubs of rotor_ftc (the Rust extension rotor_ftc._core and the campaign wrapper)."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float]]
Matrix = Union[npt.NDArray[np.float64], Sequence[Sequence[float]]]
Grid = Union[str, float, Sequence[float]]

__version__: str
"""The package's version (that of python/Cargo.toml and pyproject.toml)."""
OUTCOMES: List[str]
"""Outcome names of ``isolate_batch``'s ``outcome`` codes, by index."""
PRESETS: List[str]
"""The built-in airframes."""

class RotorFtcError(ValueError):
    """Every error of rotor_ftc: a bad input, named with what was expected."""

class AirframeError(RotorFtcError): ...
class InputError(RotorFtcError): ...
class SettingsError(RotorFtcError): ...
class IsolationError(RotorFtcError): ...
class DetectorError(RotorFtcError): ...
class LogError(RotorFtcError): ...
class IdentificationError(RotorFtcError): ...
class ScenarioError(RotorFtcError): ...
class SimulationError(RotorFtcError): ...
class CampaignError(RotorFtcError): ...
class InternalError(RotorFtcError): ...
class RateWarning(UserWarning):
    """Rows farther apart than the detector's decision uses (15 ms: rows of 100 Hz to 1 kHz); a warning, not an error."""

class Airframe:
    """An airframe: rotors (position, axis, spin, coefficients, speed limits), mass, inertia."""

    @staticmethod
    def preset(name: str) -> "Airframe":
        """A built-in airframe: ``paper-hexarotor``, ``paper-octorotor``, ``x8-octorotor``."""
    @staticmethod
    def from_file(path: Union[str, PathLike[str]]) -> "Airframe":
        """An airframe file: native TOML (``.toml``) or PX4 parameters."""
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "Airframe":
        """An airframe from a dict with the keys of the TOML format (see ``to_dict``)."""
    def to_dict(self) -> Dict[str, Any]:
        """The airframe as a dict with the keys of the TOML format."""
    def allocation_matrix(self) -> npt.NDArray[np.float64]:
        """A of eq. (3), shape (4, n): rows tau_x, tau_y, tau_z (N m), T (N); column i is rotor i + 1."""
    def null_space(self) -> npt.NDArray[np.float64]:
        """Orthonormal basis of the null space of A (eq. 17), shape (n, n - rank A)."""
    @property
    def name(self) -> str: ...
    @property
    def rotor_count(self) -> int: ...
    @property
    def mass(self) -> Optional[float]: ...
    def __reduce__(self) -> Any:
        """Pickles as its TOML text and source (read back exactly)."""

def check(airframe: Airframe, alpha: Optional[float] = None) -> Dict[str, Any]:
    """The design review: the dict of ``rotor-ftc check --json`` (rotors 1-based)."""

def isolate(airframe: Airframe, effect: ArrayLike, wrench: ArrayLike) -> Dict[str, Any]:
    """Algorithm 1 on one (commanded effect (n,), identified wrench (4,)) pair: the dict of
    ``rotor-ftc isolate --json`` (outcome, rotor 1-based or None, alpha, confidence, ...)."""

def isolate_batch(airframe: Airframe, effects: Matrix, wrenches: Matrix) -> Dict[str, npt.NDArray[Any]]:
    """Algorithm 1 on every row of effects (m, n) and wrenches (m, 4): arrays ``outcome``
    (codes into OUTCOMES), ``rotor`` (1-based, 0 none), ``alpha`` (NaN unless isolated),
    ``confidence``, ``best``."""

Event = Dict[str, Any]
"""A detector event: ``event`` ("declared", "refined", "withdrawn", "settled"), ``rotor``
(1-based), ``time`` (s, the row's), ``factor`` (the rotor's factor relative to the healthy
airframe after the event), ``partner`` (1-based rotor declared with it when their columns are
parallel, else None); "declared" adds ``onset`` (s) and ``alpha`` (the factor relative to the one
before), "settled" adds ``sd`` (the settled factor's standard deviation), "withdrawn" adds
``declared`` (the time of the declaration withdrawn)."""

Declaration = Dict[str, Any]
"""A declaration: ``rotor`` (1-based), ``time``, ``onset``, ``alpha``, ``factor``, ``partner``."""

class Detector:
    """The sequential fault detector on the gyro, fed row by row as ``rotor-ftc identify``
    feeds it. Settings: every field of the library's DetectorConfig with its type (numbers:
    gyro_noise, threshold, window, ...; booleans: learn_gain, learn_motor_lag), ``gyro_delay``
    (s, default 0.02) and ``isolate_after`` (s from the first row before decisions, default 1);
    unknown names and wrong types raise SettingsError, an airframe without an inertia or a top
    speed AirframeError. Picklable before its first row (and after ``reset()``)."""

    def __init__(self, airframe: Airframe, **settings: Union[float, bool]) -> None: ...
    def update(
        self, t: float, omega: ArrayLike, effect: ArrayLike, specific_force: Optional[ArrayLike] = None
    ) -> Optional[Event]:
        """One row (time s, gyro rates (3,) rad/s, commanded effect (n,) rad^2/s^2, optionally the
        accelerometer's specific force (3,) m/s^2 FRD at the gyro's instant: the thrust
        confirmation); the event it caused or None. InputError for a bad value (NaN or
        out-of-range time, non-finite rate, negative or non-finite effect), DetectorError for a
        time that does not follow or a step over 0.1 s; RateWarning for rows more than 15 ms apart (slower than the decision uses)."""
    def run(
        self, t: ArrayLike, omega: Matrix, effect: Matrix, specific_force: Optional[Matrix] = None
    ) -> Dict[str, Any]:
        """Every row: ``declarations`` (made in this call, as they stand), ``events``,
        ``withdrawn``, ``fault_rotor`` (m,), ``alpha`` (m,), ``factors`` (m, n), ``skipped``,
        ``estimates``."""
    def reset(self) -> None:
        """Forget every row."""
    @property
    def declarations(self) -> List[Declaration]:
        """The declarations in force, their factors as refined."""
    @property
    def withdrawn(self) -> List[Declaration]:
        """The declarations withdrawn (refined loss below the minimum of interest)."""
    @property
    def estimates(self) -> Optional[Dict[str, Any]]:
        """``noise_scale``, ``gain`` (3), ``motor_lag_error``, ``disturbance`` (3) (what
        ``rotor-ftc identify`` prints), ``thrust_residual`` (level, scale) or None,
        ``max_statistic``, ``refining``, ``loss_estimates`` (n), ``composite_statistics`` (n);
        None before the second row."""
    @property
    def factors(self) -> npt.NDArray[np.float64]: ...
    @property
    def settings(self) -> Dict[str, Union[float, bool]]: ...

def identify(
    airframe: Airframe, log: Union[str, PathLike[str], Mapping[str, ArrayLike]], **settings: float
) -> Dict[str, npt.NDArray[Any]]:
    """The identifier (and the detector when the log has cmd columns, or a ULog's motor
    outputs) over a flight log (a CSV path, a dict of arrays or a PX4 ULog .ulg path): the
    EST columns t, tau_x, tau_y, tau_z, thrust, fault_rotor, alpha as arrays."""

def design(
    base: Union[str, PathLike[str], Airframe],
    *,
    spins: str = "all",
    tilt: str = "both",
    tilt_pattern: str = "per-rotor",
    tilt_max: float = 30.0,
    tilt_step: float = 2.5,
    no_refine: bool = False,
    refine_starts: int = 64,
    reversible: Optional[float] = None,
    min_efficiency: float = 0.0,
    top: int = 10,
    jobs: Optional[int] = None,
) -> List[Dict[str, Any]]:
    """The design search of `rotor-ftc design` on base (a preset name, an airframe file or an
    Airframe), the command's options as keywords: the ranked designs, best first, each a
    dict with the keys of a design in its --json output plus rank, worst_rotor (1-based)
    and toml (the airframe file that check reads)."""

def simulate(
    scenario: str, set: Optional[Union[Mapping[str, Any], Sequence[str]]] = None, ftc: bool = True
) -> Tuple[Dict[str, npt.NDArray[np.float64]], Dict[str, Any]]:
    """Run a scenario in closed loop: (the timeseries.csv columns as arrays, the summary.json dict)."""

def campaign(
    scenario: str,
    rotors: Optional[Grid] = None,
    alpha: Optional[Grid] = None,
    onset: Optional[Grid] = None,
    seeds: Optional[Union[str, range]] = None,
    set: Optional[Mapping[str, Any]] = None,
    ftc: bool = True,
    jobs: Optional[int] = None,
) -> Any:
    """Fly a fault campaign: the rows of runs.csv (a pandas DataFrame if pandas is installed, else a list of dicts)."""
