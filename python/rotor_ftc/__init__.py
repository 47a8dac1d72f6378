"""rotor_ftc: fault-tolerant control of multirotors with redundant actuators.

Python bindings of the Rust crate rotor-ftc (Yu & Dong 2019): the design review of an
airframe (``check``), fault isolation by Algorithm 1 (``isolate``, ``isolate_batch``),
the sequential fault detector on the gyro (``Detector``), the H-infinity identifier over a
flight log, CSV or PX4 ULog (``identify``), the closed-loop simulator (``simulate``), fault
campaigns (``campaign``) and the design search (``design``). Arrays are numpy float64; rotors are numbered 1..n as on the command
line; every error is a ``RotorFtcError`` (a ``ValueError``) subclass naming its cause.

Example::

    import numpy as np, rotor_ftc as rf
    hexa = rf.Airframe.preset("paper-hexarotor")
    A = hexa.allocation_matrix()                   # (4, 6)
    W = np.full(6, 1.5e5); actual = W.copy(); actual[1] *= 0.4
    rf.isolate(hexa, W, A @ actual)["rotor"]       # 2
"""

from . import _core
from ._core import (
    OUTCOMES,
    PRESETS,
    Airframe,
    AirframeError,
    CampaignError,
    Detector,
    DetectorError,
    IdentificationError,
    InputError,
    InternalError,
    IsolationError,
    LogError,
    RateWarning,
    RotorFtcError,
    ScenarioError,
    SettingsError,
    SimulationError,
    __version__,
    check,
    design,
    identify,
    isolate,
    isolate_batch,
    simulate,
)

__all__ = [
    "OUTCOMES",
    "PRESETS",
    "Airframe",
    "AirframeError",
    "CampaignError",
    "Detector",
    "DetectorError",
    "IdentificationError",
    "InputError",
    "InternalError",
    "IsolationError",
    "LogError",
    "RateWarning",
    "RotorFtcError",
    "ScenarioError",
    "SettingsError",
    "SimulationError",
    "campaign",
    "check",
    "design",
    "identify",
    "isolate",
    "isolate_batch",
    "simulate",
    "__version__",
]


def _restore_airframe(text, source):
    """Unpickle an Airframe (``Airframe.__reduce__``: its TOML text and source)."""
    return Airframe._from_toml(text, source)


def _restore_detector(airframe, settings):
    """Unpickle a Detector that had taken no row (``Detector.__reduce__``)."""
    return Detector(airframe, **settings)


def campaign(scenario, rotors=None, alpha=None, onset=None, seeds=None, set=None, ftc=True, jobs=None):
    """Fly a fault campaign: every rotor x alpha x onset x seed of ``scenario`` (a built-in
    name or a scenario file), plus one fault-free run per seed and settings combination.

    ``rotors``: ``"all"`` (default) or 1-based numbers (list or ``"1,3"``); ``alpha``: fault
    factors (list, ``"0,0.3"`` or ``"A:B:STEP"``; default ``0, 0.3, 0.6``); ``onset``: fault
    times in s (default: the scenario's first fault time); ``seeds``: ``"A:B"`` (A to B
    inclusive; default ``"1:1"``) or a ``range`` of step 1 (``range(1, 6)``: seeds 1 to 5) —
    a bare number is refused, as on the command line (five seeds, or seed 5?); ``set``: ``{key: value}`` overrides, a list value sweeps; ``ftc``: fly the
    fault-tolerant loop; ``jobs``: threads (default: the machine's cores).

    Returns the rows of ``runs.csv`` in grid order: a ``pandas.DataFrame`` when pandas is
    installed, else a list of dicts (``rotor``, ``alpha``, ``onset_s``, ``seed``,
    ``isolated_rotor``, ``alpha_hat``, ``latency_s``, ``false_alarm``, ...; rotor 0 is the
    fault-free run, empty fields are None). Raises ``CampaignError`` or ``ScenarioError``.
    """
    if isinstance(seeds, range):
        if seeds.step != 1 or len(seeds) == 0:
            raise CampaignError(f"seeds: expected a non-empty range of step 1, got {seeds!r}")
        seeds = f"{seeds.start}:{seeds.stop - 1}"
    rows = _core.campaign(scenario, rotors, alpha, onset, seeds, set, ftc, jobs)
    try:
        import pandas
    except ImportError:
        return rows
    return pandas.DataFrame(rows, columns=list(rows[0].keys()) if rows else None)

