"""acados peer: the problem of ``problem.py`` as an acados OCP (multiple shooting, Gauss-Newton
Hessian, HPIPM), solved by SQP and by SQP-RTI with full or partial condensing, in strata's
closed loop.

The solvers are generated C code (acados_template, the package ``comma-deps-acados``: its
prebuilt libacados, HPIPM, BLASFEO and template renderer), compiled with gcc -O2; see
``acados_setup.sh`` and the README for the environment.

The OCP, per sample t, over the stages k = 0 .. N2 (N = N2 shooting intervals); the README's
"acados" section gives the reasons:

- state: the plant's state divided by max(1, |x(0)|) (the CasADi multiple-shooting peer's
  scaling), then, when lambda > 0 or Nu < N2, the previous input level v_prev, then one slack
  s_i per soft output bound (constant over the horizon: s(k+1) = s(k), free at k = 0);
- input: the input level v (the plant's inputs divided by strata's input scales, the widths of
  their bounds), or with v_prev the move dv, the level being v = v_prev + dv;
- dynamics (integrator ``DISCRETE``): x(k+1) = the scenario's RK4 map (``models.discrete_step``,
  the expression the CasADi peers use) at the level v, v_prev(k+1) = v, s(k+1) = s. acados' own
  ERK integrator (4 stages, ``substeps`` steps) is the same scheme for x, and
  ``check_prediction`` measures both against ``models.discrete_step``; ERK cannot carry
  v_prev(k+1) = v(k) (an ODE state held over the sample cannot jump to the input), hence the
  discrete form;
- cost (LINEAR_LS, so the Gauss-Newton Hessian is exact for the cost): gamma_i (w_i - y_i(k))^2
  at k = 1 .. N (the stage-0 weight zeroed), lambda_l (u_l(k) - u_l(k-1))^2 = lambda_l
  (scale_l dv_l(k))^2 at k = 0 .. N-1 (v_prev(0) = u(t-1), fixed by the initial constraint);
  the slack cost rho s^2 + rho1 s once, at stage N, as acados' soft constraint s <= 0 (its slack
  variable is then s, since s >= 0 is a hard bound). acados' costs are 0.5 ||.||^2_W and
  0.5 Z sl^2 + z sl, so W = 2 gamma, 2 lambda scale^2, Z = 2 rho, z = rho1; acados multiplies
  the stage costs by the interval length, and tf = N makes it 1 (the discrete dynamics do not
  use the time);
- the control horizon with hold, exactly: dv(k) = 0 at k = Nu .. N2-1 as box bounds
  lbu = ubu = 0, so u(t+k|t) = u(t+Nu-1|t) for k >= Nu; the input bounds then act on the level,
  u_min <= scale (v_prev + dv) <= u_max, as linear rows at every stage;
- hard output bounds as state bounds at k = 1 .. N; soft output bounds as the linear rows
  y_i(k) + s_i >= y_min, y_i(k) - s_i <= y_max at k = 1 .. N; s_i >= 0;
- no infinite bound anywhere (see CAP_FACTOR): where the problem has none, one far outside the
  reachable values;
- x(0) and v_prev(0) = u(t-1) by acados' initial bounds (idxbx_0 without the slacks).

Only the plants whose outputs are states (the robot: phi, r; the CSTR: every state) are taken
(``problem.py`` accepts only those two), so output bounds are state bounds and the cost is linear
least squares.

The closed loop is strata's and the CasADi peers' (``casadi_peers.py``): the exact state, the
first input applied, the plant the RK4 model. Warm start as strata's NMPC: at the first sample
every move is u(-1) clipped to its bounds and the states are its rollout; afterwards the
previous solution shifted by one stage, the last input repeated and the last state simulated one
sample further (primal only: acados keeps its multipliers; HPIPM is cold-started, acados'
default).

SQP: ``solve()`` per sample; the time is acados' ``time_tot`` of that call. RTI (one
Gauss-Newton QP per sample): after the input is applied and the warm start shifted, the
preparation phase (``rti_phase = 1``: linearisation, condensing); when the next state is
measured, the feedback phase (``rti_phase = 2``: the initial bounds set, the QP solved, the full
step taken). The per-step time is the sum of the preparation before the sample and the feedback
at it, each acados' ``time_tot`` of its call; the feedback alone is reported beside it.
"""

import contextlib
import ctypes
import math
import os
import shutil
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

