"""The plants of strata's benchmark problems in CasADi, term by term as in the Rust sources.

- ``robot``: ``crates/strata/src/plants/robot.rs`` (SPEC B.5), time unit: seconds.
- ``cstr``: ``crates/strata/src/plants/cstr.rs`` (SPEC B.6), time unit: hours.

The continuous right-hand sides become the discrete map of one sample with the classical RK4
scheme of ``crates/strata/src/model/integrator.rs``: ``substeps`` steps of length
``h = Ts / seconds_per_time_unit / substeps`` with the input held over the sample
(``crates/strata/src/model/discretized.rs``).
"""

import casadi as ca

KELVIN_OFFSET = 273.15


class PlantModel:
    """A continuous model: signal names, default parameters and the right-hand side."""

    def __init__(self, kind, states, inputs, outputs, defaults, seconds_per_time_unit, rhs, output):
        self.kind = kind
        self.states = states
        self.inputs = inputs
        self.outputs = outputs
        self.defaults = defaults
        self.seconds_per_time_unit = seconds_per_time_unit
        self._rhs = rhs
        self._output = output

    def parameters(self, overrides):
        """The default parameters with the scenario's overrides (unknown names refused)."""
        values = dict(self.defaults)
        for name, value in overrides.items():
            if name not in values:
                raise ValueError(f"{self.kind}: unknown parameter {name!r} "
                                 f"(known: {', '.join(values)})")
            values[name] = float(value)
        return values

    def rhs(self, x, u, p):
        """dx/dt in the model's time unit."""
        return self._rhs(x, u, p)

    def output(self, x, p):
        """y = g(x)."""
        return self._output(x, p)


def _robot_rhs(x, u, p):
    r, phi_dot, r_dot = x[1], x[2], x[3]
    m = p["m"]
    if p["printed_coriolis"] != 0.0:
        coriolis = r_dot * phi_dot * (2.0 * m)
    else:
        coriolis = r * r_dot * phi_dot * (2.0 * m)
    return ca.vertcat(
        phi_dot,
        r_dot,
        (u[0] - coriolis) / (r * r * m + p["J"]),
        u[1] / (p["rho"] * m) + r * phi_dot * phi_dot,
    )


ROBOT = PlantModel(
    kind="robot",
    states=["phi", "r", "phi_dot", "r_dot"],
    inputs=["T1", "T2"],
    outputs=["phi", "r"],
    defaults={"m": 1.0, "J": 6.4314, "rho": 1.0, "printed_coriolis": 0.0},
    seconds_per_time_unit=1.0,
    rhs=_robot_rhs,
    output=lambda x, p: ca.vertcat(x[0], x[1]),
)


def _cstr_rhs(x, u, p):
    c_a, c_b, theta, theta_k = x[0], x[1], x[2], x[3]
    dilution, q_k = u[0], u[1]
    inv_t = 1.0 / (theta + KELVIN_OFFSET)
    k1 = ca.exp(inv_t * p["e1"]) * p["k10"]
    k2 = ca.exp(inv_t * p["e2"]) * p["k20"]
    k3 = ca.exp(inv_t * p["e3"]) * p["k30"]
    r1 = k1 * c_a
    r2 = k2 * c_b
    r3 = k3 * c_a * c_a
    rho_cp = p["rho"] * p["cp"]
    kwa = p["kw"] * p["area"]
    return ca.vertcat(
        dilution * (p["c_a0"] - c_a) - r1 - r3,
        -dilution * c_b + r1 - r2,
        dilution * (p["theta0"] - theta)
        - (r1 * p["dh_ab"] + r2 * p["dh_bc"] + r3 * p["dh_ad"]) / rho_cp
        + (theta_k - theta) * (kwa / (rho_cp * p["volume"])),
        (q_k + (theta - theta_k) * kwa) / (p["m_k"] * p["cp_k"]),
    )


CSTR = PlantModel(
    kind="cstr",
    states=["c_A", "c_B", "theta", "theta_K"],
    inputs=["dilution", "Q_K"],
    outputs=["c_A", "c_B", "theta", "theta_K"],
    defaults={
        "k10": 1.287e12, "k20": 1.287e12, "k30": 9.043e9,
        "e1": -9758.3, "e2": -9758.3, "e3": -8560.0,
        "dh_ab": 4.2, "dh_bc": -11.0, "dh_ad": -41.85,
        "rho": 0.9342, "cp": 3.01, "kw": 4032.0, "area": 0.215, "volume": 10.0,
        "m_k": 5.0, "cp_k": 2.0, "c_a0": 5.10, "theta0": 104.9,
    },
    seconds_per_time_unit=3600.0,
    rhs=_cstr_rhs,
    output=lambda x, p: ca.vertcat(x[0], x[1], x[2], x[3]),
)

PLANTS = {"robot": ROBOT, "cstr": CSTR}


def plant_model(kind):
    """The built-in plant ``kind`` (the benchmark covers the robot and the CSTR)."""
    if kind not in PLANTS:
        raise ValueError(f"plant kind {kind!r} is not modelled here (known: {', '.join(PLANTS)})")
    return PLANTS[kind]


def discrete_step(model, params, sample_time, substeps):
    """CasADi SX functions ``F(x, u) -> x(k+1)`` (RK4, input held) and ``G(x) -> y``."""
    n, m = len(model.states), len(model.inputs)
    x = ca.SX.sym("x", n)
    u = ca.SX.sym("u", m)
    h = sample_time / model.seconds_per_time_unit / substeps
    xk = x
    for _ in range(substeps):
        k1 = model.rhs(xk, u, params)
        k2 = model.rhs(xk + k1 * (0.5 * h), u, params)
        k3 = model.rhs(xk + k2 * (0.5 * h), u, params)
        k4 = model.rhs(xk + k3 * h, u, params)
        xk = xk + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
    step = ca.Function("F", [x, u], [xk], ["x", "u"], ["x_next"])
    output = ca.Function("G", [x], [model.output(x, params)], ["x"], ["y"])
    return step, output


def continuous_rhs(model, params):
    """CasADi SX function ``f(x, u) -> dx/dt`` (model time unit)."""
    x = ca.SX.sym("x", len(model.states))
    u = ca.SX.sym("u", len(model.inputs))
    return ca.Function("f", [x, u], [model.rhs(x, u, params)], ["x", "u"], ["dx"])
