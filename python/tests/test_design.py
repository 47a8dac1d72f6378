"""design() is `rotor-ftc design --json`'s ranked designs, with each design's airframe as
the TOML text `check` reads."""

import pytest

import rotor_ftc as rf

from test_errors import raises


@pytest.fixture(scope="module")
def hexa_designs():
    return rf.design("paper-hexarotor", tilt_max=30)


def test_the_best_hexarotor_design_holds_hover_with_yaw_after_every_loss(hexa_designs, tmp_path):
    best = hexa_designs[0]
    o = best["objectives"]
    assert best["rank"] == 1 and [d["rank"] for d in hexa_designs] == list(range(1, len(hexa_designs) + 1))
    assert o["yaw_margin"] == "clear"
    assert len(o["acai_after_loss"]) == 6 and min(o["acai_after_loss"]) > 0.0
    assert o["worst_acai_after_loss"] == min(o["acai_after_loss"])
    assert o["acai_after_loss"][best["worst_rotor"] - 1] == o["worst_acai_after_loss"]
    # Ranked best first by the worst post-loss ACAI with yaw.
    worst = [d["objectives"]["worst_acai_after_loss"] for d in hexa_designs]
    assert worst == sorted(worst, reverse=True)
    # The design's airframe file, read back and reviewed: the same post-loss ACAI per rotor.
    path = tmp_path / "design-1.toml"
    path.write_text(best["toml"])
    review = rf.check(rf.Airframe.from_file(path))
    assert min(review["acai_after_loss"]) == pytest.approx(o["worst_acai_after_loss"], rel=1e-9)
    assert review["acai_after_loss"] == pytest.approx(o["acai_after_loss"], rel=1e-9)
    assert review["acai"] == pytest.approx(o["acai_healthy"], rel=1e-9)
    # The paper's hexarotor itself gives up yaw after any loss (check says so).
    assert all(rf.check(rf.Airframe.preset("paper-hexarotor"))["needs_yaw_given_up"])
    assert not any(review["needs_yaw_given_up"])


def test_design_equals_the_cli_json(hexa_designs, cli_json, tmp_path):
    expected = cli_json("design", "paper-hexarotor", "--tilt-max", "30", "--json", "--out", tmp_path / "d")
    got = [{k: v for k, v in d.items() if k not in ("rank", "worst_rotor", "toml")} for d in hexa_designs]
    assert got == expected["designs"]
    assert (tmp_path / "d" / "design-1.toml").read_text().endswith(hexa_designs[0]["toml"])


def hexa_worst_at_30():
    return rf.design("paper-hexarotor", tilt_max=30, top=1)[0]["objectives"]["worst_acai_after_loss"]


def test_design_options_reach_the_search():
    kept = rf.design(rf.Airframe.preset("paper-hexarotor"), spins="keep", tilt="none", top=1)
    assert len(kept) == 1
    base = rf.check(rf.Airframe.preset("paper-hexarotor"))
    assert kept[0]["objectives"]["acai_healthy"] == pytest.approx(base["acai"], rel=1e-9)
    assert kept[0]["tilt_arm_deg"] == [0.0] * 6 and kept[0]["objectives"]["yaw_margin"] == "none"
    # A smaller tilt_max bounds every tilt, and the best design leans as far as it may.
    small = rf.design("paper-hexarotor", tilt_max=10, top=3)
    angles = [abs(a) for d in small for a in d["tilt_arm_deg"] + d["tilt_tangent_deg"]]
    assert max(angles) <= 10.0 + 1e-9
    assert small[0]["objectives"]["worst_acai_after_loss"] < hexa_worst_at_30()


def test_design_bad_arguments_are_named():
    raises(rf.SettingsError, r"^tilt_max: is 90, expected an angle in \(0, 60\]", rf.design, "paper-hexarotor",
           tilt_max=90)
    raises(rf.SettingsError, r"^tilt_step: .*\(0, tilt_max\]", rf.design, "paper-hexarotor", tilt_step=45)
    raises(rf.SettingsError, r"^min_efficiency: is 2", rf.design, "paper-hexarotor", min_efficiency=2)
    raises(rf.SettingsError, r"^reversible: is 0,", rf.design, "paper-hexarotor", reversible=0.0)
    raises(rf.SettingsError, r"^top: is 0,", rf.design, "paper-hexarotor", top=0)
    raises(rf.SettingsError, r"^jobs: ", rf.design, "paper-hexarotor", jobs=0)
    raises(rf.InputError, r"^tilt: expected one of none, arm, tangent, both, got \"sideways\"", rf.design,
           "paper-hexarotor", tilt="sideways")
    raises(rf.InputError, r"^spins: expected one of all, keep", rf.design, "paper-hexarotor", spins="some")
    raises(rf.InputError, r"^tilt_pattern: ", rf.design, "paper-hexarotor", tilt_pattern="per_rotor")
    raises(rf.AirframeError, r"^base: .*hexa", rf.design, "hexa")
    no_mass = rf.Airframe.preset("paper-hexarotor").to_dict()
    no_mass.pop("mass")
    raises(rf.AirframeError, "no mass", rf.design, rf.Airframe.from_dict(no_mass))
    with pytest.raises(TypeError):
        rf.design("paper-hexarotor", 30.0)  # keyword-only
