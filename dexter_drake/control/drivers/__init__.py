"""Drivers: from the composed joint velocity to the plant (the kinematic integrator and the
dynamic velocity drivers).
"""

from dexter_drake.control.drivers.integrator import (
    CommandIntegrator,
)
from dexter_drake.control.drivers.velocity_driver import (
    VelocityDriver,
    add_velocity_driver,
)

__all__ = [
    "CommandIntegrator",
    "VelocityDriver",
    "add_velocity_driver",
]
