"""strata: nonlinear model predictive control with prioritised goals, from Python.

Scenarios are the TOML files of the command line (``strata run``); a scenario may also be
given as TOML text or as a dict with the same keys. Everything runs in Rust, with the
interpreter released during long calls.

>>> import strata
>>> result = strata.run("scenarios/two_tank/lmga_fig06.toml")   # doctest: +SKIP
>>> result.trajectory["y.y1"][-1]                                 # doctest: +SKIP
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Union

from . import _strata
from ._strata import ScenarioError, SimulationStopped, StepResult, StrataError

__all__ = [
    "run",
    "compare",
    "sweep",
    "reproduce",
    "plants",
    "Controller",
    "Result",
    "Comparison",
    "SweepResult",
    "StepResult",
    "StrataError",
    "ScenarioError",
    "SimulationStopped",
]

Source = Union[str, "os.PathLike[str]", Dict[str, Any]]


def _scenario_text(source: Source) -> "tuple[str, str]":
    """(TOML text, file name for messages) of a path, TOML text or dict."""
    if isinstance(source, dict):
        return _strata.toml_from_json(json.dumps(source)), "<dict>"
    if isinstance(source, os.PathLike):
        path = Path(source)
        return path.read_text(encoding="utf-8"), str(path)
    if isinstance(source, str):
        if "\n" in source or "=" in source:
            return source, "<text>"
        path = Path(source)
        if not path.is_file():
            raise ScenarioError(
                f"{source}: no such scenario file; accepted: a path to a .toml file, "
                "TOML text, or a dict"
            )
        return path.read_text(encoding="utf-8"), str(path)
    raise TypeError(
        f"a scenario is a path, TOML text or a dict; got {type(source).__name__}"
    )


class Result:
    """A run of a scenario: what ``strata run`` writes, as Python objects.

    ``trajectory``: the columns of ``trajectory.csv`` by name (NumPy arrays; ``status`` a list
    of str). ``summary``: the ``summary.json`` document as a dict. ``levels``: the account of
    the priority levels (``summary["levels"]``), one dict per level, highest first.
    """

    def __init__(self, output: "_strata.RunOutput") -> None:
        self._output = output
        self.trajectory: Dict[str, Any] = output.columns()
        self.summary: Dict[str, Any] = json.loads(output.summary_json())

    @property
    def name(self) -> str:
        return self._output.name

    @property
    def levels(self) -> List[Dict[str, Any]]:
        """Per priority level, highest first: ``level``, ``samples`` (with an account), ``met``
        and ``met_fraction``, ``gave_way`` (samples not met while every level above was),
        ``worst_violation`` and ``worst_time_s``. Empty for a controller without the account
        (the exact EPSAC and NMPC give it, and the GA for the levels its combined fitness
        looked at)."""
        return list(self.summary.get("levels", []))

    @property
    def controller(self) -> str:
        return self._output.controller

    @property
    def error(self) -> Optional[str]:
        """Why the run stopped early, or None."""
        return self._output.error

    def csv(self) -> str:
        """The text of ``trajectory.csv``."""
        return self._output.csv()

    def figure_svg(self) -> str:
        """The text of ``plot.svg``."""
        return self._output.figure_svg()

    def to_pandas(self):
        """The trajectory as a pandas DataFrame (pandas must be installed)."""
        try:
            import pandas
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_pandas() needs pandas: pip install pandas") from e
        return pandas.DataFrame(self.trajectory)

    def write(self, directory: Union[str, "os.PathLike[str]"]) -> None:
        """Writes ``trajectory.csv``, ``summary.json`` and ``plot.svg`` into ``directory``."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        (out / "trajectory.csv").write_text(self.csv(), encoding="utf-8")
        (out / "summary.json").write_text(self._output.summary_json(), encoding="utf-8")
        (out / "plot.svg").write_text(self.figure_svg(), encoding="utf-8")

    def __repr__(self) -> str:
        return (
            f"Result({self.name!r}, controller={self.controller!r}, "
            f"steps={self.summary.get('steps')})"
        )


def run(
    source: Source,
    progress: Optional[Callable[[int, int], Any]] = None,
    plant: Optional[Callable[[Any, Any], Any]] = None,
) -> Result:
    """Runs a scenario (a path, TOML text or a dict) to its end.

    ``progress(done, total)`` is called every 25 samples. ``plant(x, u) -> x_next``, when
    given, replaces the simulated plant (prototyping; one interpreter call per sample): it
    gets and returns NumPy arrays over the scenario plant's states, whose names, sample time
    and outputs it keeps; the controller keeps the scenario's model. Raises ``ScenarioError``
    for a scenario that cannot be built and ``SimulationStopped`` (with ``.result``, and the
    plant callable's exception as ``__cause__``) for a run that stopped early.
    """
    text, file = _scenario_text(source)
    try:
        return Result(_strata.run(text, file, progress, plant))
    except SimulationStopped as e:
        e.result = Result(e.result)
        raise


def _figure(svg: Optional[str], why: Optional[str]) -> str:
    if svg is None:
        raise StrataError(f"the figure could not be drawn: {why}")
    return svg


