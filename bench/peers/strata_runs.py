"""strata's own runs: `strata run SCENARIO --out DIR`, its trajectory.csv read back, the EPSAC
and PANOC variants of a scenario written as text copies, and `strata compare` for the cost
check."""

import csv
import json
import re
import subprocess
from pathlib import Path


class NotRun(Exception):
    """strata refused the scenario (exit status 2); the message is strata's."""


def run(binary, scenario, out_dir):
    """Runs one scenario; returns (rows, summary). Raises NotRun when strata refuses it."""
    out_dir = Path(out_dir)
    proc = subprocess.run([str(binary), "run", str(scenario), "--out", str(out_dir)],
                          capture_output=True, text=True)
    if proc.returncode == 2:
        raise NotRun(proc.stderr.strip() or proc.stdout.strip())
    if proc.returncode not in (0,):
        raise RuntimeError(f"strata run {scenario} exited with {proc.returncode}:\n{proc.stderr}")
    rows = read_trajectory(out_dir / "trajectory.csv")
    summary = json.loads((out_dir / "summary.json").read_text())
    return rows, summary


def read_trajectory(path):
    """trajectory.csv as rows (see metrics.py); every number is printed round-trip exact."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        fields = reader.fieldnames
        outputs = [c[2:] for c in fields if c.startswith("y.")]
        inputs = [c[2:] for c in fields if c.startswith("u.")]
        states = [c[2:] for c in fields if c.startswith("x.")]
        rows = []
        prepared = "preparation_us" in fields
        for r in reader:
            row = {
                "x": [float(r["x." + n]) for n in states],
                "y": [float(r["y." + n]) for n in outputs],
                "u": [float(r["u." + n]) for n in inputs],
                "ref": [float(r["ref." + n]) if r["ref." + n] != "" else None for n in outputs],
                "status": r["status"],
                "iterations": int(float(r["iterations"])),
                "time_us": float(r["compute_us"]),
            }
            # A controller with a preparation phase (NMPC's real-time iteration): the feedback
            # and the preparation of each step, as acados' RTI reports them.
            if prepared and r["preparation_us"] != "":
                row["feedback_us"] = float(r["feedback_us"])
                row["preparation_us"] = float(r["preparation_us"])
            rows.append(row)
    return rows


def _controller_section(text):
    """(start, end) of the [controller] table's own lines (up to the next table header)."""
    m = re.search(r"(?m)^\[controller\]\s*$", text)
    if not m:
        raise ValueError("no [controller] section")
    nxt = re.search(r"(?m)^\[", text[m.end():])
    return m.end(), (m.end() + nxt.start()) if nxt else len(text)


def epsac_variant(text):
    """The same scenario solved by strata's EPSAC: `kind = "nmpc"` of [controller] replaced."""
    start, end = _controller_section(text)
    section = text[start:end]
    new, count = re.subn(r'(?m)^kind\s*=\s*"nmpc"', 'kind = "epsac"', section, count=1)
    if count != 1:
        raise ValueError('[controller] has no kind = "nmpc"')
    return text[:start] + new + text[end:]


def nmpc_setting_variant(text, setting):
    """`text` with the line `setting` under [controller.nmpc] (the section added when missing)."""
    m = re.search(r"(?m)^\[controller\.nmpc\]\s*$", text)
    if m:
        return text[:m.end()] + "\n" + setting + text[m.end():]
    return text.rstrip("\n") + "\n[controller.nmpc]\n" + setting + "\n"


def panoc_variant(text):
    """The same scenario solved by strata's NMPC with the PANOC backend."""
    return nmpc_setting_variant(text, 'nlp_solver = "panoc"')


def rti_variant(text):
    """The same scenario solved by strata's NMPC as a real-time iteration."""
    return nmpc_setting_variant(text, 'nlp_solver = "rti"')


def with_duration(text, duration):
    """The scenario with another `duration` (seconds), for the quick run."""
    new, count = re.subn(r"(?m)^duration\s*=\s*[0-9.eE+-]+", f"duration = {duration!r}", text,
                         count=1)
    if count != 1:
        raise ValueError("no top-level duration")
    return new


def compare(binary, scenarios, out_dir):
    """`strata compare` of scenario files; returns compare.json's runs."""
    proc = subprocess.run([str(binary), "compare", *map(str, scenarios), "--out", str(out_dir)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"strata compare exited with {proc.returncode}:\n{proc.stderr}")
    return json.loads((Path(out_dir) / "compare.json").read_text())


def short_message(message):
    """strata's refusal without the temporary file's path and the pointer to the docs."""
    message = " ".join(message.split())
    message = re.sub(r"^error: \S+?\.toml: ", "", message)
    return re.sub(r" \(the keys of \[controller\].*\)$", "", message)


def version(binary):
    proc = subprocess.run([str(binary), "--version"], capture_output=True, text=True)
    return proc.stdout.strip() if proc.returncode == 0 else ""
