"""The rhtp planner (Xie, Goldberg, Song: energy-efficient planning for
repetitive heterogeneous tasks) from Python: scenes, plans with their PTRM
and partition rasters, field runs, the paper's experiments, and the merge
of sharded runs (for running a study on many machines, e.g. with Dask).

>>> from covertour import rhtp
>>> plan = rhtp.plan_file("instances/paper-example-4.rhtp")
>>> len(plan.stops), round(plan.energy, 4)

Each function does what the ``rhtp`` command of the same name does, with
the same defaults and the same one-line error messages.
"""

from covertour._native import (
    ExperimentResult,
    FieldError,
    FieldResult,
    Plan,
    PlanError,
    Scene,
    SceneError,
    SettingsError,
    ShardError,
    experiment,
    field,
    generate_field,
    merge,
    plan,
    plan_file,
)

__all__ = [
    "ExperimentResult",
    "FieldError",
    "FieldResult",
    "Plan",
    "PlanError",
    "Scene",
    "SceneError",
    "SettingsError",
    "ShardError",
    "experiment",
    "field",
    "generate_field",
    "merge",
    "plan",
    "plan_file",
]
