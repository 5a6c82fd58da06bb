"""The benchmark's Markdown report (the table printed and written to bench/results)."""

import math

import numpy as np


def jsonable(value):
    """json.dumps fallback for NumPy scalars and arrays."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(type(value))


def finite(value):
    """The document with every non-finite number as None (JSON has no NaN)."""
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    if isinstance(value, (float, np.floating)) and not math.isfinite(value):
        return None
    return value


def fmt_time(us):
    if us is None or not math.isfinite(us):
        return "–"
    if us < 1000.0:
        return f"{us:.3g} µs"
    if us < 1e6:
        return f"{us / 1000.0:.3g} ms"
    return f"{us / 1e6:.3g} s"


def fmt_ratio(r):
    if r is None or not math.isfinite(r):
        return "–"
    return f"{r:.3g}×"


def fmt_delta(d):
    if d is None or not math.isfinite(d):
        return "–"
    if d == 0.0:
        return "0 %"
    if abs(d) < 0.01:
        return f"{d:+.1e} %"
    return f"{d:+.3g} %"


def _row(t, with_branch):
    if not t["run"]:
        message = " ".join(t["message"].split())
        cells = [t["label"], f"not run: {message}"] + [""] * (8 + with_branch)
        return "| " + " | ".join(cells) + " |"
    cells = [
        t["label"],
        fmt_time(t["median_us"]),
        fmt_time(t["p95_us"]),
        fmt_ratio(t.get("ratio_to_nmpc")),
        fmt_ratio(t.get("ratio_to_epsac")),
        f"{t['cost']:.7g}",
        fmt_delta(t.get("cost_difference_percent")),
        str(t["failed_steps"]),
        str(t["acceptable_steps"]) if t["kind"] in ("casadi", "do-mpc") else "–",
        f"{t['iterations_median']}",
    ]
    if with_branch:
        cells.append(f"{t['branch']} ({t['final_dilution']:.2f} 1/h)")
    return "| " + " | ".join(cells) + " |"


def problem_section(p):
    with_branch = any(t.get("branch") for t in p["tools"])
    head = ["tool", "median", "p95", "× strata NMPC", "× strata EPSAC", "closed-loop cost",
            "Δ cost vs NMPC", "failed steps", "acceptable", "iter. (median)"]
    if with_branch:
        head.append("branch (final V̇/V_R)")
    lines = [f"### {p['title']}", "", f"Scenario `{p['scenario']}`, {p['steps']} samples.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += [_row(t, with_branch) for t in p["tools"]]
    lines.append("")
    checks = p["checks"]
    cost = ", ".join(f"{c['run']} {c['relative_difference']:.1e}" for c in checks["cost_formula"])
    ok = all(c["pass"] for c in checks["cost_formula"])
    lines.append(f"- Cost formula against `strata compare` (relative difference): {cost} "
                 f"({'pass' if ok else 'FAIL'}). strata's NMPC inputs replayed on the Python "
                 f"plant: states within "
                 f"{checks['plant_replay']['max_relative_difference']:.1e} "
                 f"({'pass' if checks['plant_replay']['pass'] else 'FAIL'}).")
    mapping = checks.get("dompc_objective_mapping")
    if mapping:
        lines.append(f"- do-mpc's own NLP objective against its mapping to strata's cost "
                     f"(first 3 steps): {mapping['max_relative_difference']:.1e} relative "
                     f"({'pass' if mapping['pass'] else 'FAIL'}).")
    for t in p["tools"]:
        if not t["run"]:
            continue
        unusual = {s: c for s, c in t["statuses"].items()
                   if s not in ("solved", "Solve_Succeeded")}
        notes = []
        if unusual:
            notes.append("statuses " + ", ".join(f"{s} {c}" for s, c in sorted(unusual.items())))
        if abs(t.get("cost_difference_percent", 0.0)) > 0.1:
            notes.append("cost differs from strata NMPC's by more than 0.1 %")
        if "build_s" in t:
            notes.append(f"NLP built in {t['build_s']:.2f} s (not timed)")
        if "make_step_median_us" in t:
            notes.append(f"`make_step` as a whole: median {fmt_time(t['make_step_median_us'])}; "
                         f"largest T_R slack {t['largest_slack']:.1e}; strata's RK4 plant "
                         f"against do-mpc's CVODES simulator over one sample: "
                         f"{t['cvodes_difference']:.1e} relative")
        notes.append(f"final |w − y| = {t['final_error']:.2e}")
        lines.append(f"- {t['label']}: " + "; ".join(notes) + ".")
    lines.append("")
    return "\n".join(lines)


def markdown(doc):
    m = doc["machine"]
    lines = [
        f"# Peer benchmark: strata against CasADi and do-mpc ({m['date'][:10]}"
        f"{', quick run' if doc['mode'] == 'quick' else ''})",
        "",
        "| machine | |",
        "|---|---|",
        f"| CPU | {m['cpu']} |",
        f"| cores | {m['cores']} |",
        f"| OS | {m['os']} |",
        f"| Python / CasADi / do-mpc | {m['python']} / {m['casadi']} / {m['do_mpc']} |",
        f"| strata | {m['strata']}, commit {m['strata_commit']}; binary "
        f"{m['strata_binary']['path']} (modified {m['strata_binary']['modified']}) |",
        f"| date | {m['date']} |",
        "",
        "Per-step time: strata's `compute_us` (the controller's step), the CasADi peers' "
        "solver call, do-mpc's solver call (inside `make_step`); each step's median over "
        f"{doc['repetitions']} closed loop(s), then the median and 95th percentile over the "
        "steps. Cost: `strata compare`'s closed-loop cost with strata NMPC's weights, on every "
        "tool's trajectory. Failed steps: strata status not `solved`; IPOPT / sqpmethod status "
        "not `Solve_Succeeded` and not `Solved_To_Acceptable_Level` (the latter counted under "
        "\"acceptable\"). How each peer matches strata: `bench/peers/README.md`.",
        "",
    ]
    lines += [problem_section(p) for p in doc["problems"]]
    lines.append(f"Wall clock of the benchmark: {doc['wall_clock_s']:.0f} s.")
    return "\n".join(lines) + "\n"
