#!/usr/bin/env python3
"""How much torque RotorPy applies that the allocation model A diag(s) W̄ (commanded speeds, the
true fault s) does not explain: per flight of a peer_flights.py set, the residual torque averaged
over 0.1 s windows (t >= 1 s), its RMS and largest norm, N·m. Stdlib only.

Usage: peer_residual.py FLIGHTS [--sets B] [--window 0.1]
The airframe is FLIGHTS/airframe.toml, read for its rotors' positions, spins and coefficients
(thrust along body -z: the TOML's `[[rotor]]` tables with position, spin, thrust_coefficient,
torque_coefficient)."""
import argparse
import csv
import math
import os
import re


def rotors(path):
    """[(x, y, z), spin (+1 ccw), k_t, k_d] per [[rotor]] of a rotor-ftc airframe TOML (this subset)."""
    out = []
    for block in open(path).read().split("[[rotor]]")[1:]:
        pos = [float(v) for v in re.search(r"position\s*=\s*\[([^\]]*)\]", block)[1].split(",")]
        spin = 1.0 if re.search(r'spin\s*=\s*"(\w+)"', block)[1] == "ccw" else -1.0
        kt = float(re.search(r"thrust_coefficient\s*=\s*(\S+)", block)[1])
        kd = float(re.search(r"torque_coefficient\s*=\s*(\S+)", block)[1])
        out.append((pos, spin, kt, kd))
    return out


def torque_columns(rs):
    """Torque rows of the allocation matrix: k_t r × a − s k_d a with a = (0, 0, −1)."""
    cols = []
    for (x, y, z), spin, kt, kd in rs:
        a = (0.0, 0.0, -1.0)
        cross = (y * a[2] - z * a[1], z * a[0] - x * a[2], x * a[1] - y * a[0])
        cols.append([kt * cross[k] - spin * kd * a[k] for k in range(3)])
    return cols


def residuals(flights, flight, cols, window):
    """Window means of applied minus modelled torque, [(t_start, (x, y, z))]."""
    rotor = int(flight["rotor"]) if flight["rotor"] else None
    alpha = float(flight["alpha"]) if rotor else 1.0
    onset = float(flight["onset"]) if rotor else math.inf
    base = os.path.join(flights, flight["name"])
    with open(base + ".csv") as log, open(base + ".truth.csv") as truth:
        lr, tr = csv.DictReader(log), csv.DictReader(truth)
        out, acc, n, start = [], [0.0, 0.0, 0.0], 0, None
        for row, tru in zip(lr, tr):
            t = float(row["t"])
            if t < 1.0:
                continue
            if start is None:
                start = t
            w = [float(row[f"cmd{i + 1}"]) ** 2 for i in range(len(cols))]
            if rotor and t >= onset:
                w[rotor - 1] *= alpha
            for k, name in enumerate(("tau_x", "tau_y", "tau_z")):
                acc[k] += float(tru[name]) - sum(cols[i][k] * w[i] for i in range(len(cols)))
            n += 1
            if t - start >= window - 1e-9:
                out.append((start, tuple(a / n for a in acc)))
                acc, n, start = [0.0, 0.0, 0.0], 0, None
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("flights")
    p.add_argument("--sets", nargs="+")
    p.add_argument("--window", type=float, default=0.1)
    a = p.parse_args()
    cols = torque_columns(rotors(os.path.join(a.flights, "airframe.toml")))
    with open(os.path.join(a.flights, "flights.csv")) as fh:
        manifest = [f for f in csv.DictReader(fh) if not a.sets or f["set"] in a.sets]
    print(f"| flight | world | windows of {a.window} s | RMS x, y, z (N m) | largest norm (N m) at t (s) |")
    print("|---|---|---|---|---|")
    for f in manifest:
        if not os.path.exists(os.path.join(a.flights, f["name"] + ".truth.csv")):
            continue
        r = residuals(a.flights, f, cols, a.window)
        rms = [math.sqrt(sum(v[k] ** 2 for _, v in r) / len(r)) for k in range(3)]
        t, worst = max(((t, math.sqrt(sum(x * x for x in v))) for t, v in r), key=lambda tv: tv[1])
        world = "calm" if f["aero"] in ("0", "") else f"aero, wind {f['wind']}, turb {f['turbulence']}"
        print(f"| {f['name']} | {world} | {len(r)} | {rms[0]:.3f}, {rms[1]:.3f}, {rms[2]:.3f} | {worst:.3f} at {t:.1f} |")


if __name__ == "__main__":
    main()