class Comparison:
    """Scenarios of one plant run and measured alike, as ``strata compare`` writes them.

    ``document``: the ``compare.json`` document (weights, a row per run: cost with the first
    scenario's weights, IAE, violations, statuses, step times and their ratio to the first);
    ``runs``: the ``Result`` of each scenario.
    """

    def __init__(self, document: str, figure, runs) -> None:
        self.document: Dict[str, Any] = json.loads(document)
        self.runs: List[Result] = [Result(r) for r in runs]
        self._figure = figure

    @property
    def rows(self) -> List[Dict[str, Any]]:
        return self.document["runs"]

    def figure_svg(self) -> str:
        """``compare.svg``: every run overlaid."""
        return _figure(*self._figure)

    def __repr__(self) -> str:
        return f"Comparison({[r['scenario'] for r in self.rows]})"


def compare(*sources: Source, progress: Optional[Callable[[int, int], Any]] = None) -> Comparison:
    """Runs scenarios of one plant (paths, TOML texts or dicts) and measures them alike.

    ``progress(run, done)`` is called every 25 samples of each run. Raises ``ValueError``
    when the scenarios do not share their outputs and inputs.
    """
    texts = [_scenario_text(s) for s in sources]
    return Comparison(*_strata.compare(texts, progress))


class SweepResult:
    """The variants of a sweep file: ``document`` is ``sweep.json`` (a row per variant with
    its values, pass, IAE, offsets, statuses and step times), ``csv()`` is ``sweep.csv``."""

    def __init__(self, document: str, csv: str, figure) -> None:
        self.document: Dict[str, Any] = json.loads(document)
        self._csv = csv
        self._figure = figure

    @property
    def rows(self) -> List[Dict[str, Any]]:
        return self.document["results"]

    def csv(self) -> str:
        return self._csv

    def figure_svg(self) -> str:
        """``sweep.svg``: every variant overlaid."""
        return _figure(*self._figure)


def sweep(
    source: Source, threads: int = 0, progress: Optional[Callable[[int, int], Any]] = None
) -> SweepResult:
    """Runs every variant of a scenario with a ``[sweep]`` section on ``threads`` threads
    (0: one per core); the results do not depend on ``threads``. ``progress(done, total)`` is
    called as each variant finishes."""
    text, file = _scenario_text(source)
    return SweepResult(*_strata.sweep(text, file, threads, progress))


def reproduce(
    only: Optional[str] = None, progress: Optional[Callable[[int, int], Any]] = None
) -> List[Dict[str, Any]]:
    """Reruns the published experiments (ids containing ``only``, or all) and returns the
    checks of ``checks.json`` as dicts."""
    return _strata.reproduce(only, progress)


def plants() -> List[Dict[str, Any]]:
    """The built-in plants: kind, signals, sample time and parameters."""
    return _strata.plants()


class Controller:
    """A scenario's controller and estimator, stepped one sample at a time.

    >>> ctrl = strata.Controller.from_scenario("scenarios/cstr/epsac_fig2.toml")  # doctest: +SKIP
    >>> r = ctrl.step(y)                                                          # doctest: +SKIP
    >>> r.u, r.status, r.iterations, r.diagnostics                                # doctest: +SKIP
    """

    def __init__(self, inner: "_strata.Controller") -> None:
        self._inner = inner

    @classmethod
    def from_scenario(cls, source: Source) -> "Controller":
        text, file = _scenario_text(source)
        return cls(_strata.Controller.from_text(text, file))

    @property
    def name(self) -> str:
        return self._inner.name

    @property
    def outputs(self) -> List[str]:
        return self._inner.outputs

    @property
    def inputs(self) -> List[str]:
        return self._inner.inputs

    @property
    def sample_time(self) -> float:
        return self._inner.sample_time

    @property
    def reference(self):
        """The current references (NaN where an output has none)."""
        return self._inner.reference

    @property
    def steps(self) -> int:
        """Samples stepped since construction or the last reset."""
        return self._inner.steps

    def step(self, y, reference=None, measured=None, state=None) -> StepResult:
        """Computes u(k) from the measured outputs ``y``.

        ``reference``: new references, kept for later steps (a sequence with NaN for none, or a
        dict by output name). ``measured``: measured disturbances by parameter name (kept).
        ``state``: the plant state, read only by a state-feedback estimator (default ``y``
        where the outputs are the states). Numerical trouble is a status, not an exception.
        """
        return self._inner.step(y, reference, measured, state)

    def prepare(self) -> bool:
        """Prepares the next sample while the plant applies the last input.

        The preparation phase of a real-time iteration (``nlp_solver = "rti"``: the next
        ``step`` is then its feedback phase, the QP alone). Returns whether anything was
        prepared (False for controllers with nothing to prepare). Optional: without it the
        next step prepares for itself.
        """
        return self._inner.prepare()

    def set_applied_input(self, u) -> None:
        """Sets the input actually applied at the last sample where it was not the answer of
        ``step`` (an operator in manual mode, a clipping actuator, another controller in
        charge): the next step's u(k−1), seen by the estimator and the move penalty. ``u`` is
        a sequence in the order of ``inputs``."""
        self._inner.set_applied_input(u)

    def reset(self, state: Optional[Dict[str, float]] = None) -> None:
        """Starts over as at construction; ``state`` (by name) replaces the initial state."""
        self._inner.reset(state)

    def __repr__(self) -> str:
        return repr(self._inner)
