"""The peer benchmark: strata's NMPC, EPSAC and PANOC runs against CasADi (+ IPOPT, sqpmethod)
and do-mpc on the same closed-loop problems; writes bench/results/<date>.md and .json.

Run through ``bench/peers/run`` (it builds strata and the Python environment first):

    python bench.py --strata PATH/TO/strata --results bench/results [--quick]
"""

import argparse
import dataclasses
import datetime
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
import warnings
from collections import Counter
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))

with warnings.catch_warnings():
    # do-mpc announces its optional features (ONNX, OPC UA, approximate MPC) on import.
    warnings.simplefilter("ignore")
    import casadi
    import do_mpc

import casadi_peers
import dompc_peer
import metrics
import problem as problem_file
import report
import strata_runs

# Relative agreement required between this script's closed-loop cost of a strata trajectory
# and `strata compare`'s.
COST_CHECK_TOLERANCE = 1e-9
# Largest relative state difference allowed when strata's inputs are replayed on the Python
# plant (the same RK4 model: only rounding may differ).
REPLAY_TOLERANCE = 1e-9

PROBLEMS = [
    {
        "id": "robot",
        "title": "Robot 1R-1P (SPEC B.5): phi -> pi/2, r -> 0.8 from rest at r = 0.5; "
                 "N2 = 10, Nu = 2, lambda = 0.01, Ts = 0.1 s, 100 samples",
        "nmpc": "scenarios/robot/nmpc_setpoint.toml",
        "epsac": "scenarios/robot/epsac_setpoint.toml",
        "quick_duration": 2.0,
        "branch": False,
        "dompc": False,
    },
    {
        "id": "cstr_n20",
        "title": "CSTR (SPEC B.6) c_B 1.09 -> 0.8, (a) N2 = 20, Nu = 20, lambda = 0, "
                 "Ts = 20 s, 30 samples",
        "nmpc": "scenarios/cstr/nmpc_setpoint_n20.toml",
        "epsac": None,
        "quick_duration": 200.0,
        "branch": True,
        "dompc": False,
    },
    {
        "id": "cstr_n200",
        "title": "CSTR (SPEC B.6) c_B 1.09 -> 0.8, (b) N2 = 200, Nu = 3, lambda = 0, "
                 "Ts = 20 s, 30 samples",
        "nmpc": "scenarios/cstr/nmpc_setpoint_n200.toml",
        "epsac": None,
        "quick_duration": 100.0,
        "branch": True,
        "dompc": False,
    },
    {
        "id": "dompc_cstr",
        "title": "do-mpc's CSTR example, nominal (n_robust = 0): c_B -> 0.6, N = 20, "
                 "t_step = 18 s, 50 samples",
        "nmpc": "bench/peers/dompc_cstr.toml",
        "epsac": None,
        "quick_duration": 180.0,
        "branch": False,
        "dompc": True,
    },
]

# Peers left out of a problem, with the reason given in the table.
SKIPPED = {
    ("dompc_cstr", "casadi_ss_sqp"):
        "skipped on this problem: the exact-Hessian SQP fails on CSTR (a) and (b) "
        "(indefinite Hessian, no convexification) and takes seconds per step here",
}

# IPOPT-family success statuses; "acceptable" is counted apart from failures.
SOLVED_STATUSES = {"solved", casadi_peers.SOLVED}
ACCEPTABLE_STATUSES = {casadi_peers.ACCEPTABLE}


def log(message):
    print(message, file=sys.stderr, flush=True)


def machine(strata_binary):
    """CPU, cores, OS, versions, strata's commit and the date."""
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        cpu = platform.processor()
    os_name = platform.platform()
    try:
        for line in Path("/etc/os-release").read_text().splitlines():
            if line.startswith("PRETTY_NAME="):
                os_name = f"{line.split('=', 1)[1].strip(chr(34))} ({platform.system()} " \
                          f"{platform.release()}, {platform.machine()})"
    except OSError:
        pass

    def git(*args):
        try:
            return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True,
                                  text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            return ""

    try:
        built = datetime.datetime.fromtimestamp(strata_binary.stat().st_mtime).astimezone()
        built = built.isoformat(timespec="seconds")
    except OSError:
        built = ""
    commit = git("rev-parse", "--short", "HEAD")
    dirty = bool(git("--no-optional-locks", "status", "--porcelain", "--untracked-files=no"))
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "os": os_name,
        "python": platform.python_version(),
        "casadi": casadi.__version__,
        "do_mpc": do_mpc.__version__,
        "strata": strata_runs.version(strata_binary),
        "strata_commit": commit + (" (with uncommitted changes)" if dirty else ""),
        "strata_binary": {"path": str(strata_binary), "modified": built},
        "date": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
    }


