"""Reference numbers for `tests/world_aero.rs`: RotorPy 3.0's aerodynamic wrench.

Run with RotorPy 3.0 installed (`python3 -m venv venv && venv/bin/pip install rotorpy==3.0.0`):
    venv/bin/python tests/data/make_aero_fixture.py > tests/data/rotorpy_aero_wrench.csv

It evaluates `Multirotor.compute_body_wrench` of a hexarotor (RotorPy's FLU body frame;
rotors as in the paper's eq. (35) at radius 0.45 m, hubs `HUB` m above the centre of mass)
on 20 random states, with aerodynamics on and off, and writes the difference (the
aerodynamic part: parasitic drag, rotor drag H, translational lift, blade flapping and
their moments) with the state, all in RotorPy's FLU frame. The Rust test converts to FRD.
"""
import sys
import types

import numpy as np

_torch = types.ModuleType("torch")          # only RotorPy's batched classes need torch
_torch.tensor = lambda *a, **k: None
sys.modules["torch"] = _torch
from rotorpy.vehicles.multirotor import Multirotor  # noqa: E402
from rotorpy.vehicles.hummingbird_params import quad_params as hummingbird  # noqa: E402
del sys.modules["torch"]

HUB = 0.05
COEFFICIENTS = dict(c_Dx=0.035, c_Dy=0.035, c_Dz=0.07, k_d=1.2e-3, k_z=2.3e-3, k_h=0.03, k_flap=1.0e-5)


def params():
    th = np.radians([30, -30, -90, -150, 150, 90])             # FRD angles from the nose to the right
    pos = {f"r{i+1}": np.array([0.45 * np.cos(t), -0.45 * np.sin(t), HUB]) for i, t in enumerate(th)}
    p = dict(hummingbird)
    p.update(mass=6.05, Ixx=0.226249, Iyy=0.224466, Izz=0.354769, num_rotors=6, rotor_pos=pos,
             rotor_directions=np.array([-1, 1, -1, 1, -1, 1]), k_eta=6.5e-5, k_m=1.7e-6, tau_m=0.02,
             rotor_speed_min=0, rotor_speed_max=625)
    p.update(COEFFICIENTS)
    return p


def main():
    rng = np.random.default_rng(16)
    inv = np.linalg.inv
    np.linalg.inv = np.linalg.pinv            # its control-allocation inverse is 4x4 only; unused here
    on = Multirotor(params(), aero=True)
    off = Multirotor(params(), aero=False)
    np.linalg.inv = inv
    cols = ["wx", "wy", "wz", "vx", "vy", "vz"] + [f"rotor{i+1}" for i in range(6)] + \
           ["fx", "fy", "fz", "mx", "my", "mz"]
    print("# RotorPy 3.0 Multirotor.compute_body_wrench, aero on minus aero off, FLU; made by make_aero_fixture.py")
    print(",".join(cols))
    for _ in range(20):
        w = rng.normal(0, 1.0, 3)
        v = rng.normal(0, 5.0, 3)
        speeds = rng.uniform(200, 600, 6)
        f1, m1 = on.compute_body_wrench(w, speeds, v)
        f0, m0 = off.compute_body_wrench(w, speeds, v)
        row = list(w) + list(v) + list(speeds) + list(f1 - f0) + list(m1 - m0)
        print(",".join(repr(float(x)) for x in row))


if __name__ == "__main__":
    main()
