"""Bad input raises the named RotorFtcError subclass (a ValueError), with the cause in words."""

import numpy as np
import pytest

import rotor_ftc as rf

HEXA = rf.Airframe.preset("paper-hexarotor")


def raises(kind, match, f, *args, **kwargs):
    with pytest.raises(kind, match=match) as e:
        f(*args, **kwargs)
    assert isinstance(e.value, rf.RotorFtcError) and isinstance(e.value, ValueError)
    return e.value


def test_airframe_errors(tmp_path):
    raises(rf.AirframeError, "no preset named 'hexa'.*paper-hexarotor", rf.Airframe.preset, "hexa")
    raises(rf.AirframeError, "no such file", rf.Airframe.from_file, tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = 'x'\n[[rotor]]\nposition = [0, 0]\n")
    raises(rf.AirframeError, "position", rf.Airframe.from_file, bad)
    d = HEXA.to_dict()
    d["rotor"][2]["thrust_coefficient"] = -1.0
    raises(rf.AirframeError, "thrust_coefficient", rf.Airframe.from_dict, d)


def test_check_alpha_out_of_range():
    raises(rf.InputError, r"alpha.*\[0, 1\]", rf.check, HEXA, alpha=1.5)


def test_isolate_errors():
    w = np.full(6, 1.5e5)
    raises(rf.InputError, "effect: expected 6 entries", rf.isolate, HEXA, w[:5], [0, 0, 0, 1])
    raises(rf.InputError, "wrench: expected 4 entries", rf.isolate, HEXA, w, [0, 0, 1])
    neg = w.copy()
    neg[3] = -1
    raises(rf.InputError, "rotor 4 is -1", rf.isolate, HEXA, neg, [0, 0, 0, 1])
    raises(rf.InputError, "wrench: entry 2 is NaN", rf.isolate, HEXA, w, [0, np.nan, 0, 1])
    raises(rf.InputError, "expected 6 columns", rf.isolate_batch, HEXA, np.ones((3, 5)), np.ones((3, 4)))
    raises(rf.InputError, "expected 3 rows", rf.isolate_batch, HEXA, np.ones((3, 6)), np.ones((2, 4)))
    bad = np.ones((3, 6))
    bad[1, 0] = np.inf
    raises(rf.InputError, r"effect \(row 1\)", rf.isolate_batch, HEXA, bad, np.ones((3, 4)))


def test_detector_errors():
    raises(rf.SettingsError, "unknown setting `treshold`.*threshold", rf.Detector, HEXA, treshold=3)
    raises(rf.SettingsError, "gyro_noise", rf.Detector, HEXA, gyro_noise=-1.0)
    raises(rf.SettingsError, "gyro_delay", rf.Detector, HEXA, gyro_delay=5.0)
    raises(rf.SettingsError, "isolate_after", rf.Detector, HEXA, isolate_after=-1.0)
    raises(rf.SettingsError, "expected a number", rf.Detector, HEXA, window="fast")
    # A setting takes its default's type: booleans for the learn_ flags, numbers elsewhere.
    raises(rf.SettingsError, "learn_gain.*expected True or False, got 1", rf.Detector, HEXA, learn_gain=1)
    raises(rf.SettingsError, "threshold.*expected a number, got True", rf.Detector, HEXA, threshold=True)
    det = rf.Detector(HEXA)
    w = np.full(6, 1.5e5)
    det.update(0.0, np.zeros(3), w)
    det.update(0.001, np.zeros(3), w)
    raises(rf.DetectorError, "does not follow", det.update, 0.001, np.zeros(3), w)
    raises(rf.DetectorError, "a step of 0.499 s", det.update, 0.5, np.zeros(3), w)
    raises(rf.InputError, "omega: expected 3 entries", det.update, 0.002, np.zeros(2), w)
    raises(rf.InputError, "effect: expected 6 entries", det.update, 0.002, np.zeros(3), w[:4])
    raises(rf.InputError, "angular velocity has a non-finite entry", det.update, 0.002, np.array([0, np.nan, 0]), w)
    bad = w.copy()
    bad[3] = -1.0
    raises(rf.InputError, "the effect of rotor 4 is -1 at t = 0.002 s, expected >= 0", det.update, 0.002,
           np.zeros(3), bad)
    bad[3] = np.nan
    raises(rf.InputError, "effect has a non-finite entry", det.update, 0.002, np.zeros(3), bad)
    # A NaN time is named as such (not as a bad angular velocity), and so is an absurd one.
    e = raises(rf.InputError, "time NaN s, expected a finite time in seconds", det.update, np.nan, np.zeros(3), w)
    assert "angular velocity" not in str(e)
    raises(rf.InputError, "time 1e300 s", det.update, 1e300, np.zeros(3), w)
    raises(rf.InputError, "specific_force: entry 3 is NaN", det.update, 0.002, np.zeros(3), w, [0, 0, np.nan])
    # The refused rows changed nothing: the next row follows t = 0.001.
    assert det.update(0.002, np.zeros(3), w) is None
    raises(rf.InputError, "same number of rows", det.run, np.zeros(3), np.zeros((2, 3)), np.ones((3, 6)))
    raises(rf.InputError, r"row 1: .*rotor 2 is -5", rf.Detector(HEXA).run, [0.0, 0.001], np.zeros((2, 3)),
           [[1.0] * 6, [1.0, -5.0, 1, 1, 1, 1]])
    # Without an inertia the detector cannot be built: refused at construction.
    no_inertia = HEXA.to_dict()
    no_inertia.pop("inertia")
    raises(rf.AirframeError, "inertia", rf.Detector, rf.Airframe.from_dict(no_inertia))


def test_identify_errors(tmp_path):
    raises(rf.LogError, "cannot read", rf.identify, HEXA, tmp_path / "none.csv")
    raises(rf.LogError, "rows", rf.identify, HEXA, {"t": [0.0, 0.001], "wx": [0.0]})
    log = tmp_path / "short.csv"
    log.write_text("t,wx,wy,wz\n0,0,0,0\n")
    raises(rf.LogError, "vx", rf.identify, HEXA, log)
    raises(rf.LogError, "dict of arrays or a CSV path", rf.identify, HEXA, 42)


def test_scenario_and_campaign_errors():
    raises(rf.ScenarioError, "paper-case9", rf.simulate, "paper-case9")
    raises(rf.ScenarioError, "velocty", rf.simulate, "paper-case1", set={"noise.velocty": 0.04})
    raises(rf.ScenarioError, "noise.velocity", rf.simulate, "paper-case1", set=["noise.velocity=-1"])
    raises(rf.ScenarioError, "KEY=VALUE", rf.simulate, "paper-case1", set=["duration"])
    raises(rf.CampaignError, "A:B", rf.campaign, "paper-case1", seeds=5)
    raises(rf.CampaignError, "range of step 1", rf.campaign, "paper-case1", seeds=range(1, 6, 2))
    raises(rf.CampaignError, "jobs", rf.campaign, "paper-case1", jobs=0)


@pytest.mark.parametrize("call, kind, words", [
    (lambda: rf.simulate("paper-case1", set=["duration=-1"]), rf.ScenarioError, "set duration=-1"),
    (lambda: rf.simulate("paper-case1", set={"duration": -1}), rf.ScenarioError, "set duration=-1"),
    (lambda: rf.campaign("paper-case1", alpha=[1.5]), rf.CampaignError, "`alpha`"),
    (lambda: rf.campaign("paper-case1", rotors=[7]), rf.CampaignError, "`rotors`"),
    (lambda: rf.campaign("paper-case1", onset=[-1]), rf.CampaignError, "`onset`"),
    (lambda: rf.campaign("paper-case1", set={"seed": [1, 2]}), rf.CampaignError, "seeds A:B"),
])
def test_messages_name_the_python_arguments_not_cli_flags(call, kind, words):
    with pytest.raises(kind) as e:
        call()
    message = str(e.value)
    assert words in message and "--" not in message, message
