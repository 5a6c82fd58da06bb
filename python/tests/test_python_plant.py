"""A simulated plant written as a Python callable."""

import math
import time

import numpy as np
import pytest

import strata
from conftest import SCENARIOS
from test_run import without_compute_times

FIG06 = SCENARIOS / "two_tank" / "fig06.toml"


def two_tank(x, u):
    """The built-in two-tank plant (eqs 5-1..5-3) in the same operation order."""
    y1, y2 = x
    d = y1 - y2
    flux = (math.sqrt(d) if d >= 0 else -math.sqrt(-d)) * 0.2232
    outflow = math.sqrt(y2) * 0.1911 if y2 > 0 else 0.0
    return np.array([y1 + u[0] * 0.01573 - flux, y2 - outflow + flux])


def test_a_python_plant_equal_to_the_built_in_one_gives_the_same_run():
    timings = {}
    for label, plant in (("built-in", None), ("python", two_tank)):
        best = math.inf
        for _ in range(5):
            started = time.perf_counter()
            result = strata.run(FIG06, plant=plant)
            best = min(best, time.perf_counter() - started)
        timings[label] = (best, result)
    (rust, built_in), (python, in_python) = timings["built-in"], timings["python"]
    assert without_compute_times(in_python.csv()) == without_compute_times(built_in.csv())
    steps = built_in.summary["steps"]
    print(f"\nFig. 6, {steps} samples, best of 5: built-in plant {rust / steps * 1e6:.1f} µs "
          f"per sample, Python plant {python / steps * 1e6:.1f} µs per sample (controller "
          f"included): the callable adds {(python - rust) / steps * 1e6:.1f} µs per sample")


def test_a_plant_that_raises_or_returns_the_wrong_size_stops_the_run():
    calls = []

    def failing(x, u):
        calls.append(1)
        if len(calls) == 3:
            raise RuntimeError("sensor model failed")
        return two_tank(x, u)

    with pytest.raises(strata.SimulationStopped) as stopped:
        strata.run(FIG06, plant=failing)
    assert isinstance(stopped.value.__cause__, RuntimeError)
    assert stopped.value.result.summary["steps"] == 3
    with pytest.raises(strata.SimulationStopped) as wrong:
        strata.run(FIG06, plant=lambda x, u: [1.0])
    assert "accepted: 2 (the next state y1, y2)" in str(wrong.value.__cause__)
    with pytest.raises(strata.SimulationStopped) as garbage:
        strata.run(FIG06, plant=lambda x, u: "nope")
    assert isinstance(garbage.value.__cause__, ValueError)


def test_parameter_events_are_refused_with_a_python_plant():
    with pytest.raises(strata.SimulationStopped, match="Python callable"):
        strata.run(SCENARIOS / "cstr" / "epsac_fig2.toml", plant=lambda x, u: np.asarray(x))
