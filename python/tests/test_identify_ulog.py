"""identify() on a PX4 ULog (`simulate` with a `[ulog]` table writes `flight_log.ulg`) is
`rotor-ftc identify`'s EST file on it, and names the faulty rotor."""

import numpy as np
import pytest

import rotor_ftc as rf

from test_detector import read_csv
from test_errors import raises

X8 = rf.Airframe.preset("x8-octorotor")

# The X8 hovering under the paper's noise, delays and mismatch; rotor 3 keeps 40 % of its
# effect from 1.5 s; the ULog at 1 kHz with jittered steps (as tests/ulog_flights.rs).
SCENARIO = """airframe = "x8-octorotor"
duration = 2.5
step = 0.0005
seed = 3
[trajectory]
kind = "hover"
position = [0.0, 0.0, -2.0]
yaw_deg = 0.0
[ulog]
rate = 1000.0
attitude_rate = 250.0
velocity_rate = 50.0
motor_rate = 500.0
jitter = 0.3
[[fault]]
rotor = 3
alpha = 0.4
time = 1.5
"""


@pytest.fixture(scope="module")
def ulog_flight(cli, tmp_path_factory):
    d = tmp_path_factory.mktemp("ulog")
    (d / "s.toml").write_text(SCENARIO)
    cli("simulate", d / "s.toml", "--no-ftc", "--out", d / "out")
    cli("identify", "x8-octorotor", d / "out" / "flight_log.ulg", "--out", d / "est.csv")
    return d / "out" / "flight_log.ulg", read_csv(d / "est.csv")


def test_identify_on_a_ulog_names_the_faulty_rotor_as_the_cli(ulog_flight):
    path, est = ulog_flight
    got = rf.identify(X8, path)
    assert list(got) == ["t", "tau_x", "tau_y", "tau_z", "thrust", "fault_rotor", "alpha"]
    for name in got:
        np.testing.assert_array_equal(got[name], est[name], err_msg=name)
    named = np.nonzero(got["fault_rotor"])[0]
    assert named.size > 0, "no rotor named"
    assert set(got["fault_rotor"][named[0]:]) == {3}
    assert 1.5 < got["t"][named[0]] <= 1.6
    assert abs(got["alpha"][-1] - 0.4) < 0.05
    # Hover thrust about the X8's weight before the fault.
    before = got["t"] < 1.4
    assert abs(np.mean(got["thrust"][before & (got["t"] > 1.0)]) / (9.81 * X8.mass) - 1.0) < 0.05


def test_identify_refuses_a_file_that_is_not_a_ulog(tmp_path):
    fake = tmp_path / "flight.ulg"
    fake.write_text("t,wx,wy,wz\n0,0,0,0\n")
    e = raises(rf.LogError, "flight.ulg", rf.identify, X8, fake)
    assert "ULog" in str(e)
    binary = tmp_path / "flight.bin"
    binary.write_bytes(b"\x00\xff\x10 not a log")
    raises(rf.LogError, "neither a ULog .* nor a CSV log", rf.identify, X8, binary)
