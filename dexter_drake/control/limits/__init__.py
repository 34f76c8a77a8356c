"""Limits as inequality levels on the commanded joint velocity q̇, one limit per module, each
publishing `Bounds` that a composer enforces.
"""

from dexter_drake.control.limits.acceleration import (
    AccelerationLimit,
)
from dexter_drake.control.limits.bounds import (
    Bounds,
)
from dexter_drake.control.limits.cartesian_position import (
    CartesianPositionLimit,
)
from dexter_drake.control.limits.collision_distance import (
    CollisionDistanceLimit,
)
from dexter_drake.control.limits.joint_position import (
    JointPositionLimit,
)
from dexter_drake.control.limits.limit import (
    Limit,
)
from dexter_drake.control.limits.velocity import (
    VelocityLimit,
)

__all__ = [
    "AccelerationLimit",
    "Bounds",
    "CartesianPositionLimit",
    "CollisionDistanceLimit",
    "JointPositionLimit",
    "Limit",
    "VelocityLimit",
]
