"""check() is `rotor-ftc check --json`, key for key and value for value."""

import pathlib

import numpy as np
import pytest

import rotor_ftc as rf

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("preset", rf.PRESETS)
def test_check_equals_cli_json_on_every_preset(preset, cli_json):
    expected = cli_json("check", preset, "--json", ok=(0, 1))
    assert rf.check(rf.Airframe.preset(preset)) == expected


def test_check_with_alpha_equals_cli_json(cli_json):
    expected = cli_json("check", "paper-hexarotor", "--alpha", "0.5", "--json")
    got = rf.check(rf.Airframe.preset("paper-hexarotor"), alpha=0.5)
    assert got == expected
    assert len(got["acai_with_alpha"]) == 6


def test_check_of_a_file_names_its_path(cli_json, monkeypatch):
    files = sorted((REPO / "airframes").glob("*.toml"))
    assert files, "airframes/*.toml"
    monkeypatch.chdir(REPO)
    for f in files:
        rel = str(f.relative_to(REPO))
        got = rf.check(rf.Airframe.from_file(rel))
        assert got == cli_json("check", rel, "--json", ok=(0, 1))
        assert got["source"] == rel


def test_the_paper_hexarotor_verdicts():
    r = rf.check(rf.Airframe.preset("paper-hexarotor"))
    assert r["isolable"] and r["surjective"] and r["rank"] == 4
    # Opposite rotors {1,4}, {2,5}, {3,6} are the physically ambiguous double faults.
    assert sorted(map(sorted, r["double_fault_ambiguous_pairs"])) == [[1, 4], [2, 5], [3, 6]]
    printed = rf.check(rf.Airframe.preset("paper-octorotor"))
    assert not printed["pairwise_independent"] and [6, 8] in printed["parallel_pairs"]


def test_allocation_matrix_is_eq_3_from_the_rotors():
    hexa = rf.Airframe.preset("paper-hexarotor")
    d = hexa.to_dict()
    A = hexa.allocation_matrix()
    assert A.shape == (4, 6)
    for i, r in enumerate(d["rotor"]):
        p = np.array(r["position"], float)
        a = np.array(r.get("axis", [0.0, 0.0, -1.0]), float)
        kt = r.get("thrust_coefficient", d.get("thrust_coefficient"))
        kd = r.get("torque_coefficient", d.get("torque_coefficient"))
        s = 1.0 if r["spin"] == "ccw" else -1.0
        col = np.concatenate([kt * np.cross(p, a) - s * kd * a, [-kt * a[2]]])
        np.testing.assert_allclose(A[:, i], col, rtol=1e-12, atol=1e-18)


def test_null_space_is_orthonormal_and_annihilated():
    for name in rf.PRESETS:
        af = rf.Airframe.preset(name)
        A, N = af.allocation_matrix(), af.null_space()
        rank = rf.check(af)["rank"]
        assert N.shape == (af.rotor_count, af.rotor_count - rank)
        np.testing.assert_allclose(N.T @ N, np.eye(N.shape[1]), atol=1e-12)
        # Row-equilibrated: A N = 0 row by row relative to each row's size.
        scale = np.linalg.norm(A, axis=1, keepdims=True)
        np.testing.assert_allclose((A / scale) @ N, 0.0, atol=1e-12)


def test_paper_hexarotor_null_space_is_the_opposite_pairs():
    N = rf.Airframe.preset("paper-hexarotor").null_space()
    for v in ([1, -1, 0, 1, -1, 0], [1, 0, -1, 1, 0, -1]):
        v = np.array(v, float)
        np.testing.assert_allclose(N @ (N.T @ v), v, atol=1e-12)


def test_dict_round_trip_keeps_the_matrix():
    for name in rf.PRESETS:
        af = rf.Airframe.preset(name)
        back = rf.Airframe.from_dict(af.to_dict())
        # The positions round-trip exactly; a column may differ in its last bit.
        A = af.allocation_matrix()
        np.testing.assert_allclose(back.allocation_matrix(), A, rtol=0, atol=1e-15 * np.abs(A).max())
        np.testing.assert_array_equal(back.to_dict()["rotor"][0]["position"], af.to_dict()["rotor"][0]["position"])
        assert back.name == af.name and back.mass == af.mass


def test_to_dict_carries_the_aero_coefficients_and_from_dict_reads_them():
    d = rf.Airframe.preset("paper-hexarotor").to_dict()
    keys = {"body_drag", "rotor_drag", "rotor_drag_axial", "translational_lift", "flapping", "hub_height"}
    assert set(d["aero"]) == keys
    # RotorPy's Hummingbird scaled to the paper hexarotor (docs/src/world.md).
    np.testing.assert_allclose(d["aero"]["body_drag"], [0.035, 0.035, 0.07], rtol=1e-12)
    d["aero"]["rotor_drag"] = 2e-3
    assert rf.Airframe.from_dict(d).to_dict()["aero"]["rotor_drag"] == 2e-3
    d["aero"]["rotor_drag"] = -1.0
    with pytest.raises(rf.AirframeError, match="aero.rotor_drag"):
        rf.Airframe.from_dict(d)
