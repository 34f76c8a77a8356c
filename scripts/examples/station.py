"""Build Dexter's station, command a joint velocity for a second, and look at the result.

    python scripts/examples/station.py
"""

import numpy as np
from pydrake.systems.analysis import Simulator

from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import build_station

station = build_station(Scenario(box_position=[0.62, 0.02, 0.80]))
context = station.create_context()
velocity = np.zeros(16)
velocity[15] = 0.2  # tilt the head down at 0.2 rad/s
station.diagram.GetInputPort("joint_velocity_command").FixValue(context, velocity)
station.diagram.GetInputPort("hand_position_command").FixValue(context, np.tile([0, 1.0, 1.0, 1.0], 2))
Simulator(station.diagram, context).AdvanceTo(1.0)

plant, plant_context = station.plant, station.plant.GetMyContextFromRoot(context)
tilt = plant.GetJointByName("tilt", station.indices.head).get_angle(plant_context)
print(f"head tilt after 1 s: {tilt:.3f} rad (started at {station.scenario.head_q[1]:.3f})")
print("box at", plant.EvalBodyPoseInWorld(plant_context, station.box).translation().round(4))
