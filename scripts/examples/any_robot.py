"""The paper's φ_rom ◁ φ_kc ◁ φ_pos on a robot nobody here wrote: a Franka Panda, played in Meshcat.

The control basis is a library for any MultibodyPlant: each primitive is built from the plant, the
joints it commands (the columns of every J, in this order) and the frames it needs. The law string
composes them in strict priority; the hand reaches its target while the arm's manipulability and
range of motion improve in the nullspace of the reach.

    pip install -e ".[robots]"              # example-robot-data: the Panda's URDF
    python scripts/examples/any_robot.py --out panda.html
"""

import argparse

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import MeshcatVisualizer, SceneGraph
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantValueSource, LogVectorOutput
from pydrake.systems.rendering import MultibodyPositionToGeometryPose

from dexter_drake.app.playback import Recorder, start_meshcat
from dexter_drake.control import (
    CommandedJoints,
    ManipulabilityController,
    PointTarget,
    PositionController,
    RangeOfMotionController,
    add_law,
    parse_law,
)
from dexter_drake.control.drivers import CommandIntegrator
from dexter_drake.robots.loading import example_robot, load_robot

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--out", default="panda_reach.html", help="playback HTML to write")
parser.add_argument("--duration", type=float, default=4.0)
args = parser.parse_args()

# The model: parsed with Drake's Parser and a package map, its root link welded to the world.
path, packages, _ = example_robot("panda")
scene_graph = SceneGraph()
robot = load_robot(path, packages, scene_graph)
plant = robot.plant
joints = CommandedJoints.of(plant, [f"panda_joint{i}" for i in range(1, 8)])
hand = plant.GetFrameByName("panda_hand_tcp")
target = RigidTransform([0.45, -0.25, 0.35])

# The primitives and the law, most subordinate first: rom ◁ kc ◁ pos.
period = 0.01
builder = DiagramBuilder()
builder.AddSystem(scene_graph)
primitives = {
    "pos": PositionController(plant, joints, [PointTarget(hand)], max_speed=0.5),
    "kc": ManipulabilityController(plant, joints, [hand], gain=5.0),
    "rom": RangeOfMotionController(plant, joints),
}
q0 = plant.GetPositions(plant.CreateDefaultContext())
q0[joints.q] = (joints.lower_limits() + joints.upper_limits()) / 2  # mid-range start
integrator = builder.AddSystem(CommandIntegrator(plant, joints, q0, period))  # q += T·q̇
for primitive in primitives.values():
    builder.AddSystem(primitive)
    builder.Connect(integrator.GetOutputPort("state"), primitive.GetInputPort("state"))
reference = builder.AddSystem(ConstantValueSource(AbstractValue.Make([target])))  # X_WT per target
builder.Connect(reference.get_output_port(), primitives["pos"].GetInputPort("reference"))
composer = add_law(builder, parse_law("rom <| kc <| pos"), primitives, v_max=joints.velocity_limits(),
                   joint_limits=(joints.lower_limits(), joints.upper_limits(), period))
builder.Connect(composer.GetOutputPort("velocity"), integrator.GetInputPort("velocity"))
builder.Connect(integrator.GetOutputPort("commanded_positions"), composer.GetInputPort("positions"))
logger = LogVectorOutput(integrator.GetOutputPort("commanded_positions"), builder, period)
kappa_log = LogVectorOutput(primitives["kc"].GetOutputPort("value"), builder, period)

# Geometry follows the integrated positions; Meshcat records the run.
to_pose = builder.AddSystem(MultibodyPositionToGeometryPose(plant))
builder.Connect(integrator.GetOutputPort("positions"), to_pose.get_input_port())
builder.Connect(to_pose.get_output_port(), scene_graph.get_source_pose_port(plant.get_source_id()))
meshcat = start_meshcat()
visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)
diagram = builder.Build()

context = diagram.CreateDefaultContext()
recorder = Recorder(meshcat, visualizer)
recorder.start()
Simulator(diagram, context).AdvanceTo(args.duration)
written = recorder.save(args.out)

q_end = logger.FindLog(context).data()[:, -1]
plant_context = plant.CreateDefaultContext()
plant.SetPositions(plant_context, integrator.full_positions(q_end))
error = np.linalg.norm(hand.CalcPoseInWorld(plant_context).translation() - target.translation())
kappa = kappa_log.FindLog(context).data()[0]
print(f"law {composer.level_names[::-1]} (most subordinate first) on the Panda: hand "
      f"{1000 * error:.4f} mm from the target after {args.duration:g} s, kappa_m {kappa[0]:.4f} -> "
      f"{kappa[-1]:.4f}")
print(f"wrote {written}")
