"""Scenario runs from Python against the command line's outputs."""

import json
import subprocess
import threading
import time
import tomllib

import numpy as np
import pytest

import strata
from conftest import SCENARIOS

TIMING_FIELDS = ("compute_time_us", "feedback_time_us", "preparation_time_us")


def cli_run(cli, scenario, out):
    subprocess.run([str(cli), "run", str(scenario), "--out", str(out)], check=True,
                   capture_output=True)
    return out


def without_compute_times(csv_text):
    lines = [line.split(",") for line in csv_text.splitlines()]
    times = {i for i, name in enumerate(lines[0])
             if name in ("compute_us", "feedback_us", "preparation_us")}
    return [[c for i, c in enumerate(cells) if i not in times] for cells in lines]


@pytest.mark.parametrize(
    "scenario",
    ["two_tank/fig06.toml", "robot/epsac_setpoint.toml", "cstr/epsac_fig2.toml"],
)
def test_a_run_writes_what_the_command_line_writes(cli, tmp_path, scenario):
    path = SCENARIOS / scenario
    out = cli_run(cli, path, tmp_path / "cli")
    result = strata.run(path)
    # Every number but the measured computation times, to the bit.
    assert without_compute_times(result.csv()) == without_compute_times(
        (out / "trajectory.csv").read_text())
    summary = json.loads((out / "summary.json").read_text())
    for field in TIMING_FIELDS:
        summary.pop(field)
        result.summary.pop(field)
    assert result.summary == summary
    assert result.figure_svg().startswith("<svg")


def test_the_trajectory_holds_the_csv_columns_as_arrays():
    result = strata.run(SCENARIOS / "two_tank" / "fig06.toml")
    header = result.csv().splitlines()[0].split(",")
    assert list(result.trajectory) == header
    y1 = result.trajectory["y.y1"]
    assert isinstance(y1, np.ndarray) and y1.dtype == np.float64
    assert len(y1) == result.summary["steps"] == len(result.trajectory["status"])
    last = result.csv().splitlines()[-1].split(",")
    assert float(last[header.index("y.y1")]) == y1[-1]
    assert result.trajectory["status"][-1] == last[header.index("status")]


def test_a_scenario_as_text_or_dict_runs_like_the_file():
    path = SCENARIOS / "two_tank" / "open_loop.toml"
    from_file = strata.run(path)
    from_text = strata.run(path.read_text())
    scenario = {
        "name": "two_tank_open_loop",
        "description": "Two-tank plant driven by an open-loop valve schedule",
        "duration": 600.0,
        "plant": {"kind": "two_tank", "parameters": {"a": 0.1911}},
        "initial": {"state": {"y1": 80.0, "y2": 0.0}, "input": {"u": 20.0}},
        "bounds": {
            "input": {"u": [20.0, 80.0]},
            "input_rate": {"u": [-5.0, 5.0]},
            "output": {"y1": [0.0, 100.0], "y2": [0.0, 100.0]},
        },
        "controller": {
            "kind": "schedule",
            "points": [
                {"t": 0.0, "input": {"u": 20.0}},
                {"t": 200.0, "input": {"u": 60.0}},
                {"t": 400.0, "input": {"u": 66.54}},
            ],
        },
    }
    from_dict = strata.run(scenario)
    for other in (from_text, from_dict):
        assert without_compute_times(other.csv()) == without_compute_times(from_file.csv())


def test_progress_is_reported_and_the_result_written(tmp_path):
    calls = []
    result = strata.run(SCENARIOS / "two_tank" / "fig06.toml",
                        progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1][0] == calls[-1][1] == result.summary["steps"]
    result.write(tmp_path / "out")
    for name in ("trajectory.csv", "summary.json", "plot.svg"):
        assert (tmp_path / "out" / name).stat().st_size > 0


def test_the_interpreter_is_released_during_a_run():
    ticks = 0
    done = threading.Event()

    # The CSTR's N2 = 200 NMPC over 300 samples (its file has 30): long enough that the loop
    # below would stall for a visible time if the run held the interpreter.
    with open(SCENARIOS / "cstr" / "nmpc_setpoint_n200.toml", "rb") as f:
        scenario = tomllib.load(f)
    scenario["duration"] = 6000.0

    def work():
        strata.run(scenario)
        done.set()

    worker = threading.Thread(target=work)
    started = time.perf_counter()
    worker.start()
    while not done.is_set():
        ticks += 1
    worker.join()
    elapsed = time.perf_counter() - started
    # With the interpreter held for the whole run the loop above could not advance while
    # the run computes; released, it counts throughout.
    assert elapsed > 0.1
    assert ticks > 10_000, (ticks, elapsed)


def test_plants_lists_the_built_in_plants():
    plants = strata.plants()
    kinds = [p["kind"] for p in plants]
    assert "two_tank" in kinds and "cstr" in kinds and "robot" in kinds
    cstr = plants[kinds.index("cstr")]
    assert [s["name"] for s in cstr["states"]][:2] == ["c_A", "c_B"]
    assert any(p["name"] == "k10" and p["uncertainty"] for p in cstr["parameters"])


def test_reproduce_returns_the_checks():
    checks = strata.reproduce(only="two-tank-model")
    assert checks, "the experiment has checks"
    for c in checks:
        assert {"name", "expected", "measured", "tolerance", "pass"} <= set(c)
        assert c["pass"] is True
    with pytest.raises(ValueError, match="no experiment id contains"):
        strata.reproduce(only="no-such-experiment")


def test_the_account_of_the_priority_levels_is_in_the_result():
    text = (SCENARIOS / "two_tank" / "fig09.toml").read_text(encoding="utf-8")
    head = text.split("[controller]")[0]
    exact = head + '[controller]\nkind = "nmpc"\n\n[estimator]\nkind = "one_step_compensation"\n'
    result = strata.run(exact)
    levels = result.levels
    assert [a["level"] for a in levels] == [1, 2, 3]
    assert levels[0]["met_fraction"] == 1.0 and levels[0]["gave_way"] == 0
    assert 0.5 < levels[1]["met_fraction"] < 1.0
    assert levels[2]["met"] == 0 and levels[2]["gave_way"] > 0
    met3 = result.trajectory["diag.level.3.met"]
    assert int((met3 == 1.0).sum()) == levels[2]["met"]
    # The GA's account, from its combined fitness: the same levels met at the same samples
    # here, the levels below the first unmet one not looked at.
    ga = strata.run(SCENARIOS / "two_tank" / "fig09.toml").levels
    assert [a["level"] for a in ga] == [1, 2, 3]
    assert ga[0]["met"] == levels[0]["met"] == 150
    assert ga[2]["met"] == 0 and ga[2]["samples"] <= ga[1]["samples"]
