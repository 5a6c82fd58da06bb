"""do-mpc on its own CSTR example (``examples/CSTR`` of do-mpc: template_model.py,
template_mpc.py, main.py), nominal and deterministic: ``n_robust = 0`` and the uncertain
parameters alpha, beta at their nominal value 1 only.

The example's reactor is the van de Vusse CSTR of strata's ``cstr`` plant with two parameters
changed (V_R = 10.01 l instead of 10, a feed temperature of 130 degC instead of 104.9); the
same problem for strata is ``dompc_cstr.toml`` beside this file, and ``check_scenario`` below
verifies that the two agree.

The example's settings, reproduced here:
- continuous model, time in hours; t_step = 0.005 h (18 s), n_horizon = 20;
- orthogonal collocation, Radau, degree 2, one finite element per step;
- scaling: T_R, T_K by 100, Q_dot by 2000, F by 100;
- objective: lterm = mterm = (C_b - 0.6)^2; rterm F = 0.1, Q_dot = 1e-3;
- bounds: 0.1 <= C_a, C_b <= 2, T_R >= 50, 50 <= T_K <= 140, 5 <= F <= 100,
  -8500 <= Q_dot <= 0; T_R <= 140 as a soft constraint with penalty 1e2;
- x(0) = (0.8, 0.5, 134.14, 130.0), u(-1) = 0 (do-mpc's default u0); 50 steps.

The closed loop runs on strata's plant (the RK4 model with 4 substeps, ``models.py``) so that
every tool's trajectory is measured on the same plant; the example itself simulates with
CVODES, which the run reports as a difference of the plant (``cvodes_difference``).
"""

import time
import warnings

import casadi as ca
import numpy as np

with warnings.catch_warnings():
    # do-mpc announces its optional features (ONNX, OPC UA, approximate MPC) on import.
    warnings.simplefilter("ignore")
    import do_mpc
from models import CSTR, discrete_step

# do-mpc's setup applies NumPy functions to CasADi values, which CasADi 3.8 answers with the
# legacy (3.7) behaviour that do-mpc expects, and a notice.
warnings.filterwarnings("ignore", message=r"\s*casadi: a numpy function was called",
                        category=FutureWarning)

# do-mpc's example, template_model.py (nominal alpha = beta = 1).
EXAMPLE_MODEL = {
    "K0_ab": 1.287e12, "K0_bc": 1.287e12, "K0_ad": 9.043e9,
    "E_A_ab": 9758.3, "E_A_bc": 9758.3, "E_A_ad": 8560.0,
    "H_R_ab": 4.2, "H_R_bc": -11.0, "H_R_ad": -41.85,
    "Rou": 0.9342, "Cp": 3.01, "Cp_k": 2.0, "A_R": 0.215, "V_R": 10.01, "m_k": 5.0,
    "T_in": 130.0, "K_w": 4032.0, "C_A0": (5.7 + 4.5) / 2.0 * 1.0,
}
# template_mpc.py and main.py.
EXAMPLE_MPC = {
    "n_horizon": 20, "t_step": 0.005, "collocation_deg": 2, "collocation_ni": 1,
    "scaling_x": {"T_R": 100.0, "T_K": 100.0}, "scaling_u": {"Q_dot": 2000.0, "F": 100.0},
    "setpoint_C_b": 0.6, "rterm": {"F": 0.1, "Q_dot": 1e-3},
    "x_lower": {"C_a": 0.1, "C_b": 0.1, "T_R": 50.0, "T_K": 50.0},
    "x_upper": {"C_a": 2.0, "C_b": 2.0, "T_K": 140.0},
    "u_lower": {"F": 5.0, "Q_dot": -8500.0}, "u_upper": {"F": 100.0, "Q_dot": 0.0},
    "T_R_soft_upper": 140.0, "T_R_soft_penalty": 1e2,
    "x0": [0.8, 0.5, 134.14, 130.0], "steps": 50,
}
# strata's names for do-mpc's: states C_a, C_b, T_R, T_K; inputs F, Q_dot.
STATES = ["C_a", "C_b", "T_R", "T_K"]
INPUTS = ["F", "Q_dot"]


