"""strata.compare and strata.sweep against the command line."""

import json
import subprocess

import pytest

import strata
from conftest import SCENARIOS

ROBOT = [SCENARIOS / "robot" / "epsac_setpoint.toml", SCENARIOS / "robot" / "nmpc_setpoint.toml"]


def without_times(rows):
    drop = {"step_time_us", "feedback_time_us", "time_ratio_to_first"}
    return [{k: v for k, v in row.items() if k not in drop} for row in rows]


def test_compare_gives_the_rows_of_compare_json(cli, tmp_path):
    subprocess.run([str(cli), "compare", *map(str, ROBOT), "--out", str(tmp_path)],
                   check=True, capture_output=True)
    expected = json.loads((tmp_path / "compare.json").read_text())
    calls = []
    comparison = strata.compare(*ROBOT, progress=lambda run, done: calls.append(run))
    assert without_times(comparison.rows) == without_times(expected["runs"])
    assert comparison.document["output_weights"] == expected["output_weights"]
    assert [r.controller for r in comparison.runs] == ["epsac_lti", "nmpc_sqp"]
    assert sorted(set(calls)) == [0, 1]
    assert comparison.figure_svg().startswith("<svg")


def test_compare_refuses_scenarios_of_different_plants():
    with pytest.raises(ValueError, match="accepted: scenarios of one plant"):
        strata.compare(ROBOT[0], SCENARIOS / "cstr" / "epsac_fig2.toml")


def test_a_sweep_does_not_depend_on_the_threads_and_matches_the_cli(cli, tmp_path):
    path = SCENARIOS / "cstr" / "epsac_ekf_sweep.toml"
    subprocess.run([str(cli), "sweep", str(path), "--out", str(tmp_path)], check=True,
                   capture_output=True)
    expected = json.loads((tmp_path / "sweep.json").read_text())
    done = []
    one = strata.sweep(path, threads=1, progress=lambda d, t: done.append((d, t)))
    two = strata.sweep(path, threads=2)
    drop = {"step_median_us", "step_max_us"}
    strip = lambda rows: [{k: v for k, v in r.items() if k not in drop} for r in rows]
    assert strip(one.rows) == strip(two.rows) == strip(expected["results"])
    assert one.document["passed"] == expected["passed"]
    assert done[-1] == (len(one.rows), len(one.rows))
    assert one.csv().splitlines()[0].startswith("index,")
    assert one.figure_svg().startswith("<svg")


def test_a_file_without_a_sweep_section_is_a_scenario_error():
    with pytest.raises(strata.ScenarioError, match="sweep"):
        strata.sweep(SCENARIOS / "two_tank" / "fig06.toml")
