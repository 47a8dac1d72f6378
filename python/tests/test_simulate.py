"""simulate() is `rotor-ftc simulate` (timeseries.csv, summary.json); campaign() is its runs.csv."""

import csv
import json

import numpy as np

import rotor_ftc as rf

SHORT = {"duration": 12.0}
WALL = {"wall_time_s", "wall_s"}


def test_simulate_equals_the_cli_files(cli, tmp_path):
    cli("simulate", "paper-case1", "--set", "duration=12", "--out", tmp_path / "run")
    series, summary = rf.simulate("paper-case1", set=SHORT)
    expected = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert {k: v for k, v in summary.items() if k not in WALL} == {k: v for k, v in expected.items() if k not in WALL}
    with open(tmp_path / "run" / "timeseries.csv") as f:
        rows = list(csv.reader(f))
    assert list(series) == rows[0]
    for i, name in enumerate(rows[0]):
        column = np.array([float(r[i]) if r[i] != "" else np.nan for r in rows[1:]])
        np.testing.assert_array_equal(series[name], column, err_msg=name)
    # Case 1's fault (rotor 1 at 0.3 from 10 s) is declared on rotor 1 within the run.
    assert summary["isolated_rotor"] == 1 and 10.0 < summary["detection_time_s"] < 11.0


def test_simulate_without_ftc_declares_nothing():
    series, summary = rf.simulate("paper-case1", set=["duration=11"], ftc=False)
    assert summary["ftc"] is False and summary["isolated_rotor"] is None
    assert np.all(np.isnan(series["alpha_hat_1"]))


def test_campaign_equals_the_cli_runs_csv(cli, tmp_path):
    args = dict(rotors=[1, 2], alpha=[0.3], onset=[8.0], seeds="1:1", set={"duration": "10"}, jobs=2)
    cli("campaign", "paper-case1", "--set", "duration=10", "--rotors", "1,2", "--alpha", "0.3", "--onset", "8",
        "--seeds", "1:1", "--jobs", "2", "--out", tmp_path / "c")
    got = rf.campaign("paper-case1", **args)
    rows = got.to_dict("records") if hasattr(got, "to_dict") else got
    with open(tmp_path / "c" / "runs.csv") as f:
        expected = list(csv.DictReader(f))
    key = lambda r: (int(r["rotor"]), int(r["seed"]))
    expected.sort(key=key)
    assert [key(r) for r in rows] == [(0, 1), (1, 1), (2, 1)] == [key(r) for r in expected]
    for got_row, cli_row in zip(rows, expected):
        assert list(got_row) == list(cli_row)
        for name, text in cli_row.items():
            if name in WALL:
                continue
            value = got_row[name]
            if text == "":
                assert value is None or (isinstance(value, float) and np.isnan(value)), name
            elif isinstance(value, bool):
                assert str(value).lower() == text, name
            elif isinstance(value, (int, float)):
                assert value == float(text), name
            else:
                assert value == text, name
    assert rows[1]["isolated_rotor"] == 1 and rows[2]["isolated_rotor"] == 2