def template_model():
    """do-mpc's CSTR model (template_model.py), SX."""
    p = EXAMPLE_MODEL
    model = do_mpc.model.Model("continuous", "SX")
    C_a = model.set_variable(var_type="_x", var_name="C_a", shape=(1, 1))
    C_b = model.set_variable(var_type="_x", var_name="C_b", shape=(1, 1))
    T_R = model.set_variable(var_type="_x", var_name="T_R", shape=(1, 1))
    T_K = model.set_variable(var_type="_x", var_name="T_K", shape=(1, 1))
    F = model.set_variable(var_type="_u", var_name="F")
    Q_dot = model.set_variable(var_type="_u", var_name="Q_dot")
    alpha = model.set_variable(var_type="_p", var_name="alpha")
    beta = model.set_variable(var_type="_p", var_name="beta")
    T_dif = model.set_expression(expr_name="T_dif", expr=T_R - T_K)
    K_1 = beta * p["K0_ab"] * ca.exp((-p["E_A_ab"]) / (T_R + 273.15))
    K_2 = p["K0_bc"] * ca.exp((-p["E_A_bc"]) / (T_R + 273.15))
    K_3 = p["K0_ad"] * ca.exp((-alpha * p["E_A_ad"]) / (T_R + 273.15))
    model.set_rhs("C_a", F * (p["C_A0"] - C_a) - K_1 * C_a - K_3 * (C_a ** 2))
    model.set_rhs("C_b", -F * C_b + K_1 * C_a - K_2 * C_b)
    model.set_rhs("T_R", ((K_1 * C_a * p["H_R_ab"] + K_2 * C_b * p["H_R_bc"]
                           + K_3 * (C_a ** 2) * p["H_R_ad"]) / (-p["Rou"] * p["Cp"]))
                  + F * (p["T_in"] - T_R)
                  + (((p["K_w"] * p["A_R"]) * (-T_dif)) / (p["Rou"] * p["Cp"] * p["V_R"])))
    model.set_rhs("T_K", (Q_dot + p["K_w"] * p["A_R"] * (T_dif)) / (p["m_k"] * p["Cp_k"]))
    model.setup()
    return model


def template_mpc(model):
    """do-mpc's MPC of the example (template_mpc.py) with n_robust = 0, nominal parameters."""
    s = EXAMPLE_MPC
    mpc = do_mpc.controller.MPC(model)
    mpc.settings.n_horizon = s["n_horizon"]
    mpc.settings.n_robust = 0
    mpc.settings.open_loop = 0
    mpc.settings.t_step = s["t_step"]
    mpc.settings.state_discretization = "collocation"
    mpc.settings.collocation_type = "radau"
    mpc.settings.collocation_deg = s["collocation_deg"]
    mpc.settings.collocation_ni = s["collocation_ni"]
    mpc.settings.store_full_solution = True
    mpc.settings.supress_ipopt_output()
    for name, v in s["scaling_x"].items():
        mpc.scaling["_x", name] = v
    for name, v in s["scaling_u"].items():
        mpc.scaling["_u", name] = v
    stage = (model.x["C_b"] - s["setpoint_C_b"]) ** 2
    mpc.set_objective(mterm=stage, lterm=stage)
    mpc.set_rterm(**s["rterm"])
    for name, v in s["x_lower"].items():
        mpc.bounds["lower", "_x", name] = v
    for name, v in s["x_upper"].items():
        mpc.bounds["upper", "_x", name] = v
    for name, v in s["u_lower"].items():
        mpc.bounds["lower", "_u", name] = v
    for name, v in s["u_upper"].items():
        mpc.bounds["upper", "_u", name] = v
    mpc.set_nl_cons("T_R", model.x["T_R"], ub=s["T_R_soft_upper"], soft_constraint=True,
                    penalty_term_cons=s["T_R_soft_penalty"])
    mpc.set_uncertainty_values(alpha=np.array([1.0]), beta=np.array([1.0]))
    mpc.setup()
    return mpc


class TimedSolver:
    """Wraps do-mpc's CasADi solver so that only the solver call is timed."""

    def __init__(self, solver):
        self.solver = solver
        self.times = []

    def __call__(self, **kwargs):
        started = time.perf_counter()
        out = self.solver(**kwargs)
        self.times.append(time.perf_counter() - started)
        return out

    def stats(self):
        return self.solver.stats()


