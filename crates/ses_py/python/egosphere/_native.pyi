"""Type stubs of egosphere's native module (Rust, PyO3). Angles are degrees, times seconds."""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[npt.ArrayLike, Sequence[float]]
Column = Union[float, ArrayLike]
TextColumn = Union[str, Sequence[str]]
ScenarioLike = Union["Scenario", str, PathLike[str]]
Metric = Literal["sphere", "azel"]

class SesError(ValueError):
    """Base of every egosphere error (a ValueError)."""

class EventRejected(SesError):
    """An event the SES refused; nothing was stored. ``kind`` is the refusal's short name
    (``not_finite``, ``out_of_range``, ``empty_field``, ``future``, ``expired_on_arrival``, or
    ``bad_field`` for a dict that is not an event)."""

    kind: str

class UsageError(SesError):
    """A call the SES cannot carry out (a time before its clock, an unknown task, an argument
    out of range); nothing changed."""

    kind: str

class OptionsError(SesError):
    """``[ses]`` or ``[binding]`` options the SES refuses."""

class ScenarioError(SesError):
    """A scenario file, text or field value that is not valid (names file, line, field)."""

class RunError(SesError):
    """A run that could not start or go on."""

class Dome:
    """A geodesic dome of frequency N: ``10 N^2 + 2`` nodes around the robot."""

    def __init__(self, frequency: int) -> None: ...
    @property
    def frequency(self) -> int: ...
    @property
    def node_count(self) -> int: ...
    def __len__(self) -> int: ...
    @overload
    def nearest(self, az: float, el: float, metric: Metric = "sphere") -> int: ...
    @overload
    def nearest(self, az: ArrayLike, el: ArrayLike, metric: Metric = "sphere") -> npt.NDArray[np.int64]: ...
    def neighbours(self, node: int) -> list[int]:
        """The ids of a node's five or six neighbours, ascending."""
    def rings(self, node: int, hops: int) -> list[tuple[int, int]]:
        """``(node, hops)`` of every node within ``hops`` edges, the node itself first."""
    def distance(self, a: int, b: int, metric: Metric = "sphere") -> float: ...
    @property
    def az(self) -> npt.NDArray[np.float64]:
        """Every node's azimuth, by node id."""
    @property
    def el(self) -> npt.NDArray[np.float64]:
        """Every node's elevation, by node id."""
    @property
    def ring(self) -> npt.NDArray[np.uint32]:
        """Every node's ring ``i`` (hops from the zenith node)."""
    @property
    def xyz(self) -> npt.NDArray[np.float64]:
        """Unit vectors, shape (N, 3)."""
    @property
    def faces(self) -> npt.NDArray[np.uint32]:
        """Triangles, shape (F, 3), of node ids."""

class Focus:
    """The focus of attention at one scan."""

    t: float
    node: int
    az: float
    el: float
    salience: float
    contributors: list[tuple[int, float]]
    """``(event id, share of the salience)``, largest share first."""

class Binding:
    """Events bound as coming from one source."""

    node: int
    events: list[int]
    t_first: float
    t_last: float

class Scan:
    focus: Optional[Focus]
    binding: Optional[Binding]

Event = dict[str, Any]
"""An event dict: ``t``, ``spm``, ``sensor``, ``az``, optional ``el`` (None: one-dimensional),
``identifier``, ``tags``, ``confidence``, ``latency``, ``age_limit``, ``range``, ``verge``,
``source``, ``attributes`` (the ``[[event]]`` fields). Registered events read back have ``id``,
``node``, ``t_detect``, ``t_posted``, ``habituation``, ``habituation_count``, ``boosted`` too."""

