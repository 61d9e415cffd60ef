"""covertour: exact branch-and-cut for probabilistic set cover with an
embedded symmetric TSP, and (``covertour.rhtp``) the weed-flaming planner
built on it, from Python.

>>> import covertour
>>> solution = covertour.solve_file("instances/reference/tsplib/burma14.tsp")
>>> solution.status, solution.objective
('optimal', 3323.0)

Every error is a subclass of ``CovertourError`` whose message is the line
the ``covertour`` and ``rhtp`` commands print after ``error:``.
"""

from covertour._native import (
    CovertourError,
    FieldError,
    Instance,
    PlanError,
    ReadError,
    SceneError,
    SettingsError,
    ShardError,
    Solution,
    SolveError,
    solve,
    solve_file,
)
from covertour import rhtp

__all__ = [
    "CovertourError",
    "FieldError",
    "Instance",
    "PlanError",
    "ReadError",
    "SceneError",
    "SettingsError",
    "ShardError",
    "Solution",
    "SolveError",
    "rhtp",
    "solve",
    "solve_file",
]