def strata_plant():
    """strata's ``cstr`` plant with the example's parameters, at the example's t_step."""
    params = CSTR.parameters({"volume": EXAMPLE_MODEL["V_R"], "theta0": EXAMPLE_MODEL["T_in"]})
    sample_time = EXAMPLE_MPC["t_step"] * CSTR.seconds_per_time_unit
    return discrete_step(CSTR, params, sample_time, 4)


def run(steps=None):
    """The closed loop: do-mpc's MPC (timed: the solver call, and make_step as a whole) on
    strata's RK4 plant."""
    steps = EXAMPLE_MPC["steps"] if steps is None else steps
    model = template_model()
    mpc = template_mpc(model)
    timed = TimedSolver(mpc.S)
    mpc.S = timed
    F, _ = strata_plant()
    x = np.array(EXAMPLE_MPC["x0"], dtype=float)
    mpc.x0 = x.reshape(-1, 1)
    mpc.set_initial_guess()
    rows = []
    reference = [None, EXAMPLE_MPC["setpoint_C_b"], None, None]
    for _ in range(steps):
        started = time.perf_counter()
        u = np.array(mpc.make_step(x.reshape(-1, 1))).ravel()
        whole = time.perf_counter() - started
        stats = mpc.solver_stats
        slack = max(float(mpc.opt_x_num_unscaled["_eps", k, 0])
                    for k in range(EXAMPLE_MPC["n_horizon"]))
        rows.append({
            "x": x.tolist(), "y": x.tolist(), "u": u.tolist(), "ref": reference,
            "status": stats.get("return_status", "unknown"),
            "iterations": int(stats.get("iter_count", -1)),
            "time_us": timed.times[-1] * 1e6,
            "make_step_us": whole * 1e6,
            "largest_slack": slack,
        })
        x = np.array(F(x, u)).ravel()
    return rows


def objective_mapping_check(steps=3):
    """The largest relative difference, over the first ``steps`` closed-loop steps, between
    do-mpc's own NLP objective at its solution and the mapping of the README:

        sum_{k=0..N-1} (C_b,k - 0.6)^2 + (C_b,N - 0.6)^2
          + sum_{k=0..N-1} [0.1/100^2 dF_k^2 + 1e-3/2000^2 dQ_k^2] + 1e2 sum_k eps_k

    with dF_0, dQ_0 measured from the previously applied input (0 before the first step); the
    k = 0 term is a constant of each step's problem, the rest is strata's cost with
    lambda = (1e-5, 2.5e-10) (the slack term aside, see the README)."""
    s = EXAMPLE_MPC
    n = s["n_horizon"]
    lam = [s["rterm"][u] / s["scaling_u"][u] ** 2 for u in INPUTS]
    model = template_model()
    mpc = template_mpc(model)
    objective = ca.Function("objective", [mpc._opt_x, mpc._opt_p], [mpc._nlp_obj])
    F, _ = strata_plant()
    x = np.array(s["x0"], dtype=float)
    mpc.x0 = x.reshape(-1, 1)
    mpc.set_initial_guess()
    u_prev = np.zeros(2)
    worst = 0.0
    for _ in range(steps):
        u = np.array(mpc.make_step(x.reshape(-1, 1))).ravel()
        sol = mpc.opt_x_num_unscaled
        xs = [np.array(sol["_x", k, 0, -1]).ravel() for k in range(n + 1)]
        us = [np.array(sol["_u", k, 0]).ravel() for k in range(n)]
        mapped = sum((xk[1] - s["setpoint_C_b"]) ** 2 for xk in xs)
        before = u_prev
        for uk in us:
            mapped += sum(l * (a - b) ** 2 for l, a, b in zip(lam, uk, before))
            before = uk
        mapped += s["T_R_soft_penalty"] * sum(float(sol["_eps", k, 0]) for k in range(n))
        own = float(objective(mpc._opt_x_num, mpc._opt_p_num))
        worst = max(worst, abs(own - mapped) / abs(own))
        u_prev = u
        x = np.array(F(x, u)).ravel()
    return worst


