#!/usr/bin/env python3
"""Score a rotor-ftc fault decision on a set of RotorPy flights (see docs/src/peer-flights.md).

For every flight of FLIGHTS/flights.csv (written by peer_flights.py) runs
    BINARY identify AIRFRAME FLIGHTS/NAME.csv --out EST.csv [identify options]
reads the declarations `identify` prints ("fault: rotor R declared at t = T s ..., alpha|factor = F",
and "fault factors at the end: [...]"), and compares them with the truth in the manifest.

Per faulty flight: the true rotor declared at or after the onset ("found"), whether it is the first
declaration ("first") and the only rotor ever declared ("only"), the healthy rotors declared, any
declaration before the onset, the latency (first declaration of the true rotor minus the onset),
and |alpha_hat - alpha| with alpha_hat the factor printed at the declaration and the factor at the end.
Per fault-free flight: quiet (nothing declared) or what was declared. Totals per set and overall.

Every option this script does not know is passed to `identify` unchanged (also everything after
`--`), e.g. `--detector paper`, `--gyro-delay 0 --gyro-noise 0.005`.

Usage: peer_eval.py FLIGHTS --binary target/release/rotor-ftc [--airframe A.toml] [--sets A B]
                    [--only A01 B03] [--jobs 1] [--table OUT.md] [--csv OUT.csv] [identify options]
Exit status: 0 when every flight was evaluated, 1 when `identify` failed or printed what this cannot
read on some flight (listed), 2 on bad arguments or an unreadable manifest.
Stdlib only.
"""
import argparse
import csv
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor

NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf|NaN|nan"
DECLARED = re.compile(
    rf"^fault: rotors? (?P<rotors>[0-9|, ]+?) declared at t = (?P<t>{NUMBER}) s.*?(?:alpha|factor) = (?P<f>{NUMBER})")
FACTORS = re.compile(r"^fault factors at the end: \[(?P<list>[^\]]*)\]")
LATENCY_GOAL_S = 0.15
ALPHA_GOAL = 0.05
# Declarations listed per flight in the table (all are counted).
SHOWN = 6


class Unreadable(Exception):
    """identify printed a line about a declaration that this script cannot read."""


def parse_identify(stdout):
    """Declarations [(rotors (1-based tuple), time, factor)] and the end factors (list or None)."""
    declarations, factors = [], None
    for line in stdout.splitlines():
        line = line.strip()
        m = DECLARED.match(line)
        if m:
            rotors = tuple(int(r) for r in re.split(r"[|, ]+", m["rotors"].strip()) if r)
            declarations.append((rotors, float(m["t"]), float(m["f"])))
            continue
        m = FACTORS.match(line)
        if m:
            factors = [float(x) for x in m["list"].split(",") if x.strip()]
            continue
        if re.match(r"^fault: rotors? ", line):
            raise Unreadable(f"cannot read this declaration: {line!r}")
    return declarations, factors


def score(flight, declarations, factors):
    """The per-flight figures: a dict of the table's columns."""
    rotor = int(flight["rotor"]) if flight["rotor"] not in ("", None) else None
    every = [f"{'|'.join(map(str, r))}@{t:.3f}s({f:.3f})" for r, t, f in declarations]
    shown = every[:SHOWN] + ([f"... {len(every) - SHOWN} more"] if len(every) > SHOWN else [])
    out = {"name": flight["name"], "set": flight["set"], "n_decl": len(declarations),
           "declared": "; ".join(shown) or "-", "all_declared": "; ".join(every)}
    named = [r for rotors, _, _ in declarations for r in rotors]
    if rotor is None:
        out.update(truth="none", quiet=not declarations, healthy=sorted(set(named)), n_healthy=len(declarations))
        return out
    alpha, onset = float(flight["alpha"]), float(flight["onset"])
    after = [(rotors, t, f) for rotors, t, f in declarations if t >= onset]
    hits = [(t, f) for rotors, t, f in after if rotor in rotors]
    healthy = sorted({r for r in named if r != rotor})
    early = [d for d in declarations if d[1] < onset]
    out.update(truth=f"{rotor}@{onset:.3f}s({alpha:.3f})", found=bool(hits), early=len(early),
               first=bool(declarations) and not early and rotor in declarations[0][0], healthy=healthy,
               n_healthy=sum(1 for rotors, _, _ in declarations if rotors != (rotor,)))
    out["only"] = out["found"] and not healthy and not early
    if hits:
        t, f = hits[0]
        out["latency"] = t - onset
        out["err_decl"] = abs(f - alpha)
    if factors is not None and len(factors) >= rotor and out["found"]:
        out["err_end"] = abs(factors[rotor - 1] - alpha)
    return out