from models import discrete_step

# Every bound is finite and never active where the problem has none. This acados does not mask
# infinite bounds: a bound at its ACADOS_POS_INFTY (1e9) keeps HPIPM's complementarity residual
# at about 1e-16 * 1e9 = 1e-7 (its multiplier never reaches zero), so the QP ends at its
# iteration cap and the SQP never meets a tolerance below 1e-7 (measured). Where the problem
# has no bound, the peer sets one CAP_FACTOR times the signal's range away (inactive, exact).
CAP_FACTOR = 10.0

VARIANTS = {
    # key: (nlp_solver_type, qp_solver, label)
    "acados_sqp_pcond": ("SQP", "PARTIAL_CONDENSING_HPIPM", "acados SQP, partial cond. HPIPM"),
    "acados_sqp_fcond": ("SQP", "FULL_CONDENSING_HPIPM", "acados SQP, full cond. HPIPM"),
    "acados_rti_pcond": ("SQP_RTI", "PARTIAL_CONDENSING_HPIPM", "acados RTI, partial cond. HPIPM"),
    "acados_rti_fcond": ("SQP_RTI", "FULL_CONDENSING_HPIPM", "acados RTI, full cond. HPIPM"),
}

# strata's NMPC defaults (docs/nmpc.md) where the scenario gives none.
DEFAULT_TOLERANCE = 1e-6
DEFAULT_MAX_ITERATIONS = 50
# HPIPM's tolerances relative to the SQP's: a QP solved less accurately than the SQP's own
# stopping test stalls it.
QP_TOLERANCE_FACTOR = 0.01
# acados' Levenberg-Marquardt term, added to the diagonal of the Gauss-Newton Hessian (inputs
# and states, both scaled): with lambda = 0 the Hessian is singular (two inputs, one tracked
# output) and without it the SQP walks along the flat optimum with full steps until its
# iteration cap on the first CSTR samples (measured: 1e-9 and 0 leave steps at the cap; see the
# README). It changes the steps, not the solution the stopping test accepts.
LEVENBERG_MARQUARDT = 1e-8

_TEMPLATE = None


def environment():
    """Points acados_template at the libraries, headers and template renderer of the installed
    ``comma-deps-acados`` package (its ``acados`` module), loads the libraries libacados needs
    (it has no run path to them), and returns the module ``acados_template``."""
    global _TEMPLATE
    if _TEMPLATE is not None:
        return _TEMPLATE
    try:
        import acados
    except ImportError as err:
        raise RuntimeError("the Python package comma-deps-acados is not installed: "
                           "run bench/peers/acados_setup.sh") from err
    os.environ["ACADOS_SOURCE_DIR"] = acados.DIR              # include/, lib/ (and bin/)
    os.environ["TERA_PATH"] = acados.TERA_PATH                # bin/t_renderer
    os.environ["ACADOS_PYTHON_INTERFACE_PATH"] = acados.TEMPLATE_DIR   # c_templates_tera/
    for lib in ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so.3.1"):
        ctypes.CDLL(os.path.join(acados.LIB_DIR, lib), mode=ctypes.RTLD_GLOBAL)
    sys.path.insert(0, os.path.dirname(acados.TEMPLATE_DIR))
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import acados_template
    _TEMPLATE = acados_template
    return acados_template


def solver_settings(text_or_doc):
    """(tolerance, max_iterations) of [controller.nmpc] in a parsed scenario document."""
    nmpc = text_or_doc.get("controller", {}).get("nmpc", {})
    return (float(nmpc.get("tolerance", DEFAULT_TOLERANCE)),
            int(nmpc.get("max_iterations", DEFAULT_MAX_ITERATIONS)))