def cvodes_difference(rows):
    """Largest relative state difference over one sample between strata's RK4 plant and
    do-mpc's own simulator (CVODES, tolerances 1e-10) along a trajectory."""
    model = template_model()
    sim = do_mpc.simulator.Simulator(model)
    sim.set_param(integration_tool="cvodes", abstol=1e-10, reltol=1e-10,
                  t_step=EXAMPLE_MPC["t_step"])
    p_num = sim.get_p_template()
    p_num["alpha"] = 1.0
    p_num["beta"] = 1.0
    sim.set_p_fun(lambda t: p_num)
    sim.setup()
    F, _ = strata_plant()
    worst = 0.0
    for r in rows:
        x = np.array(r["x"], dtype=float)
        u = np.array(r["u"], dtype=float).reshape(-1, 1)
        sim.x0 = x.reshape(-1, 1)
        x_cvodes = np.array(sim.make_step(u)).ravel()
        x_rk4 = np.array(F(x, u.ravel())).ravel()
        worst = max(worst, float(np.max(np.abs(x_rk4 - x_cvodes) / np.maximum(1.0, np.abs(x_cvodes)))))
    return worst


def check_scenario(problem):
    """Checks that strata's scenario ``dompc_cstr.toml`` states the example's problem in
    strata's terms (see the README for the mapping); raises on any difference."""
    s, m = EXAMPLE_MPC, EXAMPLE_MODEL

    def same(what, a, b):
        if not np.allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float),
                           rtol=1e-12, atol=0.0):
            raise AssertionError(f"dompc_cstr.toml: {what} is {a}, the do-mpc example's {b}")

    p = problem.params
    same("k10, k20, k30", [p["k10"], p["k20"], p["k30"]], [m["K0_ab"], m["K0_bc"], m["K0_ad"]])
    same("e1, e2, e3", [p["e1"], p["e2"], p["e3"]], [-m["E_A_ab"], -m["E_A_bc"], -m["E_A_ad"]])
    same("dh", [p["dh_ab"], p["dh_bc"], p["dh_ad"]], [m["H_R_ab"], m["H_R_bc"], m["H_R_ad"]])
    same("rho, cp, cp_k", [p["rho"], p["cp"], p["cp_k"]], [m["Rou"], m["Cp"], m["Cp_k"]])
    same("area, volume, m_k, kw", [p["area"], p["volume"], p["m_k"], p["kw"]],
         [m["A_R"], m["V_R"], m["m_k"], m["K_w"]])
    same("c_a0, theta0", [p["c_a0"], p["theta0"]], [m["C_A0"], m["T_in"]])
    same("sample time", problem.sample_time, s["t_step"] * 3600.0)
    same("N2, Nu", [problem.n2, problem.nu, problem.n1], [s["n_horizon"], s["n_horizon"], 1])
    same("x(0)", problem.x0, s["x0"])
    same("u(-1)", problem.u_prev, [0.0, 0.0])
    same("steps", problem.steps, s["steps"])
    same("u bounds", [problem.u_low, problem.u_high],
         [[s["u_lower"]["F"], s["u_lower"]["Q_dot"]], [s["u_upper"]["F"], s["u_upper"]["Q_dot"]]])
    # rterm acts on the scaled inputs in do-mpc: lambda = r / scaling^2.
    same("move weights", problem.lam,
         [s["rterm"]["F"] / s["scaling_u"]["F"] ** 2,
          s["rterm"]["Q_dot"] / s["scaling_u"]["Q_dot"] ** 2])
    if problem.reference != [None, s["setpoint_C_b"], None, None] or problem.gamma[1] != 1.0:
        raise AssertionError("dompc_cstr.toml: the objective is not (c_B - 0.6)^2")
    bounds = {b.index: b for b in problem.output_bounds}
    expected = {0: (0.1, 2.0, False), 1: (0.1, 2.0, False), 2: (50.0, 140.0, True),
                3: (50.0, 140.0, False)}
    for i, (lo, hi, soft) in expected.items():
        b = bounds.get(i)
        if b is None or (b.low, b.high, b.soft) != (lo, hi, soft):
            raise AssertionError(f"dompc_cstr.toml: bounds of {STATES[i]} differ from the example")
    if bounds[2].linear != s["T_R_soft_penalty"]:
        raise AssertionError("dompc_cstr.toml: the T_R slack's linear weight is not 1e2")
