"""Type stubs of the native module covertour._native (PyO3), re-exported
by ``covertour`` and ``covertour.rhtp``. The docstrings of the compiled
objects say the same at run time (``help(covertour.solve)``)."""

from os import PathLike
from typing import Any, Callable, Literal, Sequence

import numpy as np
import numpy.typing as npt

_Path = str | PathLike[str]
_Shard = str | tuple[int, int]
Status = Literal[
    "optimal", "infeasible", "time limit", "node limit", "gap limit", "memory limit", "interrupted"
]

class CovertourError(Exception):
    """The base class of every error of covertour and covertour.rhtp."""

class ReadError(CovertourError):
    """An instance that cannot be read: the file, the line and the field."""

class SettingsError(CovertourError):
    """A setting that is unknown, of the wrong type or out of range."""

class SolveError(CovertourError):
    """A solve that cannot start (an illegal starting route, a bad schedule)."""

class SceneError(CovertourError):
    """A scene that cannot be used: the file, the field and the value."""

class PlanError(CovertourError):
    """A valid scene that cannot be planned (infeasible, a limit before any plan)."""

class FieldError(CovertourError):
    """Parameters of a generated field that cannot be used."""

class ShardError(CovertourError):
    """Shards that do not make up one run, or a shard file that cannot be read."""

class Instance:
    """An instance of probabilistic set cover with an embedded TSP.

    Built from lists or numpy arrays (checked as a covertour/1 file is,
    with ``<memory>`` for the file), or with ``from_file`` / ``from_json``.
    """

    def __init__(
        self,
        costs: Sequence[float] | npt.ArrayLike,
        targets: Sequence[dict[str, Any]] | None = None,
        *,
        coordinates: Sequence[tuple[float, float]] | npt.ArrayLike | None = None,
        distances: Sequence[Sequence[float]] | npt.ArrayLike | None = None,
        distance: Literal["euclidean", "EUC_2D", "CEIL_2D", "ATT", "GEO"] | None = None,
        probabilities: Sequence[Sequence[float]] | npt.ArrayLike | None = None,
        delta: float | Sequence[float] | None = None,
        route: Literal["path", "tour"] = "path",
        start: int | None = None,
        end: int | None = None,
        travel_weight: float = 1.0,
        mandatory: Sequence[bool] | None = None,
        labels: Sequence[str] | None = None,
        name: str = "instance",
    ) -> None: ...
    @staticmethod
    def from_file(path: _Path) -> Instance:
        """Reads covertour/1 JSON, TSPLIB .tsp or GTSPLIB .gtsp; raises ReadError."""
    @staticmethod
    def from_json(text: str, file: str = "<memory>") -> Instance:
        """Reads covertour/1 JSON text; ``file`` names it in messages."""
    def to_json(self) -> str:
        """The instance as covertour/1 JSON text."""
    @property
    def name(self) -> str: ...
    @property
    def node_count(self) -> int: ...
    @property
    def target_count(self) -> int: ...
    @property
    def travel_weight(self) -> float: ...
    @property
    def costs(self) -> list[float]: ...
    def distance_matrix(self) -> list[list[float]]:
        """The full distance matrix."""
    def objective_of(self, route: Sequence[int]) -> float:
        """The objective of a legal route; raises SolveError for an illegal one."""

class Solution:
    """What a solve returns."""

    @property
    def status(self) -> Status: ...
    @property
    def objective(self) -> float | None: ...
    @property
    def bound(self) -> float: ...
    @property
    def gap(self) -> float | None: ...
    @property
    def route(self) -> list[int]: ...
    @property
    def selected(self) -> list[int]: ...
    @property
    def stats(self) -> dict[str, Any]: ...
    def to_json(self) -> str:
        """The solution as ``covertour solve --json`` prints it."""

Event = dict[str, Any]

def solve(
    instance: Instance,
    *,
    callback: Callable[[Event], object] | None = None,
    time_limit: float = ...,
    node_limit: int = ...,
    gap: float = 0.0,
    memory_limit: int = ...,
    node_selection: Literal["best-bound", "depth-first", "best-estimate"] = "best-estimate",
    branching: Literal["most-fractional", "pseudocost", "reliability"] = "reliability",
    backend: Literal["simplex", "interior-point", "dual-simplex"] = "dual-simplex",
    cut_policy: Literal["root-only", "every-node"] = "every-node",
    fractional_cuts: bool = True,
    heuristics: bool = True,
    enumeration: bool = True,
    enumeration_budget: int = ...,
    unreliable_fallback: int = 3,
    verbose: bool = False,
    start: Sequence[int] = ...,
) -> Solution:
    """Solves an instance with the settings of ``covertour solve``.

    ``callback`` gets a dict per solver event (``kind``: ``"progress"``,
    ``"incumbent"``, ``"bound"``); an exception it raises stops the solve
    and is raised. Raises SettingsError, SolveError.
    """

def solve_file(
    path: _Path,
    *,
    callback: Callable[[Event], object] | None = None,
    **settings: Any,
) -> Solution:
    """Reads an instance file and solves it: ``covertour solve FILE``."""

