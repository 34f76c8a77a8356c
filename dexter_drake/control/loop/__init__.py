"""The closed loop on any robot: load a model, build a law's primitives for its frames and
joints, simulate, report (the ``reach`` command's engine).

A layer above `dexter_drake.control` and `dexter_drake.robots` (it loads models), so
`dexter_drake.control` does not import it.
"""

from dexter_drake.control.loop.reach import (
    Reach,
    ReachConfig,
    ReachError,
    ReachTask,
    TaskFrame,
    build_reach,
    default_joints,
    default_law,
    law_file_tasks,
    mid_range,
    run_reach,
    trajectory_measures,
)

__all__ = [
    "Reach",
    "ReachConfig",
    "ReachError",
    "ReachTask",
    "TaskFrame",
    "build_reach",
    "default_joints",
    "default_law",
    "law_file_tasks",
    "mid_range",
    "run_reach",
    "trajectory_measures",
]
