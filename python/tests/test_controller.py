"""Online use: a scenario's controller stepped from Python."""

import math
import time

import numpy as np
import pytest

import strata
from conftest import SCENARIOS


def columns(result, prefix, names):
    return np.column_stack([result.trajectory[f"{prefix}.{n}"] for n in names])


@pytest.mark.parametrize(
    "scenario",
    [
        "two_tank/fig06.toml",
        "robot/epsac_setpoint.toml",
        "robot/nmpc_setpoint.toml",
        "cstr/nmpc_setpoint_n20.toml",
    ],
)
def test_stepping_the_controller_gives_the_inputs_of_the_run(scenario):
    path = SCENARIOS / scenario
    result = strata.run(path)
    ctrl = strata.Controller.from_scenario(path)
    states = [k[2:] for k in result.trajectory if k.startswith("x.")]
    y = columns(result, "y", ctrl.outputs)
    x = columns(result, "x", states)
    ref = columns(result, "ref", ctrl.outputs)
    u = columns(result, "u", ctrl.inputs)
    for k in range(len(y)):
        step = ctrl.step(y[k], reference=ref[k], state=x[k])
        assert step.status == result.trajectory["status"][k]
        # The same controller on the same observations: the same bits.
        assert step.u.tobytes() == u[k].tobytes(), (k, step.u, u[k])
    assert ctrl.steps == len(y)


def test_a_real_time_iteration_prepared_between_steps_gives_the_inputs_of_the_run(tmp_path):
    text = (SCENARIOS / "cstr" / "nmpc_setpoint_n20.toml").read_text().replace(
        "[controller.nmpc]\n", "[controller.nmpc]\nnlp_solver = \"rti\"\n", 1)
    path = tmp_path / "rti.toml"
    path.write_text(text)
    result = strata.run(path)
    assert result.controller == "nmpc_rti"
    ctrl = strata.Controller.from_scenario(path)
    assert ctrl.prepare() is False  # nothing applied yet
    y = columns(result, "y", ctrl.outputs)
    u = columns(result, "u", ctrl.inputs)
    for k in range(len(y)):
        step = ctrl.step(y[k])
        assert step.u.tobytes() == u[k].tobytes(), k
        # The simulator prepares after every step; so does this loop.
        assert ctrl.prepare() is True
    sqp = strata.Controller.from_scenario(SCENARIOS / "cstr" / "nmpc_setpoint_n20.toml")
    sqp.step(y[0])
    assert sqp.prepare() is False


def test_reset_starts_over_and_can_move_the_initial_state():
    path = SCENARIOS / "two_tank" / "fig06.toml"
    ctrl = strata.Controller.from_scenario(path)
    first = [ctrl.step([80.0, 0.0]).u.copy() for _ in range(3)]
    ctrl.reset()
    again = [ctrl.step([80.0, 0.0]).u.copy() for _ in range(3)]
    assert all(a.tobytes() == b.tobytes() for a, b in zip(first, again))
    ctrl.reset(state={"y1": 50.0, "y2": 30.0})
    assert ctrl.steps == 0
    with pytest.raises(strata.ScenarioError, match="initial.state"):
        ctrl.reset(state={"nope": 1.0})


def test_references_by_name_and_measured_disturbances_are_kept():
    ctrl = strata.Controller.from_scenario(SCENARIOS / "cstr" / "epsac_fig2.toml")
    ctrl.step([2.14, 1.09, 114.2, 112.9], reference={"c_B": 0.9}, measured={"theta0": 104.9})
    assert ctrl.reference[ctrl.outputs.index("c_B")] == 0.9
    step = ctrl.step([2.14, 1.09, 114.2, 112.9])
    assert step.u.shape == (2,) and np.all(np.isfinite(step.u))
    assert isinstance(step.diagnostics, dict) and step.iterations >= 1


