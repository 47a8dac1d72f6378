#!/usr/bin/env python3
"""A set of RotorPy hexarotor flights for rotor-ftc, drawn from stated seeds.

Writes DIR/flights.csv (the manifest: one row per flight, everything that made it) and runs
`rotorpy_flight.py` (../shared/peer/) for every flight whose log is not there yet, at most
--jobs at a time, each under `nice`. Stdlib only; RotorPy runs in the Python given by --python.

Sets (each flight's parameters are drawn by random.Random(SET_SEED); flight k of a set has
RotorPy seed SET_SEED + k, which also seeds its gyro noise, bias, vibration phase and wind):
  A  calm: 10 flights, 8 with a loss on a random rotor (alpha U[0.2, 0.7], onset U[4, 10] s),
     2 fault-free; no aerodynamics, no wind; gyro noise 0.005 rad/s.
  B  real sky: 12 flights, 8 faulty, 4 fault-free; --aero, mean wind U[2, 4] m/s,
     turbulence U[0.5, 1.5] m/s, gyro noise U[0.003, 0.005], gyro bias sd 0.01, vibration 0.002.
  C  calm, fault-free: 10 more fault-free flights as in A (the false-alarm figure).
  D  real sky, fault-free: 10 more fault-free flights as in B (the false-alarm figure).
Paths alternate between RotorPy paths 0 and 1; every flight lasts 14 s. The airframe for
`rotor-ftc identify`, rotorpy_hexa.toml beside the flight script, is copied to DIR/airframe.toml.

Several runners may share DIR: a flight being flown is locked (DIR/NAME.lock), the others skip it.

Usage: peer_flights.py DIR --python VENV/bin/python --flight-script rotorpy_flight.py [--sets A B] [--jobs 2]
"""
import argparse
import csv
import os
import random
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

FIELDS = ["name", "set", "rotor", "alpha", "onset", "aero", "wind", "turbulence", "gyro_noise", "gyro_bias",
          "vibration", "path", "duration", "seed"]

# set name -> (set seed, faulty flights, fault-free flights, real sky?)
SETS = {"A": (101, 8, 2, False), "B": (201, 8, 4, True), "C": (301, 0, 10, False), "D": (401, 0, 10, True)}
DURATION = 14.0


def plan(set_name):
    """The flights of one set, in order: faulty ones first, then the fault-free ones."""
    seed, faulty, fault_free, sky = SETS[set_name]
    draw = random.Random(seed)
    flights = []
    for k in range(faulty + fault_free):
        f = {"name": f"{set_name}{k + 1:02d}", "set": set_name, "seed": seed + k, "path": k % 2,
             "duration": DURATION, "rotor": "", "alpha": "", "onset": ""}
        if k < faulty:
            f["rotor"] = draw.randint(1, 6)
            f["alpha"] = round(draw.uniform(0.2, 0.7), 3)
            f["onset"] = round(draw.uniform(4.0, 10.0), 3)
        if sky:
            f.update(aero=1, wind=round(draw.uniform(2.0, 4.0), 3), turbulence=round(draw.uniform(0.5, 1.5), 3),
                     gyro_noise=round(draw.uniform(0.003, 0.005), 4), gyro_bias=0.01, vibration=0.002)
        else:
            f.update(aero=0, wind=0.0, turbulence=0.0, gyro_noise=0.005, gyro_bias=0.0, vibration=0.0)
        flights.append(f)
    return flights


def command(f, python, script, out_dir):
    """The rotorpy_flight.py command line that makes flight `f`."""
    cmd = ["nice", python, script, os.path.join(out_dir, f["name"]), "--seed", str(f["seed"]),
           "--path", str(f["path"]), "--duration", str(f["duration"]), "--gyro-noise", str(f["gyro_noise"]),
           "--gyro-bias", str(f["gyro_bias"]), "--vibration", str(f["vibration"]), "--wind", str(f["wind"]),
           "--turbulence", str(f["turbulence"])]
    if f["rotor"] != "":
        cmd += ["--rotor", str(f["rotor"]), "--alpha", str(f["alpha"]), "--onset", str(f["onset"])]
    if f["aero"]:
        cmd.append("--aero")
    return cmd


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dir", help="where the flights and flights.csv go")
    p.add_argument("--python", required=True, help="a Python with rotorpy==3.0.0")
    p.add_argument("--flight-script", required=True, help="rotorpy_flight.py")
    p.add_argument("--sets", nargs="+", default=["A", "B"], choices=sorted(SETS))
    p.add_argument("--jobs", type=int, default=2)
    a = p.parse_args()
    if a.jobs < 1:
        sys.exit("peer_flights.py: --jobs: expected a whole number >= 1")
    os.makedirs(a.dir, exist_ok=True)
    airframe = os.path.join(os.path.dirname(os.path.abspath(a.flight_script)), "rotorpy_hexa.toml")
    if os.path.isfile(airframe) and not os.path.exists(os.path.join(a.dir, "airframe.toml")):
        shutil.copyfile(airframe, os.path.join(a.dir, "airframe.toml"))
    manifest = os.path.join(a.dir, "flights.csv")
    rows = {}
    if os.path.exists(manifest):
        with open(manifest, newline="") as fh:
            rows = {r["name"]: r for r in csv.DictReader(fh)}
    flights = [f for s in a.sets for f in plan(s)]
    for f in flights:
        rows[f["name"]] = f
    tmp = manifest + ".tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for name in sorted(rows):
            w.writerow({k: rows[name][k] for k in FIELDS})
    os.replace(tmp, manifest)
    # Round robin over the sets (A01, B01, A02, ...), so that an interrupted run has some of each.
    by_set = [[f for f in flights if f["set"] == s] for s in a.sets]
    order = [f for k in range(max(map(len, by_set))) for group in by_set if k < len(group) for f in [group[k]]]

    def fly(f):
        """Fly `f` unless its log is there or another runner holds its lock: 0 (done or skipped) or failed."""
        base = os.path.join(a.dir, f["name"])
        if os.path.exists(base + ".truth.csv"):
            return None
        try:
            os.close(os.open(base + ".lock", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        except FileExistsError:
            print(f"{f['name']}: another runner holds {base}.lock (delete it if none does)", flush=True)
            return None
        try:
            r = subprocess.run(command(f, a.python, a.flight_script, a.dir), capture_output=True, text=True)
        finally:
            os.remove(base + ".lock")
        status = "ok" if r.returncode == 0 else f"FAILED ({r.returncode}): {r.stderr.strip()[-400:]}"
        print(f"{f['name']}: {status}", flush=True)
        return r.returncode

    with ThreadPoolExecutor(max_workers=a.jobs) as pool:
        codes = list(pool.map(fly, order))
    flown = [c for c in codes if c is not None]
    failed = sum(1 for c in flown if c != 0)
    print(f"{len(codes) - len(flown)} flights there or taken, {len(flown) - failed} flown, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
