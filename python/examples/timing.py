#!/usr/bin/env python3
"""What a call costs from Python (the figures of docs/src/python.md), measured with timeit.

    python python/examples/timing.py

Goals: one Detector.update <= 3 us; Detector.run over 10^6 rows <= 0.5 s; isolate_batch
of 10^5 rows <= 0.2 s. Each figure is the best of several repeats (the least disturbed by
other load on the machine). The data are synthetic hover rows of the paper's hexarotor
(gyro noise only, no fault): the detector's fault-free path, which is most of a flight.
"""
import timeit

import numpy as np

import rotor_ftc as rf

hexa = rf.Airframe.preset("paper-hexarotor")
rng = np.random.default_rng(1)
rows = 10**6
t = np.arange(rows) * 1e-3
omega = rng.normal(0.0, 1e-3, (rows, 3))
effect = np.full((rows, 6), 1.5e5) * (1 + 1e-3 * rng.standard_normal((rows, 6)))

# One update: rows prepared beforehand (Python floats and numpy row views), fed to a
# fresh detector in a plain loop; the loop's own cost is included.
calls = 20000
ts = t[: 5 * calls].tolist()
oms = list(omega[: 5 * calls])
efs = list(effect[: 5 * calls])


def updates(detector, first):
    update = detector.update
    for k in range(first, first + calls):
        update(ts[k], oms[k], efs[k])


det = rf.Detector(hexa)
update_us = min(timeit.timeit(lambda: updates(det, r * calls), number=1) for r in range(5)) / calls * 1e6

run_s = min(timeit.repeat(lambda: rf.Detector(hexa).run(t, omega, effect), number=1, repeat=3))

A = hexa.allocation_matrix()
m = 10**5
W = rng.uniform(5e4, 3e5, (m, 6))
actual = W.copy()
actual[np.arange(m), rng.integers(0, 6, m)] *= rng.uniform(0, 1, m)
wrenches = actual @ A.T
batch_s = min(timeit.repeat(lambda: rf.isolate_batch(hexa, W, wrenches), number=1, repeat=3))

print("| call | measured | goal |")
print("|---|---|---|")
print(f"| `Detector.update`, one row | {update_us:.2f} us | <= 3 us |")
print(f"| `Detector.run`, 10^6 rows | {run_s:.3f} s | <= 0.5 s |")
print(f"| `isolate_batch`, 10^5 rows | {batch_s:.3f} s | <= 0.2 s |")
