"""The acados peer benchmark: strata's NMPC (and EPSAC) against acados SQP and SQP-RTI with
partial and full condensing HPIPM, on the peers' problems, in one run; writes
bench/results/<YYYY-MM-DD>-acados.md and .json (-2, -3, … for a later run of the same day).

Run through ``bench/peers/acados_run`` (it builds strata and the environment first):

    python acados_bench.py --strata PATH/TO/strata --results bench/results [--quick]
"""

import argparse
import datetime
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
import tomllib
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))

import casadi  # noqa: E402
import numpy as np  # noqa: E402

import acados_peer  # noqa: E402
import casadi_peers  # noqa: E402
import metrics  # noqa: E402
import problem as problem_file  # noqa: E402
import report  # noqa: E402
import strata_runs  # noqa: E402

# As bench.py: this script's closed-loop cost of a strata trajectory against strata compare's.
COST_CHECK_TOLERANCE = 1e-9
# acados' discrete dynamics and ERK integrator against the Python RK4 map (relative).
PREDICTION_TOLERANCE = 1e-12

PROBLEMS = [
    {"id": "robot", "title": "Robot 1R-1P (SPEC B.5): N2 = 10, Nu = 2, lambda = 0.01, "
     "Ts = 0.1 s, 100 samples", "nmpc": "scenarios/robot/nmpc_setpoint.toml",
     "epsac": "scenarios/robot/epsac_setpoint.toml", "quick_duration": 2.0, "branch": False},
    {"id": "cstr_n20", "title": "CSTR (SPEC B.6) c_B 1.09 -> 0.8, (a) N2 = 20, Nu = 20, "
     "lambda = 0, Ts = 20 s, 30 samples", "nmpc": "scenarios/cstr/nmpc_setpoint_n20.toml",
     "epsac": None, "quick_duration": 200.0, "branch": True},
    {"id": "cstr_n200", "title": "CSTR (SPEC B.6) c_B 1.09 -> 0.8, (b) N2 = 200, Nu = 3, "
     "lambda = 0, Ts = 20 s, 30 samples", "nmpc": "scenarios/cstr/nmpc_setpoint_n200.toml",
     "epsac": None, "quick_duration": 100.0, "branch": True},
    {"id": "dompc_cstr", "title": "do-mpc's CSTR example, nominal: c_B -> 0.6, N = 20, "
     "t_step = 18 s, 50 samples", "nmpc": "bench/peers/dompc_cstr.toml", "epsac": None,
     "quick_duration": 180.0, "branch": False},
]


def log(message):
    print(message, file=sys.stderr, flush=True)


def machine(strata_binary):
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        cpu = platform.processor()

    def git(*args):
        try:
            return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True,
                                  text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return ""

    try:
        from importlib.metadata import version
        acados_version = version("comma-deps-acados")
    except Exception:                                   # noqa: BLE001
        acados_version = ""
    gcc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout
    dirty = bool(git("--no-optional-locks", "status", "--porcelain", "--untracked-files=no"))
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "os": f"{platform.system()} {platform.release()}, {platform.machine()}",
        "python": platform.python_version(),
        "casadi": casadi.__version__,
        "acados": f"comma-deps-acados {acados_version}",
        "gcc": gcc.splitlines()[0] if gcc else "",
        "strata": strata_runs.version(strata_binary),
        "strata_commit": git("rev-parse", "--short", "HEAD")
        + (" (with uncommitted changes)" if dirty else ""),
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
        "load_average_start": list(os.getloadavg()),
    }


def summarise(tool, rows, repetitions, prob, extra=None):
    """The measures of one closed loop (``rows``: the first repetition; ``repetitions``: the
    per-step time lists, or dicts of lists for several times)."""
    times = metrics.step_times([rep["time_us"] for rep in repetitions])
    failed = sum(1 for r in rows if r["status"] != "solved")
    out = {
        **tool, "run": True, "steps": len(rows),
        "median_us": metrics.percentile(times, 0.5),
        "p90_us": metrics.percentile(times, 0.9),
        "max_us": max(times),
        "cost": metrics.closed_loop_cost(rows, prob.gamma, prob.lam, prob.u_prev),
        "failed_steps": failed,
        "statuses": dict(Counter(r["status"] for r in rows)),
        "iterations_median": metrics.percentile([r["iterations"] for r in rows], 0.5),
        "iterations_max": max(r["iterations"] for r in rows),
        "final_error": metrics.final_error(rows),
        "final_inputs": rows[-1]["u"],
        "step_times_us": times,
        "trajectory": {"y": [r["y"] for r in rows], "u": [r["u"] for r in rows],
                       "status": [r["status"] for r in rows],
                       "iterations": [r["iterations"] for r in rows]},
    }
    for key in ("feedback_us", "preparation_us", "wall_us"):
        if all(key in rep for rep in repetitions):
            per_step = metrics.step_times([rep[key] for rep in repetitions])
            out[key.replace("_us", "_median_us")] = metrics.percentile(per_step, 0.5)
            out[key.replace("_us", "_p90_us")] = metrics.percentile(per_step, 0.9)
            out[key.replace("_us", "_max_us")] = max(per_step)
            out[key.replace("_us", "_step_times_us")] = per_step
    out["repetitions_us"] = [rep["time_us"] for rep in repetitions]
    if extra:
        out.update(extra)
    return out


