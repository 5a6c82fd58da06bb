"""CasADi peers: the problem of ``problem.py`` transcribed by single or multiple shooting and
solved by IPOPT or CasADi's ``sqpmethod``, in the same closed loop as strata's.

Every NLP is built once per problem (outside the timed loop); per closed-loop step only the
solver call is timed. The closed loop is strata's (``crates/strata/src/sim/runner.rs``): at
sample k the controller sees the exact state of the plant (the plant is the controller's own
RK4 model: no mismatch, no noise), returns u(k), and the plant advances with u(k) held.

Warm start, as strata's NMPC (``crates/strata/src/predict/receding.rs``): at the first sample
every move is u(-1) clipped to the input bounds; afterwards the previous solution shifted by one
sample, the last move repeated (multiple shooting: the states shifted too, the last one
simulated one sample further with the held input; the slacks kept). Only the primal point is
warm-started (IPOPT's default, ``warm_start_init_point = no``).

Decision variables are the input levels of the Nu moves divided by strata's input scales (the
width of each input's bounds), the conditioning strata's SQP uses; multiple shooting adds the
states divided by max(1, |x(0)|). Neither changes the optimum.
"""

import math
import time

import casadi as ca
import numpy as np

from models import discrete_step

IPOPT_OPTIONS = {
    "ipopt.hessian_approximation": "exact",
    "ipopt.tol": 1e-8,
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
}

SQP_OPTIONS = {
    "qpsol": "qrqp",
    "qpsol_options": {"print_iter": False, "print_header": False, "print_info": False,
                      "error_on_fail": False},
    "hessian_approximation": "exact",
    "tol_pr": 1e-8,
    "tol_du": 1e-8,
    "print_header": False,
    "print_iteration": False,
    "print_status": False,
    "print_time": False,
    "error_on_fail": False,
}

# IPOPT return statuses: success, and success at the "acceptable" tolerances (counted apart).
SOLVED = "Solve_Succeeded"
ACCEPTABLE = "Solved_To_Acceptable_Level"

# strata's Hessian regularisation (NmpcSettings::hessian_regularisation): added to the diagonal
# of the move block, relative to its largest entry; used by the Gauss-Newton variant only.
GAUSS_NEWTON_REGULARISATION = 1e-9

PEERS = {
    # key: (transcription, solver, Hessian, label)
    "casadi_ss_ipopt": ("single", "ipopt", "exact", "CasADi SS + IPOPT"),
    "casadi_ms_ipopt": ("multiple", "ipopt", "exact", "CasADi MS + IPOPT"),
    "casadi_ss_sqp": ("single", "sqpmethod", "exact", "CasADi SS + sqpmethod"),
    "casadi_ss_sqp_gn": ("single", "sqpmethod", "gauss_newton", "CasADi SS + sqpmethod, GN"),
}