def test_bad_arguments_are_exceptions_and_bad_numbers_statuses():
    ctrl = strata.Controller.from_scenario(SCENARIOS / "robot" / "epsac_setpoint.toml")
    n = len(ctrl.outputs)
    with pytest.raises(ValueError, match="`y` has 1 values; accepted: 2"):
        ctrl.step([0.0])
    with pytest.raises(ValueError, match="sequence of 2 numbers"):
        ctrl.step("ab")
    with pytest.raises(ValueError, match="`reference` names `nope`"):
        ctrl.step([0.0] * n, reference={"nope": 1.0})
    with pytest.raises(ValueError, match="`state` has 1 values"):
        ctrl.step([0.0] * n, state=[1.0])
    # Integers and float32 are converted.
    ctrl.step(np.zeros(n, dtype=np.int64))
    ctrl.step(np.zeros(n, dtype=np.float32))
    # A NaN measurement: a status and a finite input, never an exception.
    step = ctrl.step([math.nan] * n)
    assert step.status != "solved" and np.all(np.isfinite(step.u))


def test_scenario_errors_name_the_file_the_field_and_the_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nduration = [\n')
    with pytest.raises(strata.ScenarioError) as syntax:
        strata.run(bad)
    assert syntax.value.file == str(bad) and syntax.value.field is None
    assert syntax.value.line == 2
    text = (SCENARIOS / "two_tank" / "fig06.toml").read_text()
    with pytest.raises(strata.ScenarioError) as invalid:
        strata.Controller.from_scenario(text.replace('kind = "two_tank"', 'kind = "my_plant"'))
    assert invalid.value.field == "plant.kind" and "two_tank" in str(invalid.value)
    assert invalid.value.file == "<text>"
    line = next(
        i for i, l in enumerate(text.splitlines(), 1) if l.startswith('kind = "two_tank"')
    )
    assert invalid.value.line == line and f"<text>:{line}:" in str(invalid.value)
    with pytest.raises(strata.ScenarioError, match="no such scenario file"):
        strata.run("missing.toml")
    with pytest.raises(TypeError):
        strata.run(3)
    with pytest.raises(ValueError, match="no None"):
        strata.run({"name": None})


def test_a_run_that_stops_raises_with_the_samples_recorded():
    scenario = {
        "name": "overflow",
        "duration": 10.0,
        "plant": {
            "kind": "difference_equations",
            "sample_time": 1.0,
            "states": [{"name": "x", "unit": "-", "description": "grows"}],
            "inputs": [{"name": "u", "unit": "-", "description": "unused"}],
            "next": {"x": "x*1e200 + u"},
        },
        "initial": {"state": {"x": 1.0}, "input": {"u": 0.0}},
        "controller": {"kind": "hold"},
    }
    with pytest.raises(strata.SimulationStopped) as stopped:
        strata.run(scenario)
    partial = stopped.value.result
    assert isinstance(partial, strata.Result) and partial.error
    assert 0 < partial.summary["steps"] < 10
    assert partial.summary["completed"] is False


def test_per_call_overhead_is_reported():
    """The cost a Python call adds to a controller step (reported, not asserted)."""
    ctrl = strata.Controller.from_scenario(SCENARIOS / "two_tank" / "open_loop.toml")
    y = np.array([80.0, 0.0])
    for _ in range(1000):
        ctrl.step(y)
    samples = []
    for _ in range(20):
        started = time.perf_counter()
        for _ in range(1000):
            ctrl.step(y)
        samples.append((time.perf_counter() - started) / 1000 * 1e6)
    samples.sort()
    print(f"\nper-call time of Controller.step on a schedule controller: median "
          f"{samples[len(samples) // 2]:.2f} µs (min {samples[0]:.2f})")


def test_an_input_applied_in_place_of_the_answer_is_the_next_previous_input():
    path = SCENARIOS / "two_tank" / "fig06.toml"
    text = path.read_text()
    exact = (
        text.split("[controller]")[0]
        + '[controller]\nkind = "epsac"\n\n[estimator]\nkind = "one_step_compensation"\n'
    )
    manual = strata.Controller.from_scenario(exact)
    answered = strata.Controller.from_scenario(exact)
    first = manual.step([80.0, 0.0]).u
    answered.step([80.0, 0.0])
    # The operator opens the valve to 37 % instead: the next answer is a move of at most the
    # rate bound (5 %) from 37, not from the controller's own answer.
    manual.set_applied_input([37.0])
    nxt = manual.step([80.0, 0.0]).u
    assert abs(nxt[0] - 37.0) <= 5.0 + 1e-9, nxt
    assert nxt[0] != answered.step([80.0, 0.0]).u[0]
    with pytest.raises(ValueError):
        manual.set_applied_input([1.0, 2.0])
    assert first[0] >= 20.0
