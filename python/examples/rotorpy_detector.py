#!/usr/bin/env python3
"""The fault detector inside a RotorPy simulation loop, step by step.

RotorPy (an independent open-source multirotor simulator, `pip install rotorpy==3.0.0`)
flies the paper's hexarotor with its own SE(3) controller and first-order motors; at every
1 ms step this script hands `rotor_ftc.Detector` the gyro reading (FRD frame, with white
noise), the commanded effect (the squared commanded rotor speeds) and the accelerometer's
specific force (FRD, from RotorPy's own state derivative: the thrust confirmation), and
prints every event as it happens (declared, refined, withdrawn, settled). Rotor 3 keeps
half its effect from 6.2 s.

The vehicle set-up (the hexarotor in RotorPy, the fault, the frames) is the project's
RotorPy cross-check, `rotorpy_flight.py`; its airframe for rotor-ftc is `rotorpy_hexa.toml`
beside it (`--peer DIR`, default `../shared/peer`). Run from the repository root:

    python python/examples/rotorpy_detector.py [--peer ../shared/peer] [--duration 10]

The world here is RotorPy's, not this project's simulator: the detector is told the
nominal airframe, RotorPy's log has no sensor delay (gyro_delay=0), and the detector's
motor model (second order, 30 rad/s) is not RotorPy's (first order, 20 ms). `--no-accel`
feeds the gyro alone. The last line is the verdict (`truth: ...; declared: [...]`).
"""
import argparse
import pathlib
import sys
import time

import numpy as np

import rotor_ftc as rf


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--peer", default="../shared/peer", help="folder of rotorpy_flight.py and rotorpy_hexa.toml")
    p.add_argument("--duration", type=float, default=10.0)
    p.add_argument("--rotor", type=int, default=3, help="faulty rotor, 1..6")
    p.add_argument("--alpha", type=float, default=0.5)
    p.add_argument("--onset", type=float, default=6.2)
    p.add_argument("--gyro-noise", type=float, default=0.001)
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--no-accel", action="store_true", help="no specific force: the gyro alone")
    p.add_argument("--quiet", action="store_true", help="print declarations and withdrawals only")
    a = p.parse_args()

    peer = pathlib.Path(a.peer).resolve()
    sys.path.insert(0, str(peer))
    import rotorpy_flight as flight                    # the hexarotor in RotorPy (frames, fault, set-up)
    from rotorpy.trajectories.minsnap import MinSnap
    from scipy.spatial.transform import Rotation

    params = flight.hexa_params()
    n = params["num_rotors"]
    dt = 1e-3
    vehicle = flight.FaultyMultirotor(params, a.rotor - 1, a.alpha, a.onset, aero=False)
    control = flight.controller(params)
    path = flight.PATHS[0]
    trajectory = MinSnap(points=path, v_avg=1.5, verbose=False)
    hover = np.sqrt(params["mass"] * 9.81 / n / params["k_eta"])
    state = {"x": path[0].astype(float), "v": np.zeros(3), "q": np.array([0, 0, 0, 1.0]), "w": np.zeros(3),
             "wind": np.zeros(3), "rotor_speeds": np.full(n, hover)}
    gravity = np.array([0.0, 0.0, -9.81])               # RotorPy's world frame is z-up

    airframe = rf.Airframe.from_file(peer / "rotorpy_hexa.toml")
    detector = rf.Detector(airframe, gyro_delay=0.0, gyro_noise=a.gyro_noise)
    rng = np.random.default_rng(a.seed)
    steps = int(round(a.duration / dt))
    spent = 0.0
    counts = {}
    for k in range(steps + 1):
        t = k * dt
        cmd = control.update(t, state, trajectory.update(t))["cmd_motor_speeds"]
        cmd = np.clip(cmd, 0.0, params["rotor_speed_max"])
        omega = flight.C @ state["w"] + rng.normal(0.0, a.gyro_noise, 3)    # the gyro, FRD
        force = None
        if not a.no_accel:
            # The accelerometer: (v' - g) in the body frame, FLU -> FRD, at this instant.
            vdot = vehicle.statedot(state, {"cmd_motor_speeds": cmd}, dt)["vdot"]
            body = Rotation.from_quat(state["q"]).as_matrix().T @ (vdot - gravity)
            force = flight.C @ body
        start = time.perf_counter()
        event = detector.update(t, omega, cmd ** 2, force)                 # effect W = speed^2
        spent += time.perf_counter() - start
        if event is not None:
            counts[event["event"]] = counts.get(event["event"], 0) + 1
            if not a.quiet or event["event"] in ("declared", "withdrawn"):
                extra = f", onset estimate {event['onset']:.3f} s" if event["event"] == "declared" else ""
                extra += f", sd {event['sd']:.1e}" if event["event"] == "settled" else ""
                print(f"t = {t:6.3f} s: rotor {event['rotor']} {event['event']}, factor {event['factor']:.3f}{extra}")
        state = vehicle.step(state, {"cmd_motor_speeds": cmd}, dt)
    factors = ", ".join(f"{f:.3f}" for f in detector.factors)
    est = detector.estimates
    print(f"{steps + 1} steps, {'gyro and accelerometer' if not a.no_accel else 'gyro alone'}; events: {counts}")
    print(f"the detector's factors at the end: [{factors}]")
    print(f"estimates: noise scale {est['noise_scale']:.5f} rad/s, disturbance "
          f"({', '.join(f'{x:.3f}' for x in est['disturbance'])}) rad/s^2")
    print(f"Detector.update: {1e6 * spent / (steps + 1):.2f} us per call from Python (this machine)")
    truth = f"rotor {a.rotor} at {a.alpha} from {a.onset} s"
    named = [d["rotor"] for d in detector.declarations]
    print(f"truth: {truth}; declared: {named if named else 'none'}")


if __name__ == "__main__":
    main()
