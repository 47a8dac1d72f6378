"""Airframe and Detector pickle (multiprocessing sends them to workers); __version__ is the
package's version."""

import importlib.metadata
import multiprocessing
import pathlib
import pickle
import re

import numpy as np
import pytest

import rotor_ftc as rf

REPO = pathlib.Path(__file__).resolve().parents[2]


def hover_rows(m=3000, seed=1, lost=None):
    """Hover rows of the paper hexarotor at 1 kHz: gyro noise only, or (lost = rotor
    1-based) a torque step as if that rotor kept 40 % of its effect from row m // 2."""
    hexa = rf.Airframe.preset("paper-hexarotor")
    rng = np.random.default_rng(seed)
    t = np.arange(m) * 1e-3
    effect = np.full((m, 6), 1.5e5)
    omega = rng.normal(0.0, 1e-3, (m, 3))
    if lost is not None:
        a = hexa.allocation_matrix()[:3, lost - 1]
        inertia = np.array(hexa.to_dict()["inertia"])
        accel = -np.linalg.solve(inertia, a) * 0.6 * 1.5e5
        k = np.arange(m) - m // 2
        omega += np.outer(np.clip(k, 0, None) * 1e-3, accel)
    return t, omega, effect


def test_airframes_pickle_exactly():
    files = [rf.Airframe.from_file(f) for f in sorted((REPO / "airframes").glob("*.toml"))]
    for af in [rf.Airframe.preset(name) for name in rf.PRESETS] + files:
        back = pickle.loads(pickle.dumps(af))
        assert isinstance(back, rf.Airframe) and repr(back) == repr(af)
        np.testing.assert_array_equal(back.allocation_matrix(), af.allocation_matrix())
        assert back.to_dict() == af.to_dict()
        assert rf.check(back) == rf.check(af)


def test_a_fresh_detector_pickles_with_its_settings_and_one_with_rows_is_refused():
    hexa = rf.Airframe.preset("paper-hexarotor")
    det = rf.Detector(hexa, threshold=8.0, learn_gain=True, gyro_delay=0.0, isolate_after=0.5)
    back = pickle.loads(pickle.dumps(det))
    assert back.settings == det.settings and back.settings["learn_gain"] is True
    t, omega, effect = hover_rows(lost=2)
    a, b = det.run(t, omega, effect), back.run(t, omega, effect)
    assert a["events"] == b["events"] and a["declarations"] == b["declarations"]
    np.testing.assert_array_equal(a["factors"], b["factors"])
    with pytest.raises(rf.DetectorError, match="has taken rows cannot be pickled"):
        pickle.dumps(det)
    det.reset()
    assert pickle.loads(pickle.dumps(det)).settings == det.settings


def fly(job):
    detector, airframe, seed, lost = job
    assert isinstance(airframe, rf.Airframe)
    out = detector.run(*hover_rows(seed=seed, lost=lost))
    return [(d["rotor"], d["time"], d["factor"]) for d in out["declarations"]]


def test_a_pool_of_two_workers_runs_pickled_detectors():
    hexa = rf.Airframe.preset("paper-hexarotor")
    jobs = [(rf.Detector(hexa, gyro_delay=0.0), hexa, seed, lost) for seed, lost in ((1, 2), (2, None), (3, 5))]
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        remote = pool.map(fly, jobs)
    assert remote == [fly(job) for job in jobs]
    assert [r[0][0] if r else None for r in remote] == [2, None, 5], remote


def test_version_is_the_package_version():
    text = (REPO / "python" / "pyproject.toml").read_text()
    pyproject = re.search(r'^version = "([^"]+)"', text, re.M).group(1)
    cargo = re.search(r'^version = "([^"]+)"', (REPO / "python" / "Cargo.toml").read_text(), re.M).group(1)
    assert rf.__version__ == pyproject == cargo
    try:
        installed = importlib.metadata.version("rotor-ftc")
    except importlib.metadata.PackageNotFoundError:
        installed = None  # the package put on sys.path from a source tree, not installed
    assert installed in (None, rf.__version__)
