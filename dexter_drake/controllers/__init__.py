"""Control primitives φ_i as (Jacobian, error) pairs and their prioritized composition."""

from dexter_drake.controllers.prioritized import (
    PrioritizedResult,
    prioritized_solve,
    prioritized_velocity,
)

__all__ = ["PrioritizedResult", "prioritized_solve", "prioritized_velocity"]