def columns(rows):
    keys = ("time_us", "feedback_us", "preparation_us", "wall_us")
    return {k: [r[k] for r in rows] for k in keys if rows and k in rows[0]}


def run_problem(spec, binary, work, quick, repetitions, build_dir, levenberg_marquardt):
    log(f"== {spec['id']}")
    work = work / spec["id"]
    work.mkdir(parents=True)
    text = (ROOT / spec["nmpc"]).read_text()
    epsac_text = (ROOT / spec["epsac"]).read_text() if spec["epsac"] else \
        strata_runs.epsac_variant(text)
    if quick:
        text = strata_runs.with_duration(text, spec["quick_duration"])
        epsac_text = strata_runs.with_duration(epsac_text, spec["quick_duration"])
    tolerance, max_iterations = acados_peer.solver_settings(tomllib.loads(text))
    files = {"nmpc": work / "nmpc.toml", "nmpc_kkt": work / "nmpc_kkt.toml",
             "epsac": work / "epsac.toml", "rti": work / "rti.toml"}
    files["nmpc"].write_text(text)
    # The SQP with acados' own stopping test beside its step test: the KKT residual at the
    # SQP's tolerance, evaluated before the QP as acados evaluates it.
    files["nmpc_kkt"].write_text(
        strata_runs.nmpc_setting_variant(text, f"kkt_tolerance = {tolerance!r}"))
    files["epsac"].write_text(epsac_text)
    files["rti"].write_text(strata_runs.rti_variant(text))
    prob = problem_file.load(files["nmpc"])
    result = {"id": spec["id"], "title": spec["title"], "scenario": spec["nmpc"],
              "steps": prob.steps, "n2": prob.n2, "nu": prob.nu,
              "tolerance": tolerance, "max_iterations": max_iterations,
              "tools": [], "checks": {}}

    strata_rows = {}
    for key, label in (("nmpc", "strata NMPC (SQP)"),
                       ("nmpc_kkt", "strata NMPC (SQP, KKT test)"),
                       ("rti", "strata NMPC (RTI)"), ("epsac", "strata EPSAC")):
        reps, rows = [], None
        for r in range(repetitions):
            log(f"   strata {key} ({r + 1}/{repetitions})")
            rows_r, _ = strata_runs.run(binary, files[key], work / f"{key}_{r}")
            rows = rows or rows_r
            reps.append(columns(rows_r))
        strata_rows[key] = rows
        result["tools"].append(summarise({"key": f"strata_{key}", "label": label,
                                          "kind": "strata"}, rows, reps, prob))

    # The cost formula against `strata compare`, as bench.py checks it.
    cmp = strata_runs.compare(binary, [files["nmpc"], files["epsac"]], work / "compare")
    checks = []
    for key, run in zip(("nmpc", "epsac"), cmp["runs"]):
        ours = metrics.closed_loop_cost(strata_rows[key], prob.gamma, prob.lam, prob.u_prev)
        rel = abs(ours - run["cost"]) / max(abs(run["cost"]), 1e-300)
        checks.append({"run": key, "python": ours, "strata_compare": run["cost"],
                       "relative_difference": rel, "pass": rel <= COST_CHECK_TOLERANCE})
    result["checks"]["cost_formula"] = checks

    for key, (nlp, qp, label) in acados_peer.VARIANTS.items():
        log(f"   {label}: generating and compiling")
        started = time.perf_counter()
        controller = acados_peer.AcadosController(
            prob, nlp, qp, build_dir, tolerance, max_iterations,
            name=f"{spec['id']}_{key.split('_', 1)[1]}",
            levenberg_marquardt=levenberg_marquardt)
        build_s = time.perf_counter() - started
        if key == "acados_rti_pcond":
            pred = controller.check_prediction()
            result["checks"]["prediction"] = {
                **pred, "pass": max(pred["discrete_dynamics_vs_rk4"], pred["erk_vs_rk4"])
                <= PREDICTION_TOLERANCE}
        reps, rows = [], None
        for r in range(repetitions):
            log(f"   {label} ({r + 1}/{repetitions})")
            rows_r = controller.run()
            rows = rows or rows_r
            reps.append(columns(rows_r))
        result["tools"].append(summarise(
            {"key": key, "label": label, "kind": "acados", "nlp_solver": nlp, "qp_solver": qp},
            rows, reps, prob, {"build_s": build_s}))
        del controller

    # The same problem by the CasADi peer that runs strata's algorithm (single shooting,
    # Gauss-Newton SQP): its closed-loop cost is the reference the acados SQP must meet.
    log("   CasADi SS + sqpmethod, GN")
    controller = casadi_peers.ShootingController(prob, "single", "sqpmethod", "gauss_newton")
    rows = controller.run()
    for r in rows:
        if r["status"] == casadi_peers.SOLVED:
            r["status"] = "solved"
    result["tools"].append(summarise({"key": "casadi_ss_sqp_gn", "label":
                                      "CasADi SS + sqpmethod, GN (1 closed loop)",
                                      "kind": "casadi"}, rows, [columns(rows)], prob))

    by_key = {t["key"]: t for t in result["tools"]}
    nmpc = by_key["strata_nmpc"]
    sqp = by_key["acados_sqp_pcond"]
    for t in result["tools"]:
        t["strata_speedup"] = t["median_us"] / nmpc["median_us"]
        t["cost_difference_percent"] = 100.0 * (t["cost"] - nmpc["cost"]) / nmpc["cost"]
        t["cost_difference_to_acados_sqp_percent"] = \
            100.0 * (t["cost"] - sqp["cost"]) / sqp["cost"]
    if spec["branch"]:
        for t in result["tools"]:
            t["branch"], t["final_dilution"] = metrics.branch(
                [{"u": t["final_inputs"]}])
    return result


