#!/usr/bin/env python3
"""A small fault campaign from Python, and its heat map (Jupyter-friendly: run the cells).

Flies the paper's case 2 (this project's simulator, the loop told the 0.8x mismatched
model) for every rotor x fault factor at one onset, and shows, per (rotor, alpha), whether
the fault-tolerant loop named the right rotor and how far its factor estimate is from the
truth. With matplotlib installed the heat map is drawn (and saved with --out); without it,
the table is printed. pandas, when installed, makes the rows a DataFrame.

    python python/examples/campaign_heatmap.py [--out heatmap.png] [--duration 16]
"""
# %%
import argparse

import numpy as np

import rotor_ftc as rf

p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
p.add_argument("--out", help="save the figure here (PNG/SVG)")
p.add_argument("--duration", type=float, default=16.0, help="flight time per run, s")
p.add_argument("--alpha", default="0,0.25,0.5,0.75", help="fault factors")
a, _ = p.parse_known_args()

# %% Fly: every rotor x alpha at onset 10 s, one seed, with the fault-tolerant loop.
rows = rf.campaign("paper-case2", rotors="all", alpha=a.alpha, onset=[10.0], seeds="1:1",
                   set={"duration": a.duration})
records = rows.to_dict("records") if hasattr(rows, "to_dict") else rows
faulty = [r for r in records if r["rotor"] != 0]
rotors = sorted({r["rotor"] for r in faulty})
alphas = sorted({r["alpha"] for r in faulty})

# %% The heat map: |alpha_hat - alpha| where the right rotor was named, NaN otherwise.
error = np.full((len(rotors), len(alphas)), np.nan)
for r in faulty:
    if r["isolated_rotor"] == r["rotor"] and r["alpha_hat"] is not None:
        error[rotors.index(r["rotor"]), alphas.index(r["alpha"])] = abs(r["alpha_hat"] - r["alpha"])
named = sum(r["isolated_rotor"] == r["rotor"] for r in faulty)
print(f"{len(records)} runs; the right rotor named in {named} of {len(faulty)} faults")
print("|alpha_hat - alpha| (rows: rotor 1..n; columns: alpha " + ", ".join(map(str, alphas)) + ")")
for i, rotor in enumerate(rotors):
    print(f"  rotor {rotor}: " + "  ".join("   -   " if np.isnan(x) else f"{x:.1e}" for x in error[i]))

try:
    import matplotlib

    if a.out:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None
    print("(matplotlib is not installed: no figure)")

if plt is not None:
    fig, ax = plt.subplots(figsize=(5, 4))
    im = ax.imshow(error, origin="lower", aspect="auto", cmap="viridis")
    ax.set_xticks(range(len(alphas)), [f"{x:g}" for x in alphas])
    ax.set_yticks(range(len(rotors)), [str(r) for r in rotors])
    ax.set_xlabel("fault factor alpha")
    ax.set_ylabel("faulty rotor")
    ax.set_title("paper-case2: |alpha_hat - alpha| (blank: not named)")
    fig.colorbar(im, ax=ax)
    if a.out:
        fig.savefig(a.out, dpi=120, bbox_inches="tight")
        print(f"wrote {a.out}")
    else:
        plt.show()
