"""A strata scenario file read as the optimal-control problem every peer solves.

Only what the benchmark problems use is accepted: a built-in continuous plant (``robot`` or
``cstr``) without model mismatch, RK4, constant references, a tracking objective with a control
horizon (no move blocking), input bounds, hard or soft output bounds, no rate bounds, no noise,
no events and the default estimator. Anything else is refused, so that a peer never silently
solves another problem than strata.

The problem (SPEC B.1, ``crates/strata/src/problem/objective.rs``), per sample t, from the
current state x(t) and the previously applied input u(t-1):

    min  sum_{k=N1..N2} sum_i gamma_i (w_i - y_i(t+k|t))^2
       + sum_{k=0..N2-1} sum_l lambda_l (u_l(t+k|t) - u_l(t+k-1|t))^2      (u(t-1|t) = u(t-1))
       + sum_{soft outputs i} (rho_i s_i^2 + rho1_i s_i)
    s.t. u(t+k|t) = u(t+Nu-1|t) for k >= Nu                                  (input held)
         u_min <= u(t+k|t) <= u_max
         y_min,i - s_i <= y_i(t+k|t) <= y_max,i + s_i, s_i >= 0, k = N1..N2   (soft output i)
         y_min,i <= y_i(t+k|t) <= y_max,i, k = N1..N2                         (hard output i)

with w the reference held over the horizon and only outputs that have a reference in the first
sum. One slack per soft output is what strata's NMPC penalises: ``merit.rs`` charges
``rho*s^2 + rho1*s`` on the largest violation over the horizon.
"""

import math
import tomllib
from dataclasses import dataclass, field

from models import plant_model

DEFAULT_SOFT_QUADRATIC = 1e6   # crates/strata/src/problem/output_limit.rs
DEFAULT_SOFT_LINEAR = 1e3


@dataclass
class OutputBound:
    """Bounds of one output and how they are treated (soft: one slack over the horizon)."""
    index: int
    low: float
    high: float
    soft: bool
    quadratic: float = DEFAULT_SOFT_QUADRATIC
    linear: float = DEFAULT_SOFT_LINEAR


@dataclass
class Problem:
    """Everything a peer needs to solve the closed loop of one scenario."""
    name: str
    plant: str
    params: dict
    sample_time: float
    substeps: int
    steps: int
    x0: list
    u_prev: list
    reference: list          # per output; None where the output has no reference
    gamma: list              # per output
    lam: list                # per input
    n1: int
    n2: int
    nu: int
    u_low: list
    u_high: list
    output_bounds: list = field(default_factory=list)

    @property
    def model(self):
        return plant_model(self.plant)

    @property
    def input_scales(self):
        """Width of each input's bounds where finite, else 1 (strata's ``input_scales``)."""
        out = []
        for lo, hi in zip(self.u_low, self.u_high):
            w = hi - lo
            out.append(w if math.isfinite(w) and w > 0.0 else 1.0)
        return out


def _refuse(path, what):
    raise ValueError(f"{path}: {what} is not supported by the peer benchmark")


def _by_name(names, table, section, path, required=True):
    table = table or {}
    unknown = set(table) - set(names)
    if unknown:
        raise ValueError(f"{path}: [{section}] names unknown signals {sorted(unknown)}")
    if required:
        missing = [n for n in names if n not in table]
        if missing:
            raise ValueError(f"{path}: [{section}] misses {missing}")
    return table


def load(path):
    """Reads scenario ``path`` into a :class:`Problem`."""
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    return from_document(doc, str(path))


def from_document(doc, path="<scenario>"):
    """Builds the :class:`Problem` of a parsed scenario document."""
    for key in ("events", "noise", "estimator", "model", "sweep"):
        if key in doc:
            _refuse(path, f"[{key}]")
    plant = doc["plant"]
    model = plant_model(plant["kind"])
    if plant.get("integrator", "rk4") != "rk4":
        _refuse(path, f"integrator = {plant['integrator']!r}")
    if any(isinstance(v, str) for v in plant.get("parameters", {}).values()):
        _refuse(path, "a \"+\"/\"-\"/\"nominal\" parameter value")
    params = model.parameters(plant.get("parameters", {}))
    sample_time = float(plant["sample_time"])
    substeps = int(plant.get("substeps", 4))
    steps = int(round(float(doc["duration"]) / sample_time))

    init = doc["initial"]
    x0_t = _by_name(model.states, init["state"], "initial.state", path)
    u_t = _by_name(model.inputs, init["input"], "initial.input", path)
    ref_t = _by_name(model.outputs, init.get("reference"), "initial.reference", path, False)
    x0 = [float(x0_t[n]) for n in model.states]
    u_prev = [float(u_t[n]) for n in model.inputs]
    reference = [float(ref_t[n]) if n in ref_t else None for n in model.outputs]

    bounds = doc.get("bounds", {})
    for name, pair in bounds.get("input_rate", {}).items():
        if math.isfinite(pair[0]) or math.isfinite(pair[1]):
            _refuse(path, f"bounds.input_rate.{name}")
    ib = _by_name(model.inputs, bounds.get("input"), "bounds.input", path, False)
    u_low = [float(ib[n][0]) if n in ib else -math.inf for n in model.inputs]
    u_high = [float(ib[n][1]) if n in ib else math.inf for n in model.inputs]
    output_bounds = []
    ob = _by_name(model.outputs, bounds.get("output"), "bounds.output", path, False)
    for name, value in ob.items():
        i = model.outputs.index(name)
        if isinstance(value, dict):
            low, high = value["range"]
            soft = bool(value.get("soft", True))
            b = OutputBound(i, float(low), float(high), soft,
                            float(value.get("weight", DEFAULT_SOFT_QUADRATIC)),
                            float(value.get("linear_weight", DEFAULT_SOFT_LINEAR)))
        else:
            b = OutputBound(i, float(value[0]), float(value[1]), True)
        if math.isfinite(b.low) or math.isfinite(b.high):
            output_bounds.append(b)

    prob = doc["problem"]
    if prob.get("parametrization", "control_horizon") != "control_horizon" \
            or "stair_constant" in prob:
        _refuse(path, "a stair-like plan")
    if int(prob.get("block", 1)) != 1:
        _refuse(path, "move blocking")
    if "levels" in prob:
        _refuse(path, "prioritised goals")
    tracking = prob["tracking"]
    for key in ("input_weights", "terminal_weights"):
        if any(v != 0.0 for v in tracking.get(key, {}).values()):
            _refuse(path, f"problem.tracking.{key}")
    gw = _by_name(model.outputs, tracking.get("output_weights"), "output_weights", path, False)
    mw = _by_name(model.inputs, tracking.get("move_weights"), "move_weights", path, False)
    gamma = [float(gw.get(n, 1.0)) for n in model.outputs]
    lam = [float(mw.get(n, 0.0)) for n in model.inputs]
    return Problem(
        name=doc["name"], plant=plant["kind"], params=params, sample_time=sample_time,
        substeps=substeps, steps=steps, x0=x0, u_prev=u_prev, reference=reference,
        gamma=gamma, lam=lam, n1=int(prob.get("first_sample", 1)),
        n2=int(prob.get("prediction_horizon", 10)), nu=int(prob.get("control_horizon", 1)),
        u_low=u_low, u_high=u_high, output_bounds=output_bounds,
    )
