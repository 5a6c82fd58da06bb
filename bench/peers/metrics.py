"""Closed-loop measures, computed alike for every tool's trajectory.

A trajectory is a list of rows, one per sample k: ``y`` (the measured outputs y(k)), ``u`` (the
input applied at k), ``ref`` (the references w(k), None where an output has none), ``status``,
``iterations`` and ``time_us`` (the controller's time of the step).
"""

import math

# The operating point's dilution rate, 1/h: the branch rule of
# crates/strata/src/catalogue/nmpc_study.rs (fn branch).
OPERATING_DILUTION = 14.19


def closed_loop_cost(rows, gamma, lam, initial_input):
    """``strata compare``'s cost, ``RunComparison::of`` in crates/strata/src/sim/comparison.rs:

        sum_k sum_i gamma_i (w_i(k) - y_i(k+1))^2  +  sum_k sum_l lambda_l (u_l(k) - u_l(k-1))^2

    over the samples k of the run; the output term of the last sample is left out (it has no
    k+1), outputs without a reference are left out, and u(-1) is the scenario's initial input.
    The weights are the first (strata NMPC) scenario's."""
    cost = 0.0
    previous = list(initial_input)
    for k, row in enumerate(rows):
        if k + 1 < len(rows):
            following = rows[k + 1]["y"]
            for i, w in enumerate(row["ref"]):
                if w is not None and math.isfinite(w):
                    e = w - following[i]
                    cost += gamma[i] * e * e
        for l, (u, before) in enumerate(zip(row["u"], previous)):
            du = u - before
            cost += lam[l] * du * du
        previous = list(row["u"])
    return cost


def percentile(values, q):
    """strata's percentile (``sim/comparison.rs``): the sorted value at round((n-1)·q)."""
    if not values:
        return math.nan
    ordered = sorted(values)
    at = int(math.floor((len(ordered) - 1) * q + 0.5))
    return ordered[min(at, len(ordered) - 1)]


def branch(rows):
    """Which local minimum a CSTR run took (nmpc_study.rs, fn branch): the final dilution rate
    against the operating point's 14.19 1/h."""
    dilution = rows[-1]["u"][0] if rows else math.nan
    name = "raises the feed" if dilution > OPERATING_DILUTION else \
        "drops V/V_R towards its lower bound"
    return name, dilution


def final_error(rows):
    """Largest |w_i - y_i| at the last sample over the outputs with a reference."""
    last = rows[-1]
    errors = [abs(w - y) for w, y in zip(last["ref"], last["y"]) if w is not None]
    return max(errors) if errors else math.nan


def step_times(repetitions):
    """Per-step times over repetitions of one closed loop: the median over the repetitions of
    each step (the steps are the same problems in every repetition)."""
    steps = len(repetitions[0])
    out = []
    for k in range(steps):
        samples = sorted(rep[k] for rep in repetitions)
        mid = len(samples) // 2
        out.append(samples[mid] if len(samples) % 2 else 0.5 * (samples[mid - 1] + samples[mid]))
    return out
