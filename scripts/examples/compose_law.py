"""Compose a control law with the subject-to operator and run it on the station.

φ_kc ◁ φ_pos: the left flange goes to a target while the arm's manipulability is raised in the
nullspace of that reach (the paper's Sec. IV, Eq. 9 without its other levels).

    python scripts/examples/compose_law.py
"""

from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

from dexter_drake.control.law import PrimitiveRegistry, parse_law
from dexter_drake.control.primitives import PointTarget
from dexter_drake.dexter.control import DexterControl
from dexter_drake.dexter.controlled_station import build_controlled_station

kc, pos = parse_law("kc"), parse_law("pos")
law = kc << pos  # the same as parse_law("kc <| pos"): pos is superior


def left_flange_pos(station):
    dexter = DexterControl(station.plant)  # Dexter's joints and frames
    return dexter.pos([PointTarget(dexter.flange("left"))])


# What each name of the law builds, for this experiment: the left arm's φ_kc and φ_pos.
primitives = PrimitiveRegistry({
    "kc": lambda station: DexterControl(station.plant).kc(arms="left"),
    "pos": left_flange_pos,
})


target = RigidTransform([0.55, 0.35, 1.0])
controlled = build_controlled_station({"kc<|pos": law}, primitives,
                                      references={"pos.reference": [target]})
context = controlled.create_context()
Simulator(controlled.diagram, context).AdvanceTo(4.0)

t, kappa = controlled.log(context, "kc")
_, distance = controlled.log(context, "pos")
print(f"law {law}: flange {1000 * distance[-1]:.2f} mm from the target, "
      f"kappa_m {kappa[0]:.4f} -> {kappa[-1]:.4f}")
