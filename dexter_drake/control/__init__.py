"""The control basis for any MultibodyPlant: primitives φ_i as (Jacobian, error) pairs, composed
with the paper's subject-to operator ◁ by strict priority.

    from dexter_drake.control import parse_law, add_law, ManipulabilityController, ...

A primitive is built from a plant, the joints it commands (in a stated order: the columns of every
J) and the frames it needs; nothing here knows a particular robot (Dexter's configuration is
`dexter_drake.dexter.control`).
"""

from dexter_drake.control.composers import (
    HierarchicalQPComposer,
    HierarchicalResult,
    JointLimitedComposer,
    NullspaceComposer,
    PrioritizedResult,
    hierarchical_solve,
    limit_clamped_solve,
    prioritized_solve,
    prioritized_velocity,
)
from dexter_drake.control.drivers import CommandIntegrator, LawSwitch, VelocityDriver, add_velocity_driver
from dexter_drake.control.fields import (
    ChainKinematics,
    CommandedJoints,
    kappa,
    localizability_2d,
    localizability_3d,
    manipulability,
    manipulability_and_gradient,
    revolute_chain_hessian,
    rom_gradient,
    rom_potential,
)
from dexter_drake.control.law import (
    Law,
    LawError,
    PrimitiveRegistry,
    add_law,
    add_qp_law,
    connect_primitive,
    parse_law,
)
from dexter_drake.control.limits import (
    AccelerationLimit,
    Bounds,
    CartesianPositionLimit,
    CollisionDistanceLimit,
    JointPositionLimit,
    Limit,
    VelocityLimit,
)
from dexter_drake.control.primitives import (
    CollisionAvoidance,
    GazeController,
    HandPreshapes,
    ManipulabilityController,
    OrientationController,
    PointTarget,
    PositionController,
    PotentialField,
    Primitive,
    RangeOfMotionController,
    Task,
    VisualConditioningController,
    WrenchClosure,
    WrenchClosureParameters,
)

__all__ = [
    "AccelerationLimit",
    "Bounds",
    "CartesianPositionLimit",
    "ChainKinematics",
    "CollisionAvoidance",
    "CollisionDistanceLimit",
    "CommandIntegrator",
    "CommandedJoints",
    "GazeController",
    "HandPreshapes",
    "HierarchicalQPComposer",
    "HierarchicalResult",
    "JointLimitedComposer",
    "JointPositionLimit",
    "Law",
    "LawError",
    "LawSwitch",
    "Limit",
    "ManipulabilityController",
    "NullspaceComposer",
    "OrientationController",
    "PointTarget",
    "PositionController",
    "PotentialField",
    "Primitive",
    "PrimitiveRegistry",
    "PrioritizedResult",
    "RangeOfMotionController",
    "Task",
    "VelocityDriver",
    "VelocityLimit",
    "VisualConditioningController",
    "WrenchClosure",
    "WrenchClosureParameters",
    "add_law",
    "add_qp_law",
    "add_velocity_driver",
    "connect_primitive",
    "hierarchical_solve",
    "kappa",
    "limit_clamped_solve",
    "localizability_2d",
    "localizability_3d",
    "manipulability",
    "manipulability_and_gradient",
    "parse_law",
    "prioritized_solve",
    "prioritized_velocity",
    "revolute_chain_hessian",
    "rom_gradient",
    "rom_potential",
]