def summarise(tool, rows, repetitions, prob, extra=None):
    """The measures of one tool's closed loop (``rows``: the first repetition)."""
    times = metrics.step_times(repetitions)
    statuses = Counter(r["status"] for r in rows)
    failed = sum(c for s, c in statuses.items()
                 if s not in SOLVED_STATUSES and s not in ACCEPTABLE_STATUSES)
    acceptable = sum(c for s, c in statuses.items() if s in ACCEPTABLE_STATUSES)
    out = {
        **tool,
        "run": True,
        "steps": len(rows),
        "median_us": metrics.percentile(times, 0.5),
        "p95_us": metrics.percentile(times, 0.95),
        "cost": metrics.closed_loop_cost(rows, prob["gamma"], prob["lam"], prob["u_prev"]),
        "failed_steps": failed,
        "acceptable_steps": acceptable,
        "statuses": dict(statuses),
        "iterations_median": metrics.percentile([r["iterations"] for r in rows], 0.5),
        "final_error": metrics.final_error(rows),
        "final_outputs": rows[-1]["y"],
        "final_inputs": rows[-1]["u"],
        "step_times_us": times,
        "repetitions_us": repetitions,
        "trajectory": {
            "y": [r["y"] for r in rows],
            "u": [r["u"] for r in rows],
            "status": [r["status"] for r in rows],
            "iterations": [r["iterations"] for r in rows],
        },
    }
    if prob["branch"]:
        out["branch"], out["final_dilution"] = metrics.branch(rows)
    if extra:
        out.update(extra)
    return out


def not_run(tool, message):
    return {**tool, "run": False, "message": message}


