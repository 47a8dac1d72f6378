"""Detector.run is `rotor-ftc identify`'s decision on the paper-case1 log; identify() is its
EST file; Detector.update row by row is Detector.run."""

import csv
import warnings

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
    keep = slice(0, 12000)
    det = rf.Detector(hexa)
    events = [e for k in range(keep.stop) if (e := det.update(t[k], omega[k], effect[k])) is not None]
    ran = rf.Detector(hexa).run(t[keep], omega[keep], effect[keep])
    # Every event update() returned, in order, is one of run()'s, key for key.
    assert events == ran["events"]
    assert det.declarations == ran["declarations"] and len(ran["declarations"]) == 1
    assert det.estimates == ran["estimates"]
    np.testing.assert_array_equal(det.factors, ran["factors"][-1])


def test_events_carry_what_the_library_event_does(case1):
    """Case 1 (rotor 1 at 0.3 from 10 s): declared once, refined, settled; the events'
    factors are the ones the detector holds, the declaration's as it was made."""
    log, _ = case1
    t, omega, effect = columns(log)
    det = rf.Detector(rf.Airframe.preset("paper-hexarotor"))
    out = det.run(t, omega, effect)
    kinds = [e["event"] for e in out["events"]]
    assert kinds[0] == "declared" and kinds.count("declared") == 1 and "settled" in kinds, kinds
    assert set(kinds) <= {"declared", "refined", "settled", "withdrawn"}
    declared = out["events"][0]
    assert declared["rotor"] == 1 and declared["partner"] is None and 10.0 < declared["time"] < 10.5
    assert set(declared) == {"event", "rotor", "time", "onset", "alpha", "factor", "partner"}
    assert declared["onset"] <= declared["time"]
    refined = [e for e in out["events"] if e["event"] == "refined"]
    assert refined and all(e["rotor"] == 1 and e["time"] > declared["time"] for e in refined)
    settled = next(e for e in out["events"] if e["event"] == "settled")
    assert settled["sd"] > 0 and settled["factor"] == out["declarations"][0]["factor"]
    # Refinement moves the factor from its first estimate to the one in force at the end.
    last = [e for e in out["events"] if e["event"] in ("refined", "settled")][-1]
    assert last["factor"] == det.factors[0] == out["alpha"][-1]
    assert abs(det.factors[0] - 0.3) < 0.05 and declared["factor"] != det.factors[0]
    assert out["withdrawn"] == det.withdrawn == []
    est = det.estimates
    assert set(est) == {"noise_scale", "gain", "motor_lag_error", "disturbance", "thrust_residual",
                        "max_statistic", "refining", "loss_estimates", "composite_statistics"}
    assert est["gain"] == [1.0, 1.0, 1.0] and est["motor_lag_error"] == 0.0  # not learnt by default
    assert 0 < est["noise_scale"] < 0.01 and len(est["disturbance"]) == 3 and len(est["loss_estimates"]) == 6


def test_boolean_settings_reach_the_detector(case1):
    log, _ = case1
    t, omega, effect = columns(log)
    hexa = rf.Airframe.preset("paper-hexarotor")
    det = rf.Detector(hexa, learn_gain=True, learn_motor_lag=True)
    assert det.settings["learn_gain"] is True and det.settings["learn_motor_lag"] is True
    assert rf.Detector(hexa, learn_gain=np.bool_(False)).settings["learn_gain"] is False
    det.run(t[:8000], omega[:8000], effect[:8000])
    # Learnt: the gain and the lag leave their defaults (1 and 0), which they keep when off.
    assert det.estimates["gain"] != [1.0, 1.0, 1.0] and det.estimates["motor_lag_error"] != 0.0


def specific_force(log):
    return np.column_stack([log["ax"], log["ay"], log["az"]])


def test_the_accelerometer_confirms_or_contradicts_a_declaration(case1):
    """The thrust confirmation applies when the specific force is given. With the flight's
    own (ax, ay, az) the accelerometer agrees: rotor 1 at 0.3, as from the gyro alone. With
    a specific force that shows the commanded thrust (no thrust lost) it holds the
    declaration back and bounds the refined loss: later, and far from 0.3 (measured: 10.346 s,
    0.827, against 10.041 s and 0.300 from the gyro alone)."""
    log, _ = case1
    t, omega, effect = columns(log)
    hexa = rf.Airframe.preset("paper-hexarotor")
    gyro = rf.Detector(hexa).run(t, omega, effect)
    agreed = rf.Detector(hexa).run(t, omega, effect, specific_force(log))
    for out in (gyro, agreed):
        assert [d["rotor"] for d in out["declarations"]] == [1]
        assert abs(out["alpha"][-1] - 0.3) < 0.05
    assert 0 <= agreed["declarations"][0]["time"] - gyro["declarations"][0]["time"] < 0.01
    level, scale = agreed["estimates"]["thrust_residual"]
    assert scale > 0
    thrust = effect @ hexa.allocation_matrix()[3]
    blind = np.column_stack([np.zeros_like(t), np.zeros_like(t), -thrust / hexa.mass])
    held = rf.Detector(hexa).run(t, omega, effect, blind)
    assert [d["rotor"] for d in held["declarations"]] == [1]
    assert held["declarations"][0]["time"] - gyro["declarations"][0]["time"] > 0.1
    assert held["alpha"][-1] > 0.6
    # Row by row, the same as run.
    det = rf.Detector(hexa)
    for k in range(11000):
        det.update(t[k], omega[k], effect[k], blind[k])
    assert det.declarations == held["declarations"]


def test_slow_rows_warn_and_rows_of_100_hz_or_faster_declare():
    """The decision uses rows of 100 Hz to 1 kHz (steps of at most 15 ms): rows of 50 Hz
    from simulate() warn and declare nothing; the same flight at the default 100 Hz and at
    1 kHz declares rotor 1 (true body rates: no delay, gyro_delay=0)."""
    hexa = rf.Airframe.preset("paper-hexarotor")
    for rate, warns in ((50, True), (100, False), (1000, False)):
        series, _ = rf.simulate("paper-case1", set={"duration": 11.5, "output_rate": rate})
        t = series["t"]
        omega = np.column_stack([series["p"], series["q"], series["r"]])
        effect = np.column_stack([series[f"cmd_speed_{i}"] for i in range(1, 7)]) ** 2
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            out = rf.Detector(hexa, gyro_delay=0.0).run(t, omega, effect)
        rate_warnings = [w for w in caught if issubclass(w.category, rf.RateWarning)]
        assert bool(rate_warnings) == warns, [str(w.message) for w in caught]
        if warns:
            assert "50 Hz" in str(rate_warnings[0].message) and "output_rate" in str(rate_warnings[0].message)
            assert out["declarations"] == [], out["declarations"]
        else:
            assert [d["rotor"] for d in out["declarations"]] == [1], (rate, out["declarations"])
            assert 10.0 < out["declarations"][0]["time"] < 10.1, (rate, out["declarations"])
    # update() warns once, at the second row.
    det = rf.Detector(hexa)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for k in range(3):
            det.update(0.02 * k, np.zeros(3), np.full(6, 1.5e5))
    assert len([w for w in caught if issubclass(w.category, rf.RateWarning)]) == 1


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
