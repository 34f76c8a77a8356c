"""The control basis for any MultibodyPlant: primitives φ_i as (Jacobian, error) pairs, composed
with the paper's subject-to operator ◁ by strict priority.

    from dexter_drake.control import parse_law, add_law, ManipulabilityController, ...

A primitive is built from a plant, the joints it commands (in a stated order: the columns of every
J) and the frames it needs; nothing here knows a particular robot (Dexter's configuration is
`dexter_drake.dexter.control`).
"""

from dexter_drake.control.collision import CollisionAvoidance
from dexter_drake.control.composer import NullspaceComposer
from dexter_drake.control.conditioning import (
    kappa,
    localizability_2d,
    localizability_3d,
    manipulability,
    manipulability_and_gradient,
    revolute_chain_hessian,
    rom_gradient,
    rom_potential,
)
from dexter_drake.control.drivers import VelocityDriver, add_velocity_driver
from dexter_drake.control.gaze import GazeController
from dexter_drake.control.hierarchical import Bounds, HierarchicalResult, hierarchical_solve
from dexter_drake.control.integrator import CommandIntegrator
from dexter_drake.control.joint_limits import JointLimitedComposer, limit_clamped_solve
from dexter_drake.control.joints import CommandedJoints
from dexter_drake.control.kinematics import ChainKinematics
from dexter_drake.control.law import Law, LawError, add_law, connect_primitive, parse_law
from dexter_drake.control.limits import (
    AccelerationLimit,
    CartesianPositionLimit,
    CollisionDistanceLimit,
    JointPositionLimit,
    Limit,
    VelocityLimit,
)
from dexter_drake.control.localizability import VisualConditioningController
from dexter_drake.control.manipulability import ManipulabilityController
from dexter_drake.control.orientation import OrientationController
from dexter_drake.control.position import PointTarget, PositionController
from dexter_drake.control.primitive import PotentialField, Primitive, Task
from dexter_drake.control.prioritized import (
    PrioritizedResult,
    prioritized_solve,
    prioritized_velocity,
)
from dexter_drake.control.qp_composer import HierarchicalQPComposer, add_qp_law
from dexter_drake.control.range_of_motion import RangeOfMotionController
from dexter_drake.control.registry import PrimitiveRegistry
from dexter_drake.control.wrench_closure import HandPreshapes, WrenchClosure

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
