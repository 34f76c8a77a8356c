"""Drivers: from the composed joint velocity to the plant (the kinematic integrator, the
dynamic velocity drivers, and the switch between laws' commands).
"""

from dexter_drake.control.drivers.integrator import (
    CommandIntegrator,
)
from dexter_drake.control.drivers.law_switch import (
    LawSwitch,
)
from dexter_drake.control.drivers.velocity_driver import (
    VelocityDriver,
    add_velocity_driver,
)

__all__ = [
    "CommandIntegrator",
    "LawSwitch",
    "VelocityDriver",
    "add_velocity_driver",
]
