"""Where a WAM can put its palm: the shoulder-to-wrist reach, and the grasp height that honours it.

The WAM's shoulder (J1–J2) and wrist (J5–J7) are spherical, so the distance from the shoulder's
centre S to the wrist's centre C depends on the elbow J4 alone: at most
√(0.55² + 0.045²) + √(0.30² + 0.045²) = 0.855 m (`ArmReach.radius`, computed from the model by
sweeping J4 over its range). A paddle grasp fixes the palm's orientation by the face it presses
(`grasp.palm_targets`), and with it the wrist centre, 0.14 m behind the palm along its normal:
the palm target is reachable only if |p_SC| ≤ radius. For a yawed box far out on the table the
face turned away from one shoulder puts that wrist beyond it (docs/sweep.md: on a measured sweep
every trial with a wrist target ≤ 0.854 m reached, every one ≥ 0.862 m did not).

The face is 0.20 m high and the contacts' footprint only ±35 mm about its centroid (F1's and F2's
bars, 20 mm wide at ±25 mm), so the grasp may sit higher on the face: with the shoulders 0.35 m
above the face's centre, raising both palms by h brings the wrists closer (≈ 0.4 mm per mm).
Raising both palms together keeps the contact centres opposite each other on a vertical line
through the box's centre of mass, so gravity adds no moment about the squeeze axis (the moment
that made the box swing, `grasp` module docstring). `grasp_height` takes the lowest h in
[0, `RAISE_MAX`] that puts both wrists within `radius − REACH_MARGIN`; none: out of reach.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform

SIDES = ("left", "right")
RAISE_MAX = 0.05  # m: the footprint's top edge (35 mm above its centroid) stays 15 mm below the face's
RAISE_STEP = 0.001  # m
REACH_MARGIN = 0.003  # m short of the straight-elbow reach: the reach converges slowly at the singularity
# m more for a pose to count as inside the stated workspace: the reach aims at the stereo estimate,
# off by up to 2.8 mm over a measured sweep, so a pose at the limit may be out of reach as seen
ESTIMATE_MARGIN = 0.003


@dataclass(frozen=True)
class ArmReach:
    """Each arm's shoulder centre in the world (p_WS), its wrist centre in the palm frame (p_PC),
    and the largest shoulder-to-wrist distance its elbow allows (m)."""

    p_WS: dict[str, np.ndarray]
    p_PC: dict[str, np.ndarray]
    radius: float

    def wrist_distances(self, palm_targets: list[RigidTransform]) -> dict[str, float]:
        """|p_SC| of each arm with its palm at its target X_WP (left, right)."""
        return {side: float(np.linalg.norm(X_WP @ self.p_PC[side] - self.p_WS[side]))
                for side, X_WP in zip(SIDES, palm_targets, strict=True)}


def arm_reach_of(plant, indices) -> ArmReach:
    """`ArmReach` from a finalized plant with Dexter in it (`station.DexterIndices`)."""
    context = plant.CreateDefaultContext()
    world = plant.world_frame()
    p_WS, p_PC = {}, {}
    for side in SIDES:
        arm, hand = indices.arm(side), indices.hand(side)
        shoulder = plant.GetFrameByName("link2", arm)  # J1's and J2's axes meet at its origin
        wrist = plant.GetFrameByName("link6", arm)  # J5's, J6's and J7's meet at its origin
        p_WS[side] = plant.CalcRelativeTransform(context, world, shoulder).translation()
        p_PC[side] = plant.CalcRelativeTransform(
            context, plant.GetFrameByName("palm_surface", hand), wrist).translation()
    arm = indices.arm("left")
    elbow = plant.GetJointByName("j4", arm)
    shoulder, wrist = plant.GetFrameByName("link2", arm), plant.GetFrameByName("link6", arm)
    radius = 0.0
    for angle in np.linspace(elbow.position_lower_limits()[0], elbow.position_upper_limits()[0], 2001):
        elbow.set_angle(context, angle)
        radius = max(radius, float(np.linalg.norm(
            plant.CalcRelativeTransform(context, shoulder, wrist).translation())))
    return ArmReach(p_WS, p_PC, radius)


@dataclass(frozen=True)
class GraspHeight:
    """The palms' targets at the chosen height on the face, and whether both wrists reach them."""

    targets: list[RigidTransform]
    raise_m: float
    wrist_distances: dict[str, float]
    reachable: bool
    radius: float  # m, `ArmReach.radius`
    margin: float  # m short of it that counted as reachable

    def failure(self) -> str:
        """The `reason` when out of reach ("" when reachable)."""
        if self.reachable:
            return ""
        side, distance = max(self.wrist_distances.items(), key=lambda item: item[1])
        return (f"out of reach: the {side} wrist would be {distance:.3f} m from its shoulder with the "
                f"palm {1e3 * self.raise_m:.0f} mm up the face (at most {self.radius - self.margin:.3f} m: "
                f"the WAM reaches {self.radius:.3f} m, less a {1e3 * self.margin:.0f} mm margin)")


def grasp_height(targets_at, reach: ArmReach, margin: float = REACH_MARGIN) -> GraspHeight:
    """The lowest raise h ∈ [0, RAISE_MAX] (RAISE_STEP apart) at which both wrists lie within
    ``reach.radius − margin``; `targets_at(h)` gives the palms' targets at h."""
    limit = reach.radius - margin
    for h in np.arange(0.0, RAISE_MAX + 0.5 * RAISE_STEP, RAISE_STEP):
        targets = targets_at(float(h))
        distances = reach.wrist_distances(targets)
        if max(distances.values()) <= limit:
            return GraspHeight(targets, float(h), distances, True, reach.radius, margin)
    return GraspHeight(targets, float(h), distances, False, reach.radius, margin)
