"""isolate() is `rotor-ftc isolate --json` on random cases; isolate_batch() is isolate() row by row."""

import numpy as np
import pytest

import rotor_ftc as rf

SCALARS = ["airframe", "outcome", "rotor", "alpha", "candidates", "confidence", "separation", "best", "runner_up",
           "deficit_norm"]
ARRAYS = ["commanded", "residuals", "alphas", "effect", "factors"]


def random_cases(airframe, count, seed):
    """(effect, wrench) pairs: hover-like commands, one rotor at a random factor (or none),
    and a small random wrench error."""
    rng = np.random.default_rng(seed)
    A = airframe.allocation_matrix()
    n = airframe.rotor_count
    cases = []
    for k in range(count):
        w = rng.uniform(5e4, 3e5, n)
        actual = w.copy()
        if k % 5:
            actual[rng.integers(n)] *= rng.uniform(0.0, 1.0)
        wrench = A @ actual
        wrench = wrench * (1 + 1e-3 * rng.standard_normal(4))
        cases.append((w, wrench))
    return cases


@pytest.mark.parametrize("preset", ["paper-hexarotor", "x8-octorotor"])
def test_isolate_equals_cli_on_random_cases(preset, cli_json):
    airframe = rf.Airframe.preset(preset)
    outcomes = set()
    for w, wrench in random_cases(airframe, 12, seed=7):
        expected = cli_json("isolate", preset, "--commanded", ",".join(repr(float(x)) for x in w),
                            "--wrench", ",".join(repr(float(x)) for x in wrench), "--json")
        got = rf.isolate(airframe, w, wrench)
        for key in SCALARS:
            assert got[key] == expected[key], key
        for key in ARRAYS:
            np.testing.assert_array_equal(got[key], np.array(expected[key]), err_msg=key)
        outcomes.add(got["outcome"])
    assert "isolated" in outcomes


def test_batch_equals_single_calls():
    airframe = rf.Airframe.preset("paper-hexarotor")
    cases = random_cases(airframe, 200, seed=3)
    effects = np.array([c[0] for c in cases])
    wrenches = np.array([c[1] for c in cases])
    batch = rf.isolate_batch(airframe, effects, wrenches)
    for k, (w, wrench) in enumerate(cases):
        one = rf.isolate(airframe, w, wrench)
        assert rf.OUTCOMES[batch["outcome"][k]] == one["outcome"]
        assert batch["rotor"][k] == (one["rotor"] or 0)
        assert batch["best"][k] == one["best"]
        assert batch["confidence"][k] == one["confidence"]
        if one["alpha"] is None:
            assert np.isnan(batch["alpha"][k])
        else:
            assert batch["alpha"][k] == one["alpha"]


def test_an_exact_loss_is_isolated_with_its_factor():
    hexa = rf.Airframe.preset("paper-hexarotor")
    w = np.full(6, 1.5e5)
    actual = w.copy()
    actual[1] *= 0.4
    r = rf.isolate(hexa, w, hexa.allocation_matrix() @ actual)
    assert r["outcome"] == "isolated" and r["rotor"] == 2
    assert abs(r["alpha"] - 0.4) < 1e-9
    healthy = rf.isolate(hexa, w, hexa.allocation_matrix() @ w)
    assert healthy["rotor"] != 2 or healthy["outcome"] != "isolated" or abs(healthy["alpha"] - 1) < 1e-9
