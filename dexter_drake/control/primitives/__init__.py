"""Primitive controllers φ_i: each a Drake LeafSystem that publishes a Jacobian J_i and an error
e_i (the `Primitive` base), one φ per module.
"""

from dexter_drake.control.primitives.collision import (
    CollisionAvoidance,
    MonitoredPair,
    has_collision_geometry,
    repulsive_potential,
)
from dexter_drake.control.primitives.gaze import (
    GazeController,
)
from dexter_drake.control.primitives.localizability import (
    VisualConditioningController,
)
from dexter_drake.control.primitives.manipulability import (
    ManipulabilityController,
)
from dexter_drake.control.primitives.orientation import (
    OrientationController,
)
from dexter_drake.control.primitives.position import (
    PointTarget,
    PositionController,
    orientation_error,
)
from dexter_drake.control.primitives.primitive import (
    LevelJacobian,
    PotentialField,
    Primitive,
    ScratchContext,
    Task,
    potential_task,
    share_kinematics,
)
from dexter_drake.control.primitives.range_of_motion import (
    RangeOfMotionController,
)
from dexter_drake.control.primitives.wrench_closure import (
    GraspState,
    HandPreshapes,
    WrenchClosure,
    WrenchClosureParameters,
)

__all__ = [
    "CollisionAvoidance",
    "GazeController",
    "GraspState",
    "HandPreshapes",
    "LevelJacobian",
    "ManipulabilityController",
    "MonitoredPair",
    "OrientationController",
    "PointTarget",
    "PositionController",
    "PotentialField",
    "Primitive",
    "RangeOfMotionController",
    "ScratchContext",
    "Task",
    "VisualConditioningController",
    "WrenchClosure",
    "WrenchClosureParameters",
    "has_collision_geometry",
    "orientation_error",
    "potential_task",
    "repulsive_potential",
    "share_kinematics",
]
