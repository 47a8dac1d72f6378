"""Detector.run is `rotor-ftc identify`'s decision on the paper-case1 log; identify() is its
EST file; Detector.update row by row is Detector.run."""

import csv

import numpy as np
import pytest

import rotor_ftc as rf


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {h: np.array([float(r[i]) if r[i] != "" else np.nan for r in body]) for i, h in enumerate(header)}


@pytest.fixture(scope="module")
def case1(cli, case1_log, tmp_path_factory):
    est = tmp_path_factory.mktemp("est") / "est.csv"
    cli("identify", "paper-hexarotor", case1_log, "--out", est)
    log = read_csv(case1_log)
    return log, read_csv(est)


def columns(log, n=6):
    t = log["t"]
    omega = np.column_stack([log["wx"], log["wy"], log["wz"]])
    effect = np.column_stack([log[f"cmd{i}"] for i in range(1, n + 1)]) ** 2
    return t, omega, effect


def test_detector_run_equals_identify_on_case1(case1):
    log, est = case1
    t, omega, effect = columns(log)
    out = rf.Detector(rf.Airframe.preset("paper-hexarotor")).run(t, omega, effect)
    np.testing.assert_array_equal(out["fault_rotor"], est["fault_rotor"].astype(int))
    np.testing.assert_array_equal(out["alpha"], est["alpha"])
    # Case 1: rotor 1 keeps 30 % of its effect from 10 s; the detector names it.
    assert [d["rotor"] for d in out["declarations"]] == [1]
    assert 10.0 < out["declarations"][0]["time"] < 10.5
    assert abs(out["alpha"][-1] - 0.3) < 0.1
    assert out["skipped"] == 0


def test_identify_equals_the_cli_est_file(case1, case1_log):
    _, est = case1
    hexa = rf.Airframe.preset("paper-hexarotor")
    for got in (rf.identify(hexa, case1_log), rf.identify(hexa, read_csv(case1_log))):
        assert list(got) == ["t", "tau_x", "tau_y", "tau_z", "thrust", "fault_rotor", "alpha"]
        for name in got:
            np.testing.assert_array_equal(got[name], est[name], err_msg=name)


def test_update_row_by_row_equals_run(case1):
    log, _ = case1
    t, omega, effect = columns(log)
    hexa = rf.Airframe.preset("paper-hexarotor")
    keep = slice(0, 25000)
    det = rf.Detector(hexa)
    declared = [d for k in range(keep.stop) if (d := det.update(t[k], omega[k], effect[k])) is not None]
    ran = rf.Detector(hexa).run(t[keep], omega[keep], effect[keep])
    # update() returns each declaration as made (its first factor); the list holds them
    # as they stand, refined since.
    assert det.declarations == ran["declarations"] and len(declared) == len(ran["declarations"]) == 1
    for made, now in zip(declared, ran["declarations"]):
        assert [made[k] for k in ("rotor", "time", "onset")] == [now[k] for k in ("rotor", "time", "onset")]
    np.testing.assert_array_equal(det.factors, ran["factors"][-1])


def test_settings_reach_the_detector(case1):
    log, _ = case1
    t, omega, effect = columns(log)
    hexa = rf.Airframe.preset("paper-hexarotor")
    det = rf.Detector(hexa, threshold=9.5, gyro_delay=0.02)
    assert det.settings["threshold"] == 9.5 and det.settings["isolate_after"] == 1.0
    # A threshold no statistic reaches declares nothing.
    assert rf.Detector(hexa, threshold=1e9).run(t, omega, effect)["declarations"] == []
    # Decisions only after isolate_after: past the end of the log, none.
    assert rf.Detector(hexa, isolate_after=1e3).run(t, omega, effect)["declarations"] == []
