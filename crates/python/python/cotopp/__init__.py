"""cotopp: time-optimal motion of cooperating robot arms carrying one object.

Load a task (a Rhai script, with parameters, or the built-in reference), plan it,
and read the plan as numpy arrays::

    import cotopp
    task = cotopp.load("scripts/paper1989.rhai", params={"mass": 2.0})
    plan = cotopp.plan(task, grid=1000)
    print(plan.duration, plan.saturated)
    traj = plan.sample()             # t, s, sd, sdd, object, arms[k]["q"/"qd"/"qdd"/"tau"/"force"]
    plan.to_csv("plan.csv")          # the CLI's --csv

Many plans: ``cotopp.plan_many(tasks)`` on every core; a design study:
``cotopp.sweep(script, axes={"mass": "0.5:3:0.5", "base_y": [0.9, 1.0]})``;
the same on a dask.distributed cluster: ``cotopp.dask.sweep`` (``pip install cotopp[dask]``).
"""

from ._native import (
    Error,
    Plan,
    PlanError,
    ScriptError,
    SweepError,
    Task,
    __version__,
    load,
    plan,
    plan_many,
    reference,
    sweep,
    sweep_points,
)

__all__ = [
    "Error",
    "Plan",
    "PlanError",
    "ScriptError",
    "SweepError",
    "Task",
    "__version__",
    "load",
    "plan",
    "plan_many",
    "reference",
    "sweep",
    "sweep_points",
]