class Ses:
    """The Sensory Ego-Sphere. ``options`` holds ``[ses]`` fields (``frequency``, ``max_edges``,
    ``a_i``, ``decay``, ``habituation``, ...), ``binding`` the ``[binding]`` ones."""

    def __init__(
        self, options: Optional[Mapping[str, Any]] = None, binding: Optional[Mapping[str, Any]] = None, **fields: Any
    ) -> None: ...
    @staticmethod
    def from_scenario(scenario: "Scenario") -> "Ses":
        """An empty SES with the scenario's options and its tasks defined (none current)."""
    @property
    def now(self) -> float: ...
    @property
    def live_count(self) -> int: ...
    def __len__(self) -> int: ...
    @property
    def dome(self) -> Dome: ...
    @property
    def options(self) -> dict[str, Any]: ...
    @property
    def binding_options(self) -> dict[str, Any]: ...
    @property
    def rejected(self) -> dict[str, int]:
        """Refused inputs so far, by kind."""
    def post(self, event: Mapping[str, Any], t: Optional[float] = None) -> int:
        """Posts one event (the dict's ``t``, else ``t``); returns its id. Raises EventRejected
        or UsageError, storing nothing."""
    def post_many(
        self,
        events: Optional[Sequence[Mapping[str, Any]]] = None,
        *,
        t: Optional[Column] = None,
        az: Optional[Column] = None,
        el: Optional[Column] = None,
        spm: Optional[TextColumn] = None,
        sensor: Optional[TextColumn] = None,
        confidence: Optional[Column] = None,
        latency: Optional[Column] = None,
        age_limit: Optional[Column] = None,
        identifier: Optional[TextColumn] = None,
        errors: Literal["raise", "skip"] = "raise",
    ) -> npt.NDArray[np.int64]:
        """Posts a list of event dicts, or columns (NumPy arrays or one value for all; NaN
        ``el``: one-dimensional), with the GIL released. ``errors="raise"``: nothing is posted
        if any event would be refused; ``"skip"``: refused events get id -1."""
    def advance(self, t: float) -> None: ...
    def scan(self, t: float) -> Scan: ...
    def focus(self, t: Optional[float] = None) -> Optional[Focus]: ...
    def query(
        self,
        *,
        spm: Optional[str] = None,
        sensors: Optional[TextColumn] = None,
        identifier: Optional[str] = None,
        tag: Optional[str] = None,
        node: Optional[int] = None,
        near: Optional[tuple[float, float, int]] = None,
        cone: Optional[tuple[float, float, float]] = None,
        t_from: Optional[float] = None,
        t_to: Optional[float] = None,
        max_age: Optional[float] = None,
        within_last: Optional[float] = None,
    ) -> list[Event]: ...
    def events(self) -> list[Event]: ...
    def event(self, id: int) -> Optional[Event]: ...
    def take_purged(self) -> list[int]: ...
    def define_task(self, name: str, words: Sequence[str]) -> None: ...
    def set_task(self, name: str, value: float, t: Optional[float] = None) -> None: ...
    @property
    def tasks(self) -> list[dict[str, Any]]: ...
    def salience(self) -> npt.NDArray[np.float64]: ...
    def layers(self) -> dict[str, npt.NDArray[np.float64]]:
        """``incidence``, ``task_relevance``, ``habituation``, ``salience`` per node."""
    def snapshot(self) -> dict[str, Any]: ...
    @staticmethod
    def restore(
        snapshot: Mapping[str, Any],
        options: Optional[Mapping[str, Any]] = None,
        binding: Optional[Mapping[str, Any]] = None,
    ) -> "Ses": ...
    def __copy__(self) -> "Ses": ...
    def __deepcopy__(self, memo: Any) -> "Ses": ...

class Scenario:
    """A parsed and validated scenario file."""

    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> "Scenario": ...
    @staticmethod
    def from_toml(text: str, path: str = "<string>.toml") -> "Scenario": ...
    def to_toml(self) -> str: ...
    def with_values(self, values: Mapping[str, Any]) -> "Scenario":
        """A copy with fields set by dotted path: ``{"binding.t_b": 1.0, "source[0].face": "lee"}``."""
    @property
    def name(self) -> str: ...
    @property
    def duration(self) -> float: ...
    @property
    def seed(self) -> int: ...
    @property
    def path(self) -> str: ...
    @property
    def ses_options(self) -> dict[str, Any]: ...
    @property
    def binding_options(self) -> dict[str, Any]: ...

class Run:
    """A run stepped from Python (see ``egosphere.Run``)."""

    def __init__(self, scenario: ScenarioLike, seed: Optional[int] = None) -> None: ...
    @property
    def now(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def done(self) -> bool: ...
    def step_until(self, t: float) -> None: ...
    def post(self, event: Mapping[str, Any]) -> None: ...
    def define_task(self, name: str, words: Sequence[str]) -> None: ...
    def set_task(self, name: str, value: float) -> None: ...
    def focus(self) -> Optional[Focus]: ...
    @property
    def ses(self) -> Ses:
        """A copy of the run's SES now."""
    def joint_positions(self) -> dict[str, float]: ...
    def lines(self) -> list[dict[str, Any]]:
        """The results lines written since the last call."""
    def finish_jsonl(self) -> str: ...

def run_jsonl(scenario: ScenarioLike, seed: Optional[int] = None) -> str: ...
def reference_post_loop(
    t: ArrayLike, az: ArrayLike, el: ArrayLike, spm: str, sensor: str, options: Optional[Mapping[str, Any]] = None
) -> float: ...