class Scene:
    """An rhtp scene (the .rhtp schema), from a dict, a file or TOML text."""

    def __init__(self, document: dict[str, Any]) -> None: ...
    @staticmethod
    def from_file(path: _Path) -> Scene:
        """Reads a .rhtp file; raises SceneError."""
    @staticmethod
    def from_toml(text: str, file: _Path = "<memory>") -> Scene:
        """Reads .rhtp text; ``file`` names it in messages."""
    def to_toml(self) -> str:
        """The scene as .rhtp text."""
    @property
    def name(self) -> str: ...
    @property
    def source(self) -> str: ...
    @property
    def targets(self) -> list[dict[str, Any]]: ...
    @property
    def field(self) -> tuple[tuple[float, float], tuple[float, float]]: ...
    @property
    def start_goal(self) -> tuple[tuple[float, float], tuple[float, float]]: ...

class Plan:
    """A plan: stops, poses, energy of eq. (2), the solver's status, and
    the PTRM and partition rasters (``[row, column]``, row 0 at the lowest
    y; ``imshow(..., origin="lower", extent=plan.extent)``)."""

    @property
    def stops(self) -> list[dict[str, Any]]: ...
    @property
    def poses(self) -> npt.NDArray[np.float64]: ...
    @property
    def energy(self) -> float: ...
    @property
    def path_length(self) -> float: ...
    @property
    def objective(self) -> float: ...
    @property
    def status(self) -> Status: ...
    @property
    def bound(self) -> float | None: ...
    @property
    def gap(self) -> float | None: ...
    @property
    def success(self) -> list[tuple[int, float]]: ...
    @property
    def pose_success(self) -> list[tuple[int, float]]: ...
    @property
    def regions(self) -> int: ...
    @property
    def times(self) -> dict[str, float]: ...
    @property
    def resolution(self) -> float: ...
    @property
    def extent(self) -> tuple[float, float, float, float]: ...
    @property
    def ptrm(self) -> npt.NDArray[np.float64]: ...
    @property
    def partition(self) -> npt.NDArray[np.int64]: ...
    def to_json(self) -> str:
        """The plan as ``rhtp plan --json`` prints it."""

def plan(
    scene: Scene,
    *,
    time_limit: float = 60.0,
    partition: Literal["paper", "levels"] | None = None,
    coverage_model: Literal["pose", "region-average"] | None = None,
) -> Plan:
    """Plans a scene as ``rhtp plan`` does; raises PlanError, SettingsError."""

def plan_file(
    path: _Path,
    *,
    time_limit: float = 60.0,
    partition: Literal["paper", "levels"] | None = None,
    coverage_model: Literal["pose", "region-average"] | None = None,
) -> Plan:
    """Reads and plans a .rhtp file: ``rhtp plan PATH``."""

def generate_field(
    length: float,
    density: float,
    *,
    width: float = 1.0,
    pattern: Literal["thomas", "uniform"] = "thomas",
    seed: int = 1,
) -> Scene:
    """A generated field, as ``rhtp generate-field`` writes it; raises FieldError."""

class FieldResult:
    """A field run (``rhtp field``): the per-cycle table and the summary."""

    @property
    def per_cycle(self) -> list[dict[str, Any]]: ...
    @property
    def summary(self) -> dict[str, Any]: ...
    @property
    def samples(self) -> int: ...
    @property
    def seconds(self) -> float: ...
    @property
    def interrupted(self) -> bool: ...
    def runs_csv(self) -> str:
        """runs.csv of ``rhtp field --out``."""
    def summary_csv(self) -> str:
        """summary.csv of ``rhtp field --out``."""
    def to_json(self) -> str:
        """The summary as ``rhtp field --json`` prints it."""

class ExperimentResult:
    """A run of ``rhtp experiment``."""

    @property
    def sweep(self) -> Literal["density", "radius"]: ...
    @property
    def runs(self) -> int: ...
    @property
    def seconds(self) -> float: ...
    @property
    def interrupted(self) -> bool: ...
    @property
    def summary(self) -> list[dict[str, Any]]: ...
    def runs_csv(self) -> str: ...
    def summary_csv(self) -> str: ...
    def summary_markdown(self) -> str: ...
    def plot_svg(self) -> str: ...
    def write(self, folder: _Path) -> None:
        """Writes runs.csv, summary.csv, summary.md and SWEEP.svg into folder."""

def field(
    scene: Scene | _Path,
    *,
    samples: int = 1,
    seed: int = 1,
    threads: int | None = None,
    time_limit: float = 10.0,
    coverage_model: Literal["pose", "region-average"] | None = None,
    shard: _Shard | None = None,
) -> Any:
    """Runs a field as ``rhtp field`` does: a FieldResult, or with ``shard``
    the text of that shard's file (for ``merge``)."""

def experiment(
    sweep: Literal["density", "radius"] = "density",
    *,
    samples: int = 1000,
    seed: int = 1,
    threads: int | None = None,
    scenes: _Path | None = None,
    partition: Literal["paper", "levels"] | None = None,
    coverage_model: Literal["pose", "region-average"] | None = None,
    time_limit: float | None = None,
    shard: _Shard | None = None,
) -> Any:
    """Runs ``rhtp experiment SWEEP``: an ExperimentResult, or with
    ``shard`` the text of that shard's file."""

def merge(shards: Sequence[str | PathLike[str]]) -> Any:
    """Merges shard texts or files as ``rhtp merge`` does: the FieldResult
    or ExperimentResult of the whole run; raises ShardError."""
