"""Conditioning fields as potentials, pure numpy: κ(A) (Eq. 1), manipulability κ_m (Eqs. 2, 4),
localizability κ_l, the MoL (Eqs. 3, 5), the range-of-motion field c_rom (Eqs. 6-8); and the plant
queries they are evaluated on (the commanded joints, chain kinematics and the kinematic Hessian).
"""

from dexter_drake.control.fields.conditioning import (
    ellipsoid,
    kappa,
    kappa_gradient,
    kappa_weight,
)
from dexter_drake.control.fields.joints import (
    CommandedJoints,
    Coupler,
)
from dexter_drake.control.fields.kinematics import (
    ChainKinematics,
    inboard_joints,
    relative_jacobian,
    revolute_chain_hessian,
    velocity_indices,
)
from dexter_drake.control.fields.localizability import (
    bearing_jacobian_2d,
    image_angle_jacobian,
    image_angles,
    localizability_2d,
    localizability_2d_gradient,
    localizability_3d,
    localizability_3d_and_gradient,
    localizability_3d_gradient,
    localization_covariance_2d,
    localization_covariance_3d,
    mol_2d_ahead,
)
from dexter_drake.control.fields.manipulability import (
    manipulability,
    manipulability_and_gradient,
    manipulability_gradient,
    manipulability_gradient_from_jacobian,
)
from dexter_drake.control.fields.range_of_motion import (
    rom_constants,
    rom_field,
    rom_gradient,
    rom_potential,
)

__all__ = [
    "ChainKinematics",
    "CommandedJoints",
    "Coupler",
    "bearing_jacobian_2d",
    "ellipsoid",
    "image_angle_jacobian",
    "image_angles",
    "inboard_joints",
    "kappa",
    "kappa_gradient",
    "kappa_weight",
    "localizability_2d",
    "localizability_2d_gradient",
    "localizability_3d",
    "localizability_3d_and_gradient",
    "localizability_3d_gradient",
    "localization_covariance_2d",
    "localization_covariance_3d",
    "manipulability",
    "manipulability_and_gradient",
    "manipulability_gradient",
    "manipulability_gradient_from_jacobian",
    "mol_2d_ahead",
    "relative_jacobian",
    "revolute_chain_hessian",
    "rom_constants",
    "rom_field",
    "rom_gradient",
    "rom_potential",
    "velocity_indices",
]
