"""Type stubs of rotor_ftc (the Rust extension rotor_ftc._core and the campaign wrapper)."""

from os import PathLike
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = Union[npt.NDArray[np.float64], Sequence[float]]
Matrix = Union[npt.NDArray[np.float64], Sequence[Sequence[float]]]
Grid = Union[str, float, Sequence[float]]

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

def check(airframe: Airframe, alpha: Optional[float] = None) -> Dict[str, Any]:
    """The design review: the dict of ``rotor-ftc check --json`` (rotors 1-based)."""

def isolate(airframe: Airframe, effect: ArrayLike, wrench: ArrayLike) -> Dict[str, Any]:
    """Algorithm 1 on one (commanded effect (n,), identified wrench (4,)) pair: the dict of
    ``rotor-ftc isolate --json`` (outcome, rotor 1-based or None, alpha, confidence, ...)."""

def isolate_batch(airframe: Airframe, effects: Matrix, wrenches: Matrix) -> Dict[str, npt.NDArray[Any]]:
    """Algorithm 1 on every row of effects (m, n) and wrenches (m, 4): arrays ``outcome``
    (codes into OUTCOMES), ``rotor`` (1-based, 0 none), ``alpha`` (NaN unless isolated),
    ``confidence``, ``best``."""

class Detector:
    """The sequential fault detector on the gyro, fed row by row as ``rotor-ftc identify``
    feeds it. Settings: every field of the library's DetectorConfig (gyro_noise,
    threshold, window, ...), ``gyro_delay`` (s, default 0.02) and ``isolate_after`` (s from
    the first row before decisions, default 1); unknown names raise SettingsError."""

    def __init__(self, airframe: Airframe, **settings: float) -> None: ...
    def update(self, t: float, omega: ArrayLike, effect: ArrayLike) -> Optional[Dict[str, float]]:
        """One row; the declaration it made (rotor 1-based, time, onset, alpha, factor) or None."""
    def run(self, t: ArrayLike, omega: Matrix, effect: Matrix) -> Dict[str, Any]:
        """Every row: ``declarations``, ``fault_rotor`` (m,), ``alpha`` (m,), ``factors`` (m, n), ``skipped``."""
    def reset(self) -> None:
        """Forget every row."""
    @property
    def declarations(self) -> List[Dict[str, float]]: ...
    @property
    def factors(self) -> npt.NDArray[np.float64]: ...
    @property
    def settings(self) -> Dict[str, float]: ...

def identify(
    airframe: Airframe, log: Union[str, PathLike[str], Mapping[str, ArrayLike]], **settings: float
) -> Dict[str, npt.NDArray[Any]]:
    """The identifier (and the detector when the log has cmd columns) over a flight log:
    the EST columns t, tau_x, tau_y, tau_z, thrust, fault_rotor, alpha as arrays."""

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
