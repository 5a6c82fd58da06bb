"""Run a shipped scenario from Python and look at the result.

    pip install ./python          # once, from the repository root
    python examples/python/quickstart.py [OUT_DIR]

Plots with matplotlib when it is installed; otherwise writes the figure `strata run` draws.
The figure goes to OUT_DIR (created if missing), by default a new temporary folder: never into
the repository or the current folder.
"""

import sys
import tempfile
from pathlib import Path

import strata

ROOT = Path(__file__).resolve().parents[2]
if len(sys.argv) > 1:
    OUT = Path(sys.argv[1])
    OUT.mkdir(parents=True, exist_ok=True)
else:
    OUT = Path(tempfile.mkdtemp(prefix="strata-quickstart-"))

result = strata.run(ROOT / "scenarios" / "two_tank" / "fig06.toml")
print(result)
print("final outputs:", result.summary["final_outputs"])
print("median time per step:", result.summary["compute_time_us"]["median"], "µs")

t = result.trajectory["t"]
try:
    import matplotlib.pyplot as plt
except ImportError:
    (OUT / "quickstart.svg").write_text(result.figure_svg(), encoding="utf-8")
    print(f"matplotlib is not installed: wrote {OUT / 'quickstart.svg'}")
else:
    fig, (levels, valve) = plt.subplots(2, 1, sharex=True)
    for name in ("y1", "y2"):
        levels.plot(t, result.trajectory[f"y.{name}"], label=name)
    levels.set_ylabel("level, %")
    levels.legend()
    valve.step(t, result.trajectory["u.u"], where="post")
    valve.set_ylabel("valve, %")
    valve.set_xlabel("t, s")
    fig.savefig(OUT / "quickstart.png", dpi=120)
    print(f"wrote {OUT / 'quickstart.png'}")