def run_one(flight, a, extra, work):
    """Run identify on one flight: (score dict, None) or (None, error text)."""
    log = os.path.join(a.flights, flight["name"] + ".csv")
    est = os.path.join(work, flight["name"] + ".est.csv")
    cmd = ["nice", a.binary, "identify", a.airframe, log, "--out", est, *extra]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        return None, f"exit {r.returncode}: {r.stderr.strip()[-300:]}"
    try:
        declarations, factors = parse_identify(r.stdout)
    except Unreadable as e:
        return None, str(e)
    return score(flight, declarations, factors), None


def fmt(x, digits=3):
    return "-" if x is None else f"{x:.{digits}f}"


def percentile(xs, p):
    """Nearest-rank percentile of a non-empty list."""
    s = sorted(xs)
    return s[min(len(s) - 1, max(0, math.ceil(p / 100 * len(s)) - 1))]


def totals(rows):
    """Summary lines (Markdown bullets) for a list of scored flights."""
    faulty = [r for r in rows if r["truth"] != "none"]
    free = [r for r in rows if r["truth"] == "none"]
    lines = []
    if faulty:
        n = len(faulty)
        lat = [r["latency"] for r in faulty if "latency" in r]
        e_end = [r["err_end"] for r in faulty if "err_end" in r]
        e_decl = [r["err_decl"] for r in faulty if "err_decl" in r]
        lines.append(f"faulty flights: {n}; right rotor found {sum(r['found'] for r in faulty)}/{n}, first "
                     f"{sum(r['first'] for r in faulty)}/{n}, right rotor and no other {sum(r['only'] for r in faulty)}/{n}; "
                     f"flights with a healthy rotor declared {sum(bool(r['healthy']) for r in faulty)}/{n} "
                     f"({sum(r['n_healthy'] for r in faulty)} declarations of a healthy rotor); "
                     f"flights with a declaration before the onset {sum(r['early'] > 0 for r in faulty)}/{n}; "
                     f"declarations per faulty flight: median {statistics.median(r['n_decl'] for r in faulty)}, "
                     f"max {max(r['n_decl'] for r in faulty)}")
        if lat:
            lines.append(f"latency from onset (s), over {len(lat)} found: median {fmt(statistics.median(lat))}, "
                         f"p95 {fmt(percentile(lat, 95))}, max {fmt(max(lat))}; "
                         f"<= {LATENCY_GOAL_S} s: {sum(x <= LATENCY_GOAL_S for x in lat)}/{n}")
        if e_end:
            lines.append(f"|alpha_hat - alpha| at the end: median {fmt(statistics.median(e_end))}, max {fmt(max(e_end))}, "
                         f"<= {ALPHA_GOAL}: {sum(x <= ALPHA_GOAL for x in e_end)}/{n}; at the declaration: median "
                         f"{fmt(statistics.median(e_decl))}, max {fmt(max(e_decl))}")
    if free:
        lines.append(f"fault-free flights: {len(free)}; quiet {sum(r['quiet'] for r in free)}/{len(free)} "
                     f"({sum(r['n_healthy'] for r in free)} declarations)")
    return [f"- {x}" for x in lines]


def table(rows, manifest, errors, header):
    """The whole report as Markdown."""
    out = [header, "", "| flight | set | truth rotor@onset(alpha) | declared rotor@t(factor) | # | found | first | only | "
           "healthy declared | latency s | abs err alpha decl | abs err alpha end | conditions |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    yes = {True: "yes", False: "no"}
    for r in rows:
        f = manifest[r["name"]]
        cond = "calm" if f["aero"] in ("0", 0, "") else f"aero, wind {f['wind']}, turb {f['turbulence']}"
        cond += f", gyro noise {f['gyro_noise']}"
        if r["truth"] == "none":
            out.append(f"| {r['name']} | {r['set']} | none | {r['declared']} | {r['n_decl']} | | | {'quiet' if r['quiet'] else 'NOT quiet'} | "
                       f"{','.join(map(str, r['healthy'])) or '-'} | | | | {cond} |")
        else:
            out.append(f"| {r['name']} | {r['set']} | {r['truth']} | {r['declared']} | {r['n_decl']} | {yes[r['found']]} | "
                       f"{yes[r['first']]} | {yes[r['only']]} | {','.join(map(str, r['healthy'])) or '-'} | "
                       f"{fmt(r.get('latency'))} | {fmt(r.get('err_decl'))} | {fmt(r.get('err_end'))} | {cond} |")
    out.append("")
    for s in sorted({r["set"] for r in rows}):
        out.append(f"Set {s}:")
        out += totals([r for r in rows if r["set"] == s])
    if len({r["set"] for r in rows}) > 1:
        out.append("All sets:")
        out += totals(rows)
    for name, e in errors:
        out.append(f"- ERROR {name}: {e}")
    return "\n".join(out) + "\n"


def write_atomic(path, text, inputs):
    real = os.path.realpath(path)
    if real in {os.path.realpath(p) for p in inputs}:
        sys.exit(f"peer_eval.py: {path}: is an input; choose another output file")
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(real) or ".", prefix=".peer_eval.")
    with os.fdopen(fd, "w", newline="") as fh:
        fh.write(text)
    os.replace(tmp, real)


