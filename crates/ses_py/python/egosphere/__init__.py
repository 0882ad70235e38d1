"""The Sensory Ego-Sphere (Hambuchen, Vanderbilt 2004) from Python.

A robot's short-term memory laid on a geodesic dome around it: sensory processing modules post
events at the directions they came from, an attention network picks the focus of attention, and
event binding groups the events of one source. With a simulated humanoid in the loop: scenario
files run headlessly, or step by step with a Python agent acting inside the run.

Field names follow the project's scenario files and results stream (``shared/spec/INTERFACES.md``):
an event is a dict with the ``[[event]]`` fields (``t``, ``spm``, ``sensor``, ``az``, ``el``, ...),
options are dicts of ``[ses]`` and ``[binding]`` fields, and errors carry the messages the ``ses``
command prints. Angles are degrees, times seconds.

>>> import egosphere as eg
>>> ses = eg.Ses({"frequency": 8})
>>> ses.post({"t": 1.0, "spm": "ir_motion", "sensor": "ir", "az": 40.0, "el": 0.0})
0
>>> round(ses.scan(1.1).focus.az)
40
"""

from __future__ import annotations

import json
import os
from typing import Any, Optional, Union

from . import _native
from ._native import (
    Binding,
    Dome,
    EventRejected,
    Focus,
    OptionsError,
    RunError,
    Scan,
    Scenario,
    ScenarioError,
    Ses,
    SesError,
    UsageError,
)

__version__: str = _native.__version__

__all__ = [
    "Binding",
    "Dome",
    "EventRejected",
    "Focus",
    "OptionsError",
    "Results",
    "Run",
    "RunError",
    "Scan",
    "Scenario",
    "ScenarioError",
    "Ses",
    "SesError",
    "UsageError",
    "run",
]

ScenarioLike = Union[Scenario, str, "os.PathLike[str]"]


class Results(list):
    """The results stream of a run: one dict per line, in time order, every one with ``kind``
    and ``t`` (``event``, ``rejected``, ``task``, ``foa``, ``binding``, ``purge``, ``warning``,
    and the closing ``summary``). ``jsonl`` is the stream's exact text, as ``ses run --out``
    writes it."""

    jsonl: str

    def __init__(self, jsonl: str) -> None:
        super().__init__(json.loads(line) for line in jsonl.splitlines() if line)
        self.jsonl = jsonl

    def of_kind(self, kind: str) -> list[dict[str, Any]]:
        """The lines of one kind, e.g. ``results.of_kind("foa")``."""
        return [line for line in self if line.get("kind") == kind]

    @property
    def summary(self) -> dict[str, Any]:
        """The closing ``summary`` line (counts, wall-clock seconds)."""
        for line in reversed(self):
            if line.get("kind") == "summary":
                return line
        raise RunError("the stream has no summary line")

    def to_pandas(self, kind: Optional[str] = None) -> "Any":
        """The lines as a pandas DataFrame (one column per field, missing fields NaN); only one
        kind's lines with ``kind``. Needs pandas (``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Results.to_pandas needs pandas: pip install pandas") from e
        rows = self if kind is None else self.of_kind(kind)
        return pd.DataFrame.from_records(list(rows))

    def __repr__(self) -> str:
        kinds: dict[str, int] = {}
        for line in self:
            kinds[line.get("kind", "?")] = kinds.get(line.get("kind", "?"), 0) + 1
        return f"Results({len(self)} lines: {kinds})"


def _scenario(scenario: ScenarioLike) -> Scenario:
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, (str, os.PathLike)):
        return Scenario.load(os.fspath(scenario))
    raise TypeError(f"expected a Scenario or a path to a scenario file, got {type(scenario).__name__}")


def run(scenario: ScenarioLike, seed: Optional[int] = None, values: Optional[dict[str, Any]] = None) -> Results:
    """Runs a scenario (a ``Scenario`` or a path to a scenario file) to the end with ``seed``
    (default: the scenario's), with the fields in ``values`` changed first
    (``{"binding.t_b": 1.0}``, see ``Scenario.with_values``). Returns the results stream, the
    same bit for bit as ``ses run`` writes. The GIL is released while it runs, so threads run
    scenarios side by side."""
    s = _scenario(scenario)
    if values:
        s = s.with_values(values)
    return Results(_native.run_jsonl(s, seed))


class Run(_native.Run):
    """A run of a scenario (a ``Scenario`` or a path) that Python steps through with
    ``step_until(t)``; in between, an agent reads the SES (``focus()``, ``ses``), posts its own
    events (``post``) and changes tasks (``set_task``), through the same paths the scenario's
    inputs take. Stepping to the end in any steps, only reading, gives the stream ``run``
    gives, bit for bit."""

    def finish(self) -> Results:
        """Runs to the end and returns the whole results stream (the run cannot step after)."""
        return Results(self.finish_jsonl())
