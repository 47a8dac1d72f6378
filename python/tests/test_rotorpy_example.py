"""The RotorPy-in-the-loop example (python/examples/rotorpy_detector.py), run when RotorPy
is installed (and the project's RotorPy set-up, shared/peer, is beside the clone); skipped
otherwise. A short flight: rotor 3 at alpha 0.5 from 2.5 s, 4 s in all (about 15 s)."""

import importlib.util
import os
import pathlib
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
PEER = pathlib.Path(os.environ.get("ROTOR_FTC_PEER", REPO.parent / "shared" / "peer"))


@pytest.mark.skipif(importlib.util.find_spec("rotorpy") is None, reason="RotorPy is not installed")
@pytest.mark.skipif(not (PEER / "rotorpy_flight.py").is_file(), reason=f"no RotorPy set-up at {PEER}")
def test_the_rotorpy_example_names_the_faulty_rotor():
    out = subprocess.run(
        [sys.executable, str(REPO / "python" / "examples" / "rotorpy_detector.py"), "--peer", str(PEER),
         "--duration", "4", "--onset", "2.5", "--quiet"],
        capture_output=True, text=True, timeout=600,
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert lines[-1] == "truth: rotor 3 at 0.5 from 2.5 s; declared: [3]", out.stdout
    declared = [line for line in lines if "rotor 3 declared" in line]
    assert declared and 2.5 < float(declared[0].split()[2]) < 2.6, out.stdout