def problem_section(p):
    fmt, ratio, delta = report.fmt_time, report.fmt_ratio, report.fmt_delta
    lines = [f"### {p['title']}", "",
             f"Scenario `{p['scenario']}`, {p['steps']} samples; SQP tolerance "
             f"{p['tolerance']:g}, at most {p['max_iterations']} iterations.", "",
             "| tool | median | p90 | max | feedback (median / p90 / max) | × strata NMPC "
             "| closed-loop cost | Δ cost vs strata NMPC | Δ cost vs acados SQP | failed steps "
             "| iter. (median / max) |" + (" branch (final V̇/V_R) |" if "branch" in
                                           p["tools"][0] else ""),
             "|---|---|---|---|---|---|---|---|---|---|---|" + ("---|" if "branch" in
                                                              p["tools"][0] else "")]
    for t in p["tools"]:
        feedback = "–"
        if "feedback_median_us" in t:
            feedback = (f"{fmt(t['feedback_median_us'])} / {fmt(t['feedback_p90_us'])} / "
                        f"{fmt(t['feedback_max_us'])}")
        cells = [t["label"], fmt(t["median_us"]), fmt(t["p90_us"]), fmt(t["max_us"]),
                 feedback, ratio(t["strata_speedup"]), f"{t['cost']:.7g}",
                 delta(t["cost_difference_percent"]),
                 delta(t["cost_difference_to_acados_sqp_percent"]), str(t["failed_steps"]),
                 f"{t['iterations_median']:g} / {t['iterations_max']:g}"]
        if "branch" in t:
            cells.append(f"{t['branch']} ({t['final_dilution']:.2f} 1/h)")
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    c = p["checks"]
    lines.append("- Cost formula against `strata compare`: " + ", ".join(
        f"{x['run']} {x['relative_difference']:.1e}" for x in c["cost_formula"])
        + (" (pass)." if all(x["pass"] for x in c["cost_formula"]) else " (FAIL)."))
    pred = c["prediction"]
    lines.append(f"- Prediction at the first plan against `models.discrete_step` (RK4, "
                 f"relative): acados' discrete dynamics {pred['discrete_dynamics_vs_rk4']:.1e}, "
                 f"acados' ERK (4 stages, substeps steps) {pred['erk_vs_rk4']:.1e} "
                 f"({'pass' if pred['pass'] else 'FAIL'}).")
    for t in p["tools"]:
        notes = []
        unusual = {s: n for s, n in t["statuses"].items() if s != "solved"}
        if unusual:
            notes.append("statuses " + ", ".join(f"{s} {n}" for s, n in sorted(unusual.items())))
        if "wall_median_us" in t:
            notes.append(f"Python's clock around the solver call(s): median "
                         f"{fmt(t['wall_median_us'])}")
        if "preparation_median_us" in t:
            notes.append(f"preparation median {fmt(t['preparation_median_us'])}")
        if "build_s" in t:
            notes.append(f"generated and compiled in {t['build_s']:.0f} s (not timed)")
        notes.append(f"final |w − y| = {t['final_error']:.2e}")
        lines.append(f"- {t['label']}: " + "; ".join(notes) + ".")
    lines.append("")
    return "\n".join(lines)


