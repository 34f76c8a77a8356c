"""Composers: the subject-to operator ◁ as strict priority over (Jacobian, error) tasks — the
nullspace composer, its joint-limited form, the prioritized solve and its compiled kernel, and the
hierarchical QP composer with inequality levels.
"""

from dexter_drake.control.composers.hierarchical import (
    HierarchicalResult,
    QPFailedError,
    hierarchical_solve,
)
from dexter_drake.control.composers.hierarchical_qp import (
    HierarchicalQPComposer,
)
from dexter_drake.control.composers.joint_limited import (
    ClampedResult,
    JointLimitedComposer,
    limit_clamped_solve,
)
from dexter_drake.control.composers.nullspace import (
    NullspaceComposer,
)
from dexter_drake.control.composers.prioritized import (
    TASK_DAMPING,
    PrioritizedResult,
    level_dampings,
    prioritized_solve,
    prioritized_velocity,
)

__all__ = [
    "ClampedResult",
    "HierarchicalQPComposer",
    "HierarchicalResult",
    "JointLimitedComposer",
    "NullspaceComposer",
    "PrioritizedResult",
    "QPFailedError",
    "TASK_DAMPING",
    "hierarchical_solve",
    "level_dampings",
    "limit_clamped_solve",
    "prioritized_solve",
    "prioritized_velocity",
]