def run_problem(spec, binary, work, quick, repetitions):
    """Every tool on one problem."""
    log(f"== {spec['id']}")
    work = work / spec["id"]
    work.mkdir(parents=True)
    text = (ROOT / spec["nmpc"]).read_text()
    epsac_text = (ROOT / spec["epsac"]).read_text() if spec["epsac"] else \
        strata_runs.epsac_variant(text)
    if quick:
        text = strata_runs.with_duration(text, spec["quick_duration"])
        epsac_text = strata_runs.with_duration(epsac_text, spec["quick_duration"])
    files = {
        "nmpc": work / "nmpc.toml",
        "epsac": work / "epsac.toml",
        "panoc": work / "panoc.toml",
    }
    files["nmpc"].write_text(text)
    files["epsac"].write_text(epsac_text)
    files["panoc"].write_text(strata_runs.panoc_variant(text))

    prob = problem_file.load(files["nmpc"])
    if spec["dompc"]:
        dompc_peer.check_scenario(problem_file.load(ROOT / spec["nmpc"]))
    weights = {"gamma": prob.gamma, "lam": prob.lam, "u_prev": prob.u_prev,
               "branch": spec["branch"]}
    result = {"id": spec["id"], "title": spec["title"], "scenario": spec["nmpc"],
              "steps": prob.steps, "n2": prob.n2, "nu": prob.nu,
              "problem": dataclasses.asdict(prob), "tools": [], "checks": {}}

    # strata: NMPC (SQP), EPSAC, NMPC with the PANOC backend.
    strata_rows = {}
    for key, label in (("nmpc", "strata NMPC (SQP)"), ("epsac", "strata EPSAC"),
                       ("panoc", "strata NMPC (PANOC)")):
        tool = {"key": f"strata_{key}", "label": label, "kind": "strata"}
        reps, rows, summary = [], None, None
        try:
            for r in range(repetitions):
                log(f"   strata {key} ({r + 1}/{repetitions})")
                rows_r, summary_r = strata_runs.run(binary, files[key], work / f"{key}_{r}")
                if rows is None:
                    rows, summary = rows_r, summary_r
                reps.append([row["time_us"] for row in rows_r])
        except strata_runs.NotRun as refused:
            result["tools"].append(not_run(tool, strata_runs.short_message(str(refused))))
            continue
        strata_rows[key] = rows
        result["tools"].append(summarise(tool, rows, reps, weights,
                                         {"controller": summary.get("controller")}))

    # Check 1: this script's cost of strata's own trajectories against `strata compare`.
    compared = [files["nmpc"], files["epsac"]]
    cmp = strata_runs.compare(binary, compared, work / "compare")
    cost_check = []
    for key, run in zip(("nmpc", "epsac"), cmp["runs"]):
        ours = metrics.closed_loop_cost(strata_rows[key], prob.gamma, prob.lam, prob.u_prev)
        theirs = run["cost"]
        rel = abs(ours - theirs) / max(abs(theirs), 1e-300)
        cost_check.append({"run": key, "python": ours, "strata_compare": theirs,
                           "relative_difference": rel, "pass": rel <= COST_CHECK_TOLERANCE})
    result["checks"]["cost_formula"] = cost_check

    # Check 2: strata's NMPC inputs replayed on the Python plant give strata's states.
    states = np.array([r["x"] for r in strata_rows["nmpc"]])
    replay = casadi_peers.plant_replay(prob, [r["u"] for r in strata_rows["nmpc"]])
    replay_error = float(np.max(np.abs(replay - states) / np.maximum(1.0, np.abs(states))))
    result["checks"]["plant_replay"] = {"max_relative_difference": replay_error,
                                        "pass": replay_error <= REPLAY_TOLERANCE}

    # The CasADi peers: every NLP built once, then the timed closed loops.
    for key, (transcription, solver, hessian, label) in casadi_peers.PEERS.items():
        tool = {"key": key, "label": label, "kind": "casadi",
                "transcription": transcription, "solver": solver, "hessian": hessian}
        if (spec["id"], key) in SKIPPED:
            result["tools"].append(not_run(tool, SKIPPED[(spec["id"], key)]))
            continue
        log(f"   {label}: building")
        started = time.perf_counter()
        controller = casadi_peers.ShootingController(prob, transcription, solver, hessian)
        build_s = time.perf_counter() - started
        reps, rows = [], None
        for r in range(repetitions):
            log(f"   {label} ({r + 1}/{repetitions})")
            rows_r = controller.run()
            rows = rows or rows_r
            reps.append([row["time_us"] for row in rows_r])
        result["tools"].append(summarise(tool, rows, reps, weights, {"build_s": build_s}))

    if spec["dompc"]:
        tool = {"key": "dompc", "label": "do-mpc (collocation + IPOPT)", "kind": "do-mpc"}
        reps, make_step, rows = [], [], None
        for r in range(repetitions):
            log(f"   do-mpc ({r + 1}/{repetitions})")
            rows_r = dompc_peer.run(prob.steps)
            rows = rows or rows_r
            reps.append([row["time_us"] for row in rows_r])
            make_step.append([row["make_step_us"] for row in rows_r])
        extra = {"make_step_us": metrics.step_times(make_step),
                 "make_step_median_us": metrics.percentile(metrics.step_times(make_step), 0.5),
                 "cvodes_difference": dompc_peer.cvodes_difference(rows),
                 "largest_slack": max(row["largest_slack"] for row in rows)}
        mapping = dompc_peer.objective_mapping_check()
        result["checks"]["dompc_objective_mapping"] = {
            "max_relative_difference": mapping, "pass": mapping <= COST_CHECK_TOLERANCE}
        result["tools"].append(summarise(tool, rows, reps, weights, extra))

    # Ratios to strata's NMPC and EPSAC.
    by_key = {t["key"]: t for t in result["tools"] if t["run"]}
    nmpc, epsac = by_key.get("strata_nmpc"), by_key.get("strata_epsac")
    for t in result["tools"]:
        if not t["run"]:
            continue
        t["ratio_to_nmpc"] = t["median_us"] / nmpc["median_us"] if nmpc else math.nan
        t["ratio_to_epsac"] = t["median_us"] / epsac["median_us"] if epsac else math.nan
        t["cost_difference_percent"] = \
            100.0 * (t["cost"] - nmpc["cost"]) / nmpc["cost"] if nmpc else math.nan
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--strata", required=True, help="the strata binary")
    parser.add_argument("--results", default=str(ROOT / "bench" / "results"))
    parser.add_argument("--quick", action="store_true",
                        help="a smoke test: a few samples per problem, one repetition")
    parser.add_argument("--repetitions", type=int, default=None,
                        help="closed loops per tool (default 3, --quick 1)")
    args = parser.parse_args()
    repetitions = args.repetitions or (1 if args.quick else 3)
    binary = Path(args.strata).resolve()
    started = time.perf_counter()
    doc = {
        "machine": machine(binary),
        "mode": "quick" if args.quick else "full",
        "repetitions": repetitions,
        "problems": [],
    }
    with tempfile.TemporaryDirectory(prefix="strata-peers-") as tmp:
        for spec in PROBLEMS:
            doc["problems"].append(run_problem(spec, binary, Path(tmp), args.quick, repetitions))
    doc["wall_clock_s"] = time.perf_counter() - started

    results = Path(args.results)
    results.mkdir(parents=True, exist_ok=True)
    stem = datetime.date.today().isoformat() + ("-quick" if args.quick else "")
    markdown = report.markdown(doc)
    (results / f"{stem}.json").write_text(
        json.dumps(report.finite(doc), indent=1, default=report.jsonable, allow_nan=False) + "\n")
    (results / f"{stem}.md").write_text(markdown)
    print(markdown)
    log(f"wrote {results / (stem + '.md')} and {results / (stem + '.json')} "
        f"({doc['wall_clock_s']:.0f} s)")

    failures = []
    for p in doc["problems"]:
        for c in p["checks"]["cost_formula"]:
            if not c["pass"]:
                failures.append(f"{p['id']}: closed-loop cost of strata's {c['run']} run "
                                f"{c['python']!r} here, {c['strata_compare']!r} by strata "
                                f"compare (relative {c['relative_difference']:.2e} > "
                                f"{COST_CHECK_TOLERANCE:g})")
        mapping = p["checks"].get("dompc_objective_mapping")
        if mapping and not mapping["pass"]:
            failures.append(f"{p['id']}: do-mpc's objective differs from its mapping to "
                            f"strata's cost by {mapping['max_relative_difference']:.2e}")
        if not p["checks"]["plant_replay"]["pass"]:
            failures.append(f"{p['id']}: strata's inputs replayed on the Python plant differ "
                            f"from strata's states by "
                            f"{p['checks']['plant_replay']['max_relative_difference']:.2e}")
    if failures:
        log("CHECK FAILED:\n  " + "\n  ".join(failures))
        sys.exit(1)


if __name__ == "__main__":
    main()
