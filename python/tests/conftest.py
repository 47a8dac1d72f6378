"""Shared fixtures: the rotor-ftc command-line binary the bindings are compared with.

The binary is `$ROTOR_FTC_CLI` when set (`.ci/run` sets it to the release build), else
`target/release/rotor-ftc` of this checkout. A missing binary fails the tests that need
it (it is never skipped silently).
"""

import json
import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def cli_path():
    path = pathlib.Path(os.environ.get("ROTOR_FTC_CLI", REPO / "target" / "release" / "rotor-ftc"))
    if not path.is_file():
        pytest.fail(f"the rotor-ftc binary is not at {path}: build it (cargo build --release) or set ROTOR_FTC_CLI")
    return path


@pytest.fixture(scope="session")
def cli(cli_path):
    """Run the CLI; returns the CompletedProcess (stdout and stderr as text)."""

    def run(*args, ok=(0,)):
        out = subprocess.run([str(cli_path), *map(str, args)], capture_output=True, text=True, cwd=REPO)
        assert out.returncode in ok, f"rotor-ftc {' '.join(map(str, args))}: exit {out.returncode}\n{out.stderr}"
        return out

    return run


@pytest.fixture(scope="session")
def cli_json(cli):
    def run(*args, ok=(0,)):
        return json.loads(cli(*args, ok=ok).stdout)

    return run


@pytest.fixture(scope="session")
def case1_log(cli, tmp_path_factory):
    """The flight log of `rotor-ftc simulate paper-case1` (the paper's case 1: rotor 1 at
    alpha 0.3 from 10 s, with FTC), written by the CLI into a temporary folder."""
    out = tmp_path_factory.mktemp("case1")
    cli("simulate", "paper-case1", "--out", out / "run")
    return out / "run" / "flight_log.csv"
