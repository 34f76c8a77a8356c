"""A standard-DH serial chain built programmatically in a Drake ``MultibodyPlant``.

For each DH row i (T_{i-1,i}(θ) = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i), standard DH) this adds a body
whose frame *is* DH frame i and a revolute joint about z:

- the joint's parent frame Jp is DH frame i-1 (body i-1's frame, or ``parent_frame`` for i = 1);
- the joint's child frame Jc sits on body i at X_{i,Jc} = B_i⁻¹ with B_i = Tz(d_i)·Tx(a_i)·Rx(α_i),

so that X_{i-1,i} = X_{Jp,Jc}(θ_i)·X_{Jc,i} = Rz(θ_i)·B_i, exactly the DH matrix, and Drake's joint
angle equals θ_i. Pitfall: the rotation comes *first* in standard DH, so the fixed offset lives on
the child side (inverted), not on the parent side as in modified (Craig) DH.

The bodies carry a nominal 1 kg, 5 cm solid-sphere inertia: this chain is meant for kinematics
(tests, benchmarks), not for dynamics. The real WAM model is the SDF in ``models/``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import (
    FixedOffsetFrame,
    Frame,
    ModelInstanceIndex,
    RevoluteJoint,
    RigidBody,
    SpatialInertia,
)

from dexter_drake.dexter.dh import DHLink


@dataclass(frozen=True)
class DHChain:
    """Handles to a chain added by :func:`add_dh_chain` (body i's frame is DH frame i + 1)."""

    model_instance: ModelInstanceIndex
    bodies: tuple[RigidBody, ...]
    joints: tuple[RevoluteJoint, ...]

    @property
    def flange_frame(self) -> Frame:
        """The last DH frame (frame n; the WAM's frame 7, the flange)."""
        return self.bodies[-1].body_frame()


def dh_offset(link: DHLink) -> RigidTransform:
    """B_i = Tz(d)·Tx(a)·Rx(α): the fixed part of the DH transform, after the joint's Rz(θ)."""
    return RigidTransform(RollPitchYaw(link.alpha, 0.0, 0.0), [link.a, 0.0, link.d])


def add_dh_chain(
    plant: MultibodyPlant,
    links: Sequence[DHLink],
    parent_frame: Frame,
    name: str,
) -> DHChain:
    """Add a revolute standard-DH chain to ``plant`` (before Finalize), rooted at ``parent_frame``.

    ``parent_frame`` is DH frame 0 (e.g. the world frame, or a FixedOffsetFrame for the shoulder).
    A new model instance ``name`` holds bodies ``{name}_link{i}`` and joints ``{name}_joint{i}``,
    i = 1..n, with the DH rows' position limits (rad). Returns the handles.
    """
    instance = plant.AddModelInstance(name)
    inertia = SpatialInertia.SolidSphereWithMass(1.0, 0.05)
    frame_Jp = parent_frame
    bodies, joints = [], []
    for i, link in enumerate(links, start=1):
        body = plant.AddRigidBody(f"{name}_link{i}", instance, inertia)
        frame_Jc = plant.AddFrame(
            FixedOffsetFrame(f"{name}_joint{i}_child", body.body_frame(), dh_offset(link).inverse())
        )
        joint = plant.AddJoint(
            RevoluteJoint(
                f"{name}_joint{i}",
                frame_Jp,
                frame_Jc,
                np.array([0.0, 0.0, 1.0]),
                link.q_min,
                link.q_max,
            )
        )
        bodies.append(body)
        joints.append(joint)
        frame_Jp = body.body_frame()
    return DHChain(instance, tuple(bodies), tuple(joints))