def markdown(doc):
    m = doc["machine"]
    la = m["load_average_start"]
    lb = doc["load_average_end"]
    lines = [
        f"# Peer benchmark: strata against acados ({m['date'][:10]}"
        f"{', quick run' if doc['mode'] == 'quick' else ''})", "",
        "| machine | |", "|---|---|",
        f"| CPU | {m['cpu']} |", f"| cores | {m['cores']} |", f"| OS | {m['os']} |",
        f"| load average (1, 5, 15 min) | start {la[0]:.2f}, {la[1]:.2f}, {la[2]:.2f}; end "
        f"{lb[0]:.2f}, {lb[1]:.2f}, {lb[2]:.2f} |",
        f"| Python / CasADi / acados | {m['python']} / {m['casadi']} / {m['acados']} |",
        f"| C compiler | {m['gcc']}, generated code -O2 |",
        f"| strata | {m['strata']}, commit {m['strata_commit']} |",
        f"| date | {m['date']} |", "",
        "Per-step time: strata's `compute_us`; acados' own `time_tot` of the solver call (SQP), "
        "of the preparation before the sample plus the feedback at it (RTI), the feedback "
        f"column is RTI's feedback phase alone; each step's median over {doc['repetitions']} "
        "closed loop(s), then the median, 90th percentile and maximum over the steps. Cost: "
        "`strata compare`'s closed-loop cost with strata NMPC's weights. Failed steps: strata "
        "status not `solved`, acados status not 0. acados: Gauss–Newton Hessian, HPIPM, "
        f"Levenberg–Marquardt term {doc['levenberg_marquardt']:g}, full steps; how the problem "
        "is mapped: `bench/peers/README.md`.", "",
    ]
    lines += [problem_section(p) for p in doc["problems"]]
    lines.append(f"Wall clock of the benchmark: {doc['wall_clock_s']:.0f} s.")
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strata", required=True, help="the strata binary")
    parser.add_argument("--results", default=str(ROOT / "bench" / "results"))
    parser.add_argument("--build", default=str(ROOT / "target" / "acados-build"),
                        help="where the generated solvers are built")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke test: a few samples per problem, one repetition")
    parser.add_argument("--repetitions", type=int, default=None,
                        help="closed loops per tool (default 3, --quick 1)")
    parser.add_argument("--only", default=None, help="comma-separated problem ids")
    args = parser.parse_args()
    repetitions = args.repetitions or (1 if args.quick else 3)
    binary = Path(args.strata).resolve()
    started = time.perf_counter()
    doc = {"machine": machine(binary), "mode": "quick" if args.quick else "full",
           "repetitions": repetitions,
           "levenberg_marquardt": acados_peer.LEVENBERG_MARQUARDT, "problems": []}
    specs = [s for s in PROBLEMS if not args.only or s["id"] in args.only.split(",")]
    with tempfile.TemporaryDirectory(prefix="strata-acados-") as tmp:
        for spec in specs:
            doc["problems"].append(run_problem(spec, binary, Path(tmp), args.quick,
                                               repetitions, Path(args.build),
                                               acados_peer.LEVENBERG_MARQUARDT))
    doc["wall_clock_s"] = time.perf_counter() - started
    doc["load_average_end"] = list(os.getloadavg())
    results = Path(args.results)
    results.mkdir(parents=True, exist_ok=True)
    stem = datetime.date.today().isoformat() + "-acados" + ("-quick" if args.quick else "")
    # A second run on the same day keeps the first: -2, -3, … (the results are the record).
    base, run = stem, 1
    while (results / f"{stem}.md").exists() or (results / f"{stem}.json").exists():
        run += 1
        stem = f"{base}-{run}"

    text = markdown(doc)
    (results / f"{stem}.json").write_text(
        json.dumps(report.finite(doc), indent=1, default=report.jsonable, allow_nan=False)
        + "\n")
    (results / f"{stem}.md").write_text(text)
    print(text)
    log(f"wrote {results / (stem + '.md')} and .json ({doc['wall_clock_s']:.0f} s)")
    failures = []
    for p in doc["problems"]:
        for c in p["checks"]["cost_formula"]:
            if not c["pass"]:
                failures.append(f"{p['id']}: cost of strata's {c['run']} run {c['python']!r} "
                                f"here, {c['strata_compare']!r} by strata compare")
        if not p["checks"]["prediction"]["pass"]:
            failures.append(f"{p['id']}: acados' prediction differs from the RK4 map by "
                            f"more than {PREDICTION_TOLERANCE:g}")
    if failures:
        log("CHECK FAILED:\n  " + "\n  ".join(failures))
        sys.exit(1)


if __name__ == "__main__":
    main()