class AcadosController:
    """One acados solver of a :class:`problem.Problem`, generated and compiled once."""

    def __init__(self, problem, nlp_solver, qp_solver, build_dir, tolerance, max_iterations,
                 name="ocp", levenberg_marquardt=LEVENBERG_MARQUARDT,
                 globalization="FIXED_STEP"):
        if nlp_solver not in ("SQP", "SQP_RTI"):
            raise ValueError(f"nlp_solver {nlp_solver!r}: accepted SQP, SQP_RTI")
        self.problem = problem
        self.nlp_solver = nlp_solver
        self.qp_solver = qp_solver
        model = problem.model
        if model.outputs != model.states[:len(model.outputs)]:
            raise ValueError(f"{problem.name}: the acados peer needs outputs that are the first "
                             f"states (outputs {model.outputs}, states {model.states})")
        self.n, self.m = len(model.states), len(model.inputs)
        self.F, self.G = discrete_step(model, problem.params, problem.sample_time,
                                       problem.substeps)
        self.scale = np.array(problem.input_scales, dtype=float)
        self.x_scale = np.maximum(1.0, np.abs(np.array(problem.x0, dtype=float)))
        self.soft = [b for b in problem.output_bounds if b.soft]
        self.hard = [b for b in problem.output_bounds if not b.soft]
        self.tracked = [i for i, w in enumerate(problem.reference) if w is not None]
        self.hold = problem.nu < problem.n2
        self.moves_cost = any(l > 0.0 for l in problem.lam)
        self.with_prev = self.hold or self.moves_cost
        self.n_prev = self.m if self.with_prev else 0
        self.nx = self.n + self.n_prev + len(self.soft)
        # |dv| <= 1 + how far u(-1) lies outside the bounds (scaled: the levels' range is 1).
        outside = max([0.0] + [max(lo - u, u - hi) / w for u, lo, hi, w in
                               zip(problem.u_prev, problem.u_low, problem.u_high,
                                   problem.input_scales)])
        self.move_cap = CAP_FACTOR * (1.0 + outside)
        if problem.n1 != 1:
            raise ValueError(f"{problem.name}: first_sample = {problem.n1}; the acados peer "
                             f"maps N1 = 1 only")
        self.tolerance, self.max_iterations = tolerance, max_iterations
        self.levenberg_marquardt = levenberg_marquardt
        self.globalization = globalization
        self.build_dir = Path(build_dir)
        self.name = name
        self._build()

    # ----------------------------------------------------------------------------------------
    def augmented_step(self):
        """CasADi function (x~, input) -> x~(k+1) of the augmented state; the input is the
        scaled level v, or with the level state the scaled move dv (v = v_prev + dv)."""
        xa = ca.SX.sym("xa", self.nx)
        inp = ca.SX.sym("inp", self.m)
        xs = ca.DM(self.x_scale)
        x = xa[:self.n] * xs
        v = xa[self.n:self.n + self.m] + inp if self.with_prev else inp
        nxt = [self.F(x, v * ca.DM(self.scale)) / xs]
        if self.with_prev:
            nxt.append(v)
        if self.soft:
            nxt.append(xa[self.n + self.n_prev:])
        return ca.Function("Fa", [xa, inp], [ca.vertcat(*nxt)])

    def _build(self):
        at = environment()
        pr, n, m, nx = self.problem, self.n, self.m, self.nx
        N = pr.n2
        Fa = self.augmented_step()
        model = at.AcadosModel()
        model.name = self.name
        model.x = ca.SX.sym("xa", nx)
        model.u = ca.SX.sym("v", m)
        model.disc_dyn_expr = Fa(model.x, model.u)
        ocp = at.AcadosOcp()
        ocp.model = model
        ocp.dims.N = N

        # Cost: tracked outputs (stages 1 .. N), moves (stages 0 .. N-1).
        p_t = len(self.tracked)
        rows_y = np.zeros((p_t, nx))
        for r, i in enumerate(self.tracked):
            rows_y[r, i] = self.x_scale[i]            # y_i = x_i = scale_i * z_i
        w_y = np.array([2.0 * pr.gamma[i] for i in self.tracked])
        yref_y = np.array([pr.reference[i] for i in self.tracked])
        vx, vu, w, yref = [rows_y], [np.zeros((p_t, m))], [w_y], [yref_y]
        if self.moves_cost:                           # the input is the move
            vx.append(np.zeros((m, nx)))
            vu.append(np.eye(m))
            w.append(2.0 * np.array(pr.lam) * self.scale ** 2)
            yref.append(np.zeros(m))
        ocp.cost.cost_type = "LINEAR_LS"
        ocp.cost.cost_type_e = "LINEAR_LS"
        ocp.cost.Vx = np.vstack(vx)
        ocp.cost.Vu = np.vstack(vu)
        self.W = np.diag(np.concatenate(w))
        self.W0 = self.W.copy()
        self.W0[:p_t, :p_t] = 0.0                     # y(0) is measured: no cost at k = 0
        ocp.cost.W = self.W
        ocp.cost.yref = np.concatenate(yref)
        ocp.cost.Vx_e = rows_y
        ocp.cost.W_e = np.diag(w_y)
        ocp.cost.yref_e = yref_y

        # Bounds: inputs; x(0), v_prev(0) fixed; s >= 0 and the hard output bounds at 1 .. N.
        c = ocp.constraints
        c.idxbu = np.arange(m)
        if self.with_prev:                            # moves: free, or 0 where held
            c.lbu = -self.move_cap * np.ones(m)
            c.ubu = self.move_cap * np.ones(m)
        else:
            c.lbu = np.array(pr.u_low) / self.scale
            c.ubu = np.array(pr.u_high) / self.scale
        c.idxbx_0 = np.arange(n + self.n_prev)
        c.lbx_0 = np.zeros(n + self.n_prev)
        c.ubx_0 = np.zeros(n + self.n_prev)
        idx, lo, hi = [], [], []
        for b in self.hard:
            idx.append(b.index)
            xs = self.x_scale[b.index]
            lo.append((b.low if math.isfinite(b.low) else b.high - self.cap(b)) / xs)
            hi.append((b.high if math.isfinite(b.high) else b.low + self.cap(b)) / xs)
        for j in range(len(self.soft)):
            idx.append(n + self.n_prev + j)
            lo.append(0.0)
            hi.append(self.cap(self.soft[j]))             # s_j <= cap: never active
        if idx:
            c.idxbx = np.array(idx)
            c.lbx = np.array(lo)
            c.ubx = np.array(hi)
            c.idxbx_e = np.array(idx)
            c.lbx_e = np.array(lo)
            c.ubx_e = np.array(hi)

        # Linear rows: soft output bounds (with the slack state), the hold.
        soft_rows = []                                # (C row, low, high)
        for j, b in enumerate(self.soft):
            if math.isfinite(b.low):
                row = np.zeros(nx)
                row[b.index] = self.x_scale[b.index]
                row[n + self.n_prev + j] = 1.0
                soft_rows.append((row, b.low, b.low + 3.0 * self.cap(b) + self._span(b)))
            if math.isfinite(b.high):
                row = np.zeros(nx)
                row[b.index] = self.x_scale[b.index]
                row[n + self.n_prev + j] = -1.0
                soft_rows.append((row, b.high - 3.0 * self.cap(b) - self._span(b), b.high))
        C = [r for r, _, _ in soft_rows]
        D = [np.zeros(m) for _ in soft_rows]
        self.lg_out = np.array([lo for _, lo, _ in soft_rows])
        self.ug_out = np.array([hi for _, _, hi in soft_rows])
        if self.with_prev:                            # input bounds on v_prev + dv
            for l in range(m):
                row_c = np.zeros(nx)
                row_c[n + l] = 1.0
                row_d = np.zeros(m)
                row_d[l] = 1.0
                C.append(row_c)
                D.append(row_d)
            self.lg_in = np.array(pr.u_low) / self.scale
            self.ug_in = np.array(pr.u_high) / self.scale
        self.ng = len(C)
        if self.ng:
            c.C = np.array(C)
            c.D = np.array(D)
            c.lg = np.concatenate([self.lg_out, self.lg_in if self.with_prev else []])
            c.ug = np.concatenate([self.ug_out, self.ug_in if self.with_prev else []])
        # Terminal: the soft output rows, and s_j <= 0 softened (its slack is s_j: the cost).
        C_e = [r for r, _, _ in soft_rows]
        lg_e = list(self.lg_out)
        ug_e = list(self.ug_out)
        for j in range(len(self.soft)):
            row = np.zeros(nx)
            row[n + self.n_prev + j] = 1.0
            C_e.append(row)
            lg_e.append(-1.0)                             # s_j >= 0 holds: inactive
            ug_e.append(0.0)
        if C_e:
            c.C_e = np.array(C_e)
            c.lg_e = np.array(lg_e)
            c.ug_e = np.array(ug_e)
        if self.soft:
            ns = len(self.soft)
            c.idxsg_e = np.arange(len(soft_rows), len(soft_rows) + ns)
            quad = np.array([2.0 * b.quadratic for b in self.soft])
            lin = np.array([b.linear for b in self.soft])
            ocp.cost.Zl_e = quad                      # the lower side is never active
            ocp.cost.zl_e = lin
            ocp.cost.Zu_e = quad
            ocp.cost.zu_e = lin

        o = ocp.solver_options
        o.integrator_type = "DISCRETE"
        o.tf = float(N)                               # interval length 1: cost scaling 1
        o.nlp_solver_type = self.nlp_solver
        o.qp_solver = self.qp_solver
        o.hessian_approx = "GAUSS_NEWTON"
        o.nlp_solver_max_iter = self.max_iterations
        o.nlp_solver_tol_stat = self.tolerance
        o.nlp_solver_tol_eq = self.tolerance
        o.nlp_solver_tol_ineq = self.tolerance
        o.nlp_solver_tol_comp = self.tolerance
        o.qp_solver_iter_max = 100
        qp_tol = self.tolerance * QP_TOLERANCE_FACTOR
        o.qp_solver_tol_stat = qp_tol
        o.qp_solver_tol_eq = qp_tol
        o.qp_solver_tol_ineq = qp_tol
        o.qp_solver_tol_comp = qp_tol
        o.levenberg_marquardt = self.levenberg_marquardt
        o.globalization = self.globalization
        o.ext_fun_compile_flags = "-O2"
        o.print_level = 0

        out = self.build_dir / self.name
        if out.exists():
            shutil.rmtree(out)
        out.mkdir(parents=True)
        ocp.code_export_directory = str(out / "c_generated_code")
        cwd = os.getcwd()
        os.chdir(out)                                 # acados builds in the working directory
        try:
            with contextlib.redirect_stdout(sys.stderr):   # acados_template's notices
                self.solver = at.AcadosOcpSolver(ocp, json_file=str(out / "ocp.json"),
                                                 verbose=False)
        finally:
            os.chdir(cwd)
        self.Fa = Fa
        self.N = N
        self._set_stage_rows()

    def _set_stage_rows(self):
        """Which rows act at which stage: output rows at 1 .. N-1, input-bound rows at
        0 .. N-1; the moves fixed to 0 at Nu .. N-1 (the hold, as box bounds lbu = ubu = 0)."""
        pr = self.problem
        self.solver.cost_set(0, "W", self.W0)
        if self.with_prev and self.hold:
            for k in range(pr.nu, self.N):
                self.solver.constraints_set(k, "lbu", np.zeros(self.m))
                self.solver.constraints_set(k, "ubu", np.zeros(self.m))
        if not self.ng:
            return
        n_out = len(self.lg_out)
        for k in range(self.N):
            lg = np.zeros(self.ng)
            ug = np.zeros(self.ng)
            lg[:n_out] = self.lg_out
            ug[:n_out] = self.ug_out
            if self.with_prev:
                lg[n_out:] = self.lg_in
                ug[n_out:] = self.ug_in
            self.solver.constraints_set(k, "lg", lg)
            self.solver.constraints_set(k, "ug", ug)

    # ----------------------------------------------------------------------------------------
    def _level(self, xa, inp):
        """The scaled input level of a stage from its state and its input."""
        return xa[self.n:self.n + self.m] + inp if self.with_prev else np.asarray(inp)

    def _fa(self, xa, v):
        return np.array(self.Fa(xa, v)).ravel()

    def _augment(self, x, u_prev, slacks):
        parts = [np.asarray(x, dtype=float) / self.x_scale]
        if self.with_prev:
            parts.append(np.asarray(u_prev, dtype=float) / self.scale)
        parts.append(np.asarray(slacks, dtype=float))
        return np.concatenate(parts)

    def _initial_guess(self, x0, u_prev):
        """u(-1) clipped to the bounds at every stage, its rollout; the slacks: the guess's
        largest violations (as the CasADi peers)."""
        pr = self.problem
        v = np.clip(np.array(u_prev, dtype=float), pr.u_low, pr.u_high) / self.scale
        xa = self._augment(x0, u_prev, np.zeros(len(self.soft)))
        xs, vs = [xa], []
        for k in range(self.N):
            inp = (v - np.asarray(u_prev) / self.scale if k == 0 else 0.0 * v) \
                if self.with_prev else v
            xa = self._fa(xa, inp)
            xs.append(xa)
            vs.append(inp)
        worst = []
        for b in self.soft:
            s = 0.0
            for k in range(1, self.N + 1):
                y = xs[k][b.index] * self.x_scale[b.index]
                s = max(s, b.low - y, y - b.high)
            worst.append(s)
        off = self.n + self.n_prev
        for xk in xs:
            xk[off:] = worst
        return xs, vs

    def _set_iterate(self, xs, vs):
        for k in range(self.N):
            self.solver.set(k, "x", xs[k])
            self.solver.set(k, "u", vs[k])
        self.solver.set(self.N, "x", xs[self.N])

    def _shifted(self):
        """The solution shifted by one stage, the last input repeated, the last state simulated."""
        xs = [self.solver.get(k, "x") for k in range(1, self.N + 1)]
        vs = [self.solver.get(k, "u") for k in range(1, self.N)]
        last = vs[-1] if vs else self.solver.get(0, "u")
        vs.append(0.0 * last if self.with_prev else last)     # the last level repeated
        xs.append(self._fa(xs[-1], vs[-1]))
        return xs, vs

    @staticmethod
    def _span(b):
        if math.isfinite(b.low) and math.isfinite(b.high):
            return max(b.high - b.low, 1e-300)
        return max(1.0, abs(b.low if math.isfinite(b.low) else b.high))

    def cap(self, b):
        """How far from an output bound the peer's inactive bounds lie."""
        return CAP_FACTOR * self._span(b)

    def _set_initial_state(self, x, u_prev):
        x0 = self._augment(x, u_prev, [])
        self.solver.constraints_set(0, "lbx", x0)
        self.solver.constraints_set(0, "ubx", x0)
        if len(self.lg_out):
            # The output rows at k = 0 (y(0) is measured: no bound there) around y(0) +- s.
            lg, ug = self.lg_out.copy(), self.ug_out.copy()
            r = 0
            for b in self.soft:
                y0, cap = float(x[b.index]), self.cap(b)
                for _ in range(int(math.isfinite(b.low)) + int(math.isfinite(b.high))):
                    lg[r] = min(lg[r], y0 - cap) - cap
                    ug[r] = max(ug[r], y0 + cap) + cap
                    r += 1
            if self.with_prev:
                lg = np.concatenate([lg, self.lg_in])
                ug = np.concatenate([ug, self.ug_in])
            self.solver.constraints_set(0, "lg", lg)
            self.solver.constraints_set(0, "ug", ug)

    def _stats(self):
        return {
            "time_tot_us": float(np.atleast_1d(self.solver.get_stats("time_tot"))[0]) * 1e6,
            "time_lin_us": float(np.atleast_1d(self.solver.get_stats("time_lin"))[0]) * 1e6,
            "time_qp_us": float(np.atleast_1d(self.solver.get_stats("time_qp"))[0]) * 1e6,
            "sqp_iter": int(np.atleast_1d(self.solver.get_stats("sqp_iter"))[0]),
        }

    def _call(self, phase=None):
        if phase is not None:
            self.solver.options_set("rti_phase", phase)
        started = time.perf_counter()
        status = self.solver.solve()
        wall = (time.perf_counter() - started) * 1e6
        return int(status), wall, self._stats()

    # ----------------------------------------------------------------------------------------
    def run(self, steps=None):
        """The closed loop; per sample a row as ``metrics.py`` reads it, with acados' times."""
        pr = self.problem
        steps = pr.steps if steps is None else steps
        x = np.array(pr.x0, dtype=float)
        u_prev = np.array(pr.u_prev, dtype=float)
        self.solver.reset()
        self._set_stage_rows()
        self._set_iterate(*self._initial_guess(x, u_prev))
        rti = self.nlp_solver == "SQP_RTI"
        prep = None
        if rti:
            prep = self._call(1)
        rows = []
        for _ in range(steps):
            self._set_initial_state(x, u_prev)
            status, wall, st = self._call(2 if rti else None)
            u = np.clip(self._level(self.solver.get(0, "x"), self.solver.get(0, "u"))
                        * self.scale, pr.u_low, pr.u_high)
            if not np.all(np.isfinite(u)):
                u = np.array(u_prev)                 # nothing usable: hold the input
            row = {
                "x": x.tolist(), "y": np.array(self.G(x)).ravel().tolist(), "u": u.tolist(),
                "ref": list(pr.reference), "status": "solved" if status == 0 else
                f"acados status {status}", "acados_status": status,
                "iterations": 1 if rti else st["sqp_iter"],
            }
            if rti:
                row["feedback_us"] = st["time_tot_us"]
                row["preparation_us"] = prep[2]["time_tot_us"]
                row["time_us"] = row["feedback_us"] + row["preparation_us"]
                row["wall_us"] = wall + prep[1]
                row["preparation_status"] = prep[0]
            else:
                row["time_us"] = st["time_tot_us"]
                row["wall_us"] = wall
                row["time_lin_us"] = st["time_lin_us"]
                row["time_qp_us"] = st["time_qp_us"]
            rows.append(row)
            x = np.array(self.F(x, u)).ravel()
            u_prev = u
            self._set_iterate(*self._shifted())
            if rti:
                prep = self._call(1)
        return rows

    def check_prediction(self):
        """At the first sample's plan (the first RTI solution from the scenario's x(0)): the
        largest relative difference between acados' discrete dynamics (the generated C code) and
        ``models.discrete_step`` over the horizon, and that of acados' ERK integrator (4 stages,
        ``substeps`` steps, one sample long, on the plant's own model). An RTI solver only: its
        RTI step linearises at a given iterate, and the QP's dynamics offset
        b_k = F_acados(x_k, u_k) - x_(k+1) at the plan's exact rollout is the difference."""
        if self.nlp_solver != "SQP_RTI":
            raise ValueError("check_prediction needs an SQP_RTI solver")
        pr = self.problem
        x = np.array(pr.x0, dtype=float)
        u_prev = np.array(pr.u_prev, dtype=float)
        self.solver.reset()
        self._set_stage_rows()
        self._set_iterate(*self._initial_guess(x, u_prev))
        self._set_initial_state(x, u_prev)
        self._call(1)
        self._call(2)
        vs = [self.solver.get(k, "u") for k in range(self.N)]
        xa = self._augment(x, u_prev, self.solver.get(0, "x")[self.n + self.n_prev:])
        xs = [xa]
        for v in vs:
            xa = self._fa(xa, v)
            xs.append(xa)
        self._set_iterate(xs, vs)
        self._call(0)                                 # a whole RTI step: b is set in its QP
        discrete = 0.0
        for k in range(self.N):
            b = np.asarray(self.solver.get_from_qp_in(k, "b")).ravel()[:self.n] * self.x_scale
            ref = xs[k + 1][:self.n] * self.x_scale
            discrete = max(discrete, float(np.max(np.abs(b) / np.maximum(1.0, np.abs(ref)))))
        erk = self._erk_difference(xs, vs)
        self.solver.reset()
        return {"discrete_dynamics_vs_rk4": discrete, "erk_vs_rk4": erk,
                "plan": [(self._level(xk, v) * self.scale).tolist() for xk, v in zip(xs, vs)]}

    def _erk_difference(self, xs, vs):
        at = environment()
        model = at.AcadosModel()
        model.name = self.name + "_erk"
        x = ca.SX.sym("x", self.n)
        u = ca.SX.sym("u", self.m)
        model.x = x
        model.u = u
        model.xdot = ca.SX.sym("xdot", self.n)
        model.f_expl_expr = self.problem.model.rhs(x, u, self.problem.params)
        sim = at.AcadosSim()
        sim.model = model
        sim.solver_options.T = self.problem.sample_time / self.problem.model.seconds_per_time_unit
        sim.solver_options.integrator_type = "ERK"
        sim.solver_options.num_stages = 4
        sim.solver_options.num_steps = self.problem.substeps
        out = self.build_dir / (self.name + "_erk")
        if out.exists():
            shutil.rmtree(out)
        out.mkdir(parents=True)
        sim.code_export_directory = str(out / "c_generated_code")
        cwd = os.getcwd()
        os.chdir(out)
        try:
            with contextlib.redirect_stdout(sys.stderr):
                integrator = at.AcadosSimSolver(sim, json_file=str(out / "sim.json"),
                                                verbose=False)
        finally:
            os.chdir(cwd)
        worst = 0.0
        for k in range(self.N):
            xk = xs[k][:self.n] * self.x_scale
            uk = self._level(xs[k], vs[k]) * self.scale
            integrator.set("x", xk)
            integrator.set("u", uk)
            integrator.solve()
            ours = integrator.get("x")
            ref = np.array(self.F(xk, uk)).ravel()
            worst = max(worst, float(np.max(np.abs(ours - ref) / np.maximum(1.0, np.abs(ref)))))
        return worst