class ShootingController:
    """One transcription of a :class:`problem.Problem`, its solver built once."""

    def __init__(self, problem, transcription, solver, hessian="exact"):
        if transcription not in ("single", "multiple") or hessian not in ("exact", "gauss_newton"):
            raise ValueError((transcription, hessian))
        if hessian == "gauss_newton" and (transcription, solver) != ("single", "sqpmethod"):
            raise ValueError("the Gauss-Newton Hessian is built for single shooting + sqpmethod")
        self.problem = problem
        self.transcription = transcription
        self.solver_name = solver
        self.hessian = hessian
        model = problem.model
        self.n, self.m, self.p = len(model.states), len(model.inputs), len(model.outputs)
        self.F, self.G = discrete_step(model, problem.params, problem.sample_time, problem.substeps)
        self.u_scale = np.array(problem.input_scales, dtype=float)
        self.x_scale = np.maximum(1.0, np.abs(np.array(problem.x0, dtype=float)))
        self.soft = [b for b in problem.output_bounds if b.soft]
        self.tracked = [i for i, w in enumerate(problem.reference) if w is not None]
        self._build()

    # ----------------------------------------------------------------------------------------
    # The NLP
    def _build(self):
        pr, n, m = self.problem, self.n, self.m
        n1, n2, nu = pr.n1, pr.n2, pr.nu
        us = ca.DM(self.u_scale)
        xs = ca.DM(self.x_scale)
        U = ca.SX.sym("U", m, nu)                      # scaled input levels of the Nu moves
        S = ca.SX.sym("S", len(self.soft))             # one slack per soft-bounded output
        x0 = ca.SX.sym("x0", n)
        u_prev = ca.SX.sym("u_prev", m)
        w = ca.SX.sym("w", self.p)
        X = ca.SX.sym("X", n, n2) if self.transcription == "multiple" else None

        def u_at(k):                                   # the input held after Nu moves
            return U[:, min(k, nu - 1)] * us

        g, lbg, ubg = [], [], []
        ys = []
        x = x0
        for k in range(n2):
            x_next = self.F(x, u_at(k))
            if X is not None:                          # continuity of multiple shooting
                g.append((x_next - X[:, k] * xs) / xs)
                lbg += [0.0] * n
                ubg += [0.0] * n
                x = X[:, k] * xs
            else:
                x = x_next
            ys.append(self.G(x))                       # ys[k-1] = y(t+k|t)

        # The cost as least squares r'r plus the slacks' linear terms.
        residuals = []
        for k in range(n1, n2 + 1):
            for i in self.tracked:
                residuals.append(math.sqrt(pr.gamma[i]) * (w[i] - ys[k - 1][i]))
        for k in range(nu):                            # beyond Nu the moves are zero
            before = u_prev if k == 0 else u_at(k - 1)
            du = u_at(k) - before
            for l in range(m):
                if pr.lam[l] > 0.0:
                    residuals.append(math.sqrt(pr.lam[l]) * du[l])
        for j, b in enumerate(self.soft):
            residuals.append(math.sqrt(b.quadratic) * S[j])
        r = ca.vertcat(*residuals)
        cost = ca.dot(r, r)
        for j, b in enumerate(self.soft):
            cost += b.linear * S[j]

        for b in pr.output_bounds:
            j = self.soft.index(b) if b.soft else None
            for k in range(n1, n2 + 1):
                y = ys[k - 1][b.index]
                if j is None:
                    g.append(y)
                    lbg.append(b.low)
                    ubg.append(b.high)
                else:
                    if math.isfinite(b.low):
                        g.append(y + S[j])
                        lbg.append(b.low)
                        ubg.append(math.inf)
                    if math.isfinite(b.high):
                        g.append(y - S[j])
                        lbg.append(-math.inf)
                        ubg.append(b.high)

        z = [ca.vec(U), S]
        if X is not None:
            z.append(ca.vec(X))
        z = ca.vertcat(*z)
        nlp = {"x": z, "f": cost, "g": ca.vertcat(*g) if g else ca.SX(0, 1),
               "p": ca.vertcat(x0, u_prev, w)}
        name = f"{self.transcription}_{self.solver_name}_{self.hessian}"
        options = dict(IPOPT_OPTIONS if self.solver_name == "ipopt" else SQP_OPTIONS)
        if self.hessian == "gauss_newton":
            options["hess_lag"] = self._gauss_newton(nlp, r, z, m * nu)
        self.solver = ca.nlpsol(name, self.solver_name, nlp, options)
        self.lbg = np.array(lbg, dtype=float)
        self.ubg = np.array(ubg, dtype=float)
        lbu = np.tile(np.array(pr.u_low) / self.u_scale, nu)
        ubu = np.tile(np.array(pr.u_high) / self.u_scale, nu)
        lbs = np.zeros(len(self.soft))
        ubs = np.full(len(self.soft), math.inf)
        lbx_x = np.full(n * n2 if X is not None else 0, -math.inf)
        self.lbx = np.concatenate([lbu, lbs, lbx_x])
        self.ubx = np.concatenate([ubu, ubs, -lbx_x])
        self.nz = z.shape[0]

    @staticmethod
    def _gauss_newton(nlp, r, z, moves):
        """The Gauss-Newton Hessian 2 J'J of the cost r'r (J = dr/dz), what strata's SQP uses,
        with strata's regularisation of the move block; the constraints' curvature is left out
        (strata linearises the output bounds)."""
        jac = ca.jacobian(r, z)
        hess = 2.0 * ca.mtimes(jac.T, jac)
        diag = ca.diag(hess)[:moves]
        shift = GAUSS_NEWTON_REGULARISATION * ca.mmax(diag)
        pattern = ca.DM.zeros(z.shape[0], 1)
        pattern[:moves] = 1.0
        hess = hess + shift * ca.diag(pattern)
        lam_f = ca.SX.sym("lam_f")
        lam_g = ca.SX.sym("lam_g", nlp["g"].shape[0])
        return ca.Function("nlp_hess_l", [z, nlp["p"], lam_f, lam_g], [lam_f * hess],
                           ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])

    # ----------------------------------------------------------------------------------------
    # Warm start
    def _step(self, x, u):
        return np.array(self.F(x, u)).ravel()

    def _output(self, x):
        return np.array(self.G(x)).ravel()

    def _initial_guess(self, x0, u_prev):
        """The first sample: u(-1) clipped to the bounds for every move, its rollout."""
        pr, m, nu = self.problem, self.m, self.problem.nu
        u = np.clip(np.array(u_prev, dtype=float), pr.u_low, pr.u_high)
        levels = np.tile(u / self.u_scale, nu)
        traj = []                                       # the rollout of the guess
        x = np.array(x0, dtype=float)
        for k in range(pr.n2):
            q = min(k, nu - 1)
            x = self._step(x, levels[q * m:(q + 1) * m] * self.u_scale)
            traj.append(x)
        slacks = []
        for b in self.soft:
            worst = 0.0
            for k in range(pr.n1, pr.n2 + 1):
                y = self._output(traj[k - 1])[b.index]
                worst = max(worst, b.low - y, y - b.high)
            slacks.append(worst)
        parts = [levels, np.array(slacks, dtype=float)]     # slacks: the guess's violations
        if self.transcription == "multiple":
            parts.append(np.concatenate([t / self.x_scale for t in traj]))
        return np.concatenate(parts)

    def _shift(self, z):
        """The previous solution shifted by one sample, the last move (and state) repeated."""
        pr, m, n, nu = self.problem, self.m, self.n, self.problem.nu
        levels = z[:m * nu]
        shifted = np.concatenate([levels[m:], levels[-m:]])
        slacks = z[m * nu:m * nu + len(self.soft)]
        parts = [shifted, slacks]
        if self.transcription == "multiple":
            xs = z[m * nu + len(self.soft):].reshape(pr.n2, n)
            last = self._step(xs[-1] * self.x_scale, shifted[-m:] * self.u_scale) / self.x_scale
            parts.append(np.concatenate([xs[1:].ravel(), last]))
        return np.concatenate(parts)

    # ----------------------------------------------------------------------------------------
    # The closed loop
    def run(self, steps=None):
        """The closed loop of the problem (``steps`` samples, default the scenario's)."""
        pr = self.problem
        steps = pr.steps if steps is None else steps
        x = np.array(pr.x0, dtype=float)
        u_prev = np.array(pr.u_prev, dtype=float)
        w = np.array([r if r is not None else 0.0 for r in pr.reference], dtype=float)
        z = None
        rows = []
        for _ in range(steps):
            guess = self._initial_guess(x, u_prev) if z is None else self._shift(z)
            param = np.concatenate([x, u_prev, w])
            started = time.perf_counter()
            sol = self.solver(x0=guess, p=param, lbx=self.lbx, ubx=self.ubx,
                              lbg=self.lbg, ubg=self.ubg)
            elapsed = time.perf_counter() - started
            stats = self.solver.stats()
            z_new = np.array(sol["x"]).ravel()
            status = stats.get("return_status", "unknown")
            if np.all(np.isfinite(z_new)):
                z = z_new
            else:                                       # keep the shifted plan, as strata does
                z = guess
                status = f"{status} (non-finite: shifted plan applied)"
            u = np.clip(z[:self.m] * self.u_scale, pr.u_low, pr.u_high)
            rows.append({
                "x": x.tolist(), "y": self._output(x).tolist(), "u": u.tolist(),
                "ref": list(pr.reference), "status": status,
                "iterations": int(stats.get("iter_count", -1)),
                "time_us": elapsed * 1e6,
            })
            x = self._step(x, u)
            u_prev = u
        return rows


def plant_replay(problem, inputs):
    """The states of the RK4 plant driven by ``inputs`` from the scenario's x(0)."""
    F, _ = discrete_step(problem.model, problem.params, problem.sample_time, problem.substeps)
    x = np.array(problem.x0, dtype=float)
    states = [x]
    for u in inputs[:-1]:
        x = np.array(F(x, np.array(u, dtype=float))).ravel()
        states.append(x)
    return np.array(states)