def main():
    argv = sys.argv[1:]
    forced = []
    if "--" in argv:
        i = argv.index("--")
        argv, forced = argv[:i], argv[i + 1:]
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter,
                                allow_abbrev=False)
    p.add_argument("flights", help="the directory with flights.csv and the logs")
    p.add_argument("--binary", required=True, help="the rotor-ftc executable to evaluate")
    p.add_argument("--airframe", help="default: FLIGHTS/airframe.toml")
    p.add_argument("--sets", nargs="+", help="only these sets (default: all in the manifest)")
    p.add_argument("--only", nargs="+", help="only these flights")
    p.add_argument("--jobs", type=int, default=1, help="identify runs at a time (default 1: the machine is shared)")
    p.add_argument("--table", help="also write the Markdown report here")
    p.add_argument("--csv", help="also write one row per flight here")
    a, extra = p.parse_known_args(argv)
    extra += forced
    a.airframe = a.airframe or os.path.join(a.flights, "airframe.toml")
    manifest_path = os.path.join(a.flights, "flights.csv")
    for path, what in [(manifest_path, "the manifest"), (a.airframe, "the airframe"), (a.binary, "the binary")]:
        if not os.path.isfile(path):
            print(f"peer_eval.py: {path}: {what} does not exist", file=sys.stderr)
            sys.exit(2)
    if a.jobs < 1:
        print("peer_eval.py: --jobs: expected a whole number >= 1", file=sys.stderr)
        sys.exit(2)
    with open(manifest_path, newline="") as fh:
        manifest = {r["name"]: r for r in csv.DictReader(fh)}
    need = {"name", "set", "rotor", "alpha", "onset", "aero", "wind", "turbulence", "gyro_noise"}
    some = next(iter(manifest.values()), {})
    if not need <= set(some):
        print(f"peer_eval.py: {manifest_path}: expected the columns {sorted(need)}", file=sys.stderr)
        sys.exit(2)
    flights = [f for f in manifest.values() if (not a.sets or f["set"] in a.sets) and (not a.only or f["name"] in a.only)
               and os.path.isfile(os.path.join(a.flights, f["name"] + ".truth.csv"))]
    missing = [f["name"] for f in manifest.values() if (not a.sets or f["set"] in a.sets)
               and (not a.only or f["name"] in a.only) and f not in flights]
    if not flights:
        print("peer_eval.py: no flight selected has its log yet", file=sys.stderr)
        sys.exit(2)
    with tempfile.TemporaryDirectory(prefix="peer_eval.") as work:
        with ThreadPoolExecutor(max_workers=a.jobs) as pool:
            results = list(pool.map(lambda f: run_one(f, a, extra, work), flights))
    rows = [r for r, _ in results if r is not None]
    errors = [(f["name"], e) for f, (_, e) in zip(flights, results) if e is not None]
    header = (f"`{os.path.basename(a.binary)} identify AIRFRAME LOG {' '.join(extra)}` on {len(flights)} RotorPy "
              f"flights of {a.flights}" + (f" ({len(missing)} in the manifest not flown yet: {' '.join(missing)})"
                                           if missing else ""))
    report = table(rows, manifest, errors, header)
    print(report, end="")
    inputs = [manifest_path, a.airframe, a.binary] + [os.path.join(a.flights, f["name"] + ".csv") for f in flights]
    if a.table:
        write_atomic(a.table, report, inputs)
    if a.csv:
        cols = ["name", "set", "truth", "all_declared", "n_decl", "found", "first", "only", "early", "healthy", "n_healthy",
                "quiet", "latency", "err_decl", "err_end"]
        lines = [",".join(cols)]
        for r in rows:
            cell = lambda v: "" if v is None else ("|".join(map(str, v)) if isinstance(v, list) else str(v))
            lines.append(",".join(f'"{cell(r.get(c))}"' if c == "all_declared" else cell(r.get(c)) for c in cols))
        write_atomic(a.csv, "\n".join(lines) + "\n", inputs)
    sys.exit(1 if errors else 0)


if __name__ == "__main__":
    main()
