"""Step a strata controller against a plant simulated in Python, as online use would.

    pip install ./python          # once, from the repository root
    python examples/python/online_loop.py

The plant is the chapter's two-tank process (eqs 5-1..5-3) written here in Python with
measurement noise; the controller is the LMGA of the Fig. 6 scenario (goals by priority).
"""

import math
import time
from pathlib import Path

import numpy as np

import strata

ROOT = Path(__file__).resolve().parents[2]
INFLOW_GAIN, FLUX, OUTFLOW = 0.01573, 0.2232, 0.1911


def plant_step(x, u):
    """x(k+1) of the two-tank process for the valve opening u (%)."""
    y1, y2 = x
    d = y1 - y2
    flux = FLUX * math.copysign(math.sqrt(abs(d)), d)
    outflow = OUTFLOW * math.sqrt(y2) if y2 > 0 else 0.0
    return np.array([y1 + INFLOW_GAIN * u - flux, y2 - outflow + flux])


ctrl = strata.Controller.from_scenario(ROOT / "scenarios" / "two_tank" / "fig06.toml")
rng = np.random.default_rng(7)
x = np.array([80.0, 0.0])
times = []
for k in range(150):
    y = x + rng.normal(0.0, 0.05, size=2)        # measured levels
    started = time.perf_counter()
    step = ctrl.step(y)
    times.append((time.perf_counter() - started) * 1e6)
    if step.status != "solved":
        print(f"step {k}: {step.status}")
    x = plant_step(x, step.u[0])
times.sort()
print(f"{ctrl.name}: y1 = {x[0]:.2f} %, y2 = {x[1]:.2f} % after {ctrl.steps} samples")
print(f"time per step (Python call included): median {times[len(times) // 2]:.0f} µs, "
      f"max {times[-1]:.0f} µs; the sample time is {ctrl.sample_time} s")
