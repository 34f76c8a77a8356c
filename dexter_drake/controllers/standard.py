"""The paper's primitives with their standard settings, by name — what a law string refers to.

`standard_primitive(name, station)` builds φ_name for Dexter: φ_kc on the mean κ_m of both arms,
φ_rom on the 14 arm joints, φ_pos on both palms (reference poses on its ``reference`` input),
φ_vc on a point held in the left hand with every arm and head joint, φ_obs on the scene graph's
signed distances, φ_wc on the contacts with the box. Experiments that need other settings build
the primitive classes directly.
"""

from __future__ import annotations

from dexter_drake.controllers.collision import CollisionAvoidance
from dexter_drake.controllers.law import PRIMITIVE_NAMES, LawError
from dexter_drake.controllers.localizability import VisualConditioningController
from dexter_drake.controllers.manipulability import ManipulabilityController
from dexter_drake.controllers.position import PointTarget, PositionController
from dexter_drake.controllers.primitive import Primitive
from dexter_drake.controllers.range_of_motion import RangeOfMotionController
from dexter_drake.robot import find_model_instance

BOTH_PALMS = [
    PointTarget("left_hand", "palm_surface", orientation=True),
    PointTarget("right_hand", "palm_surface", orientation=True),
]


def standard_primitive(name: str, station) -> Primitive:
    """φ_name with the standard settings, for `station`'s plant."""
    plant = station.plant
    if name == "kc":
        return ManipulabilityController(plant, "both")
    if name == "rom":
        return RangeOfMotionController(plant)
    if name == "pos":
        return PositionController(plant, BOTH_PALMS)
    if name == "vc":
        frame = plant.GetFrameByName("grasp_point", find_model_instance(plant, "left_hand"))
        return VisualConditioningController(plant, frame, [0.0, 0.0, 0.0])
    if name == "obs":
        return CollisionAvoidance(plant)
    if name == "wc":
        from dexter_drake.controllers.wrench_closure import WrenchClosure

        return WrenchClosure(plant, station.scene_graph.model_inspector(), station.box)
    if name in PRIMITIVE_NAMES:
        raise LawError(f"controller '{name}' has no standard construction")
    raise LawError(f"unknown controller '{name}' (known: {', '.join(PRIMITIVE_NAMES)})")
