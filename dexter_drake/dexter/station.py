"""Dexter's station diagram: plant, scene graph, joint-level control and exported ports.

The station hides the plumbing so that experiments read as the experiment (the HardwareStation
pattern of RussTedrake/manipulation). Inside:

- a `MultibodyPlant` built from the scenario's ``plant_config`` (a `MultibodyPlantConfig`; by
  default discrete at 5 ms, SAP, ``hydroelastic_with_fallback``) holding Dexter, the table and the
  scenario's objects;
- arms and head track a commanded joint velocity: a `DiscreteTimeIntegrator` turns it into a
  desired position, and the plant's implicit joint PD (``drake:controller_gains`` in the SDF)
  tracks (q_d, v_cmd), with gravity compensation from `InverseDynamics` on a robot-only plant as
  the feed-forward — all Drake systems, no Python in the plant's loop;
- hands track commanded positions of their 4 actuated joints with the same implicit PD.

Exported input ports: ``joint_velocity_command`` (16: left arm j1..j7, right arm j1..j7, head pan,
tilt; rad/s), ``hand_position_command`` (8: left then right hand, each f1_spread, f1_proximal,
f2_proximal, f3_proximal; rad). Output ports: ``state`` (the plant's full state), ``desired_positions``
(the integrated command, 16), ``contact_results``, ``query_object``, ``body_poses``; with
``scenario.cameras`` also ``left_camera_rgb`` and ``right_camera_rgb`` (ImageRgba8U, 640×480, rendered
on demand by `RgbdSensor`s on the head's camera frames, dexter/cameras.py).

The box carries the scenario's ``barcode`` on its robot-facing side (dexter/labelled_box.py).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
from pydrake.geometry import (
    CollisionFilterDeclaration,
    GeometrySet,
    Meshcat,
    MeshcatVisualizer,
    SceneGraph,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlant
from pydrake.multibody.tree import RigidBody
from pydrake.systems.controllers import InverseDynamics
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource,
    Demultiplexer,
    DiscreteTimeIntegrator,
    MatrixGain,
    Multiplexer,
    PassThrough,
)

from dexter_drake.dexter.cameras import CAMERA_NAMES, add_camera
from dexter_drake.dexter.labelled_box import add_labelled_box
from dexter_drake.dexter.models import add_package
from dexter_drake.dexter.paths import MODELS_DIR
from dexter_drake.dexter.robot import (
    ARMS,
    COMMANDED_JOINT_COUNT,
    HANDS,
    DexterIndices,
    find_model_instance,
)
from dexter_drake.dexter.scenario import TABLE_CENTRE_XY, TABLE_TOP_Z, Scenario
from dexter_drake.errors import DexterDrakeError
from dexter_drake.perception.barcodes import Pattern, label_pattern

DEXTER_URL = "package://dexter_models/dexter.sdf"


@dataclass
class Station:
    """The built station and the handles a caller needs."""

    diagram: Diagram
    plant: MultibodyPlant
    scene_graph: SceneGraph
    indices: DexterIndices
    scenario: Scenario
    integrator: DiscreteTimeIntegrator
    box: RigidBody | None
    small_object: RigidBody | None
    # InverseDynamics keeps only a pointer to its robot-only plant: the station must own it.
    control_plant: MultibodyPlant
    # The RgbdSensors by camera frame name ("left_camera", "right_camera"); empty without cameras.
    cameras: dict = field(default_factory=dict)
    label: Pattern | None = None  # the barcode on the box
    visualizer: MeshcatVisualizer | None = None  # when built with a Meshcat

    def initial_commanded_positions(self) -> np.ndarray:
        s = self.scenario
        return np.array([*s.left_arm_q, *s.right_arm_q, *s.head_q], dtype=float)

    def create_context(self) -> Context:
        """A diagram context whose joint-velocity integrator starts at the scenario's posture.

        (The plant's default positions already are the scenario's; the integrator's are not,
        and a zero desired position would swing the arms.)
        """
        context = self.diagram.CreateDefaultContext()
        self.reset_integrator(context)
        return context

    def reset_integrator(self, context: Context) -> None:
        """Make the commanded positions equal the plant's current ones (no jump on the next step).

        `context` is the root context of any diagram that contains this station.
        """
        plant_context = self.plant.GetMyContextFromRoot(context)
        q = self.plant.GetPositions(plant_context)[self.indices.commanded_q]
        self.integrator.set_integral_value(
            self.integrator.GetMyMutableContextFromRoot(context), q
        )


class ModelError(DexterDrakeError, RuntimeError):
    """A robot or object model that does not parse."""


def add_dexter(plant: MultibodyPlant, model: str = DEXTER_URL) -> None:
    """Parse Dexter (torso, arms, hands, head) into `plant` (not yet finalized).

    `model` is a ``package://`` URL or a file path. A model that does not parse raises
    ModelError with the parser's first line.
    """
    parser = Parser(plant)
    add_package(parser)
    try:
        if model.startswith("package://"):
            parser.AddModels(url=model)
        else:
            parser.AddModels(file_name=model)
    except RuntimeError as e:
        raise ModelError(f"cannot load robot model {model}: {_first_line(e)}") from None


def _first_line(error: Exception) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def table_sdf(friction_scale: float) -> str:
    """table.sdf's text with its friction coefficients multiplied by `friction_scale`."""
    text = (MODELS_DIR / "table.sdf").read_text()
    def scaled(m: re.Match) -> str:
        return f"<drake:{m.group(1)}>{float(m.group(2)) * friction_scale!r}</drake:{m.group(1)}>"
    return re.sub(r"<drake:(mu_dynamic|mu_static)>([0-9.eE+-]+)</drake:\1>", scaled, text)


def _add_objects(plant: MultibodyPlant, scenario: Scenario) -> tuple[RigidBody | None, ...]:
    parser = Parser(plant)
    add_package(parser)
    table = parser.AddModelsFromString(table_sdf(scenario.table_friction_scale), "sdf")[0] \
        if scenario.table_friction_scale != 1.0 else parser.AddModels(url="package://dexter_models/table.sdf")[0]
    plant.WeldFrames(
        plant.world_frame(),
        plant.GetFrameByName("top", table),
        RigidTransform([*TABLE_CENTRE_XY, TABLE_TOP_Z]),
    )
    box = small = None
    if scenario.box:
        instance = add_labelled_box(parser, label_pattern(scenario.barcode, scenario.barcode_candidates),
                                    scenario.box_mass_kg)
        box = plant.GetBodyByName("box", instance)
        plant.SetDefaultFloatingBaseBodyPose(
            box, RigidTransform(RotationMatrix.MakeZRotation(scenario.box_yaw),
                                scenario.box_position)
        )
    if scenario.small_object:
        instance = parser.AddModels(url="package://dexter_models/small_object.sdf")[0]
        small = plant.GetBodyByName("small_object", instance)
        plant.SetDefaultFloatingBaseBodyPose(
            small, RigidTransform(RotationMatrix.MakeZRotation(scenario.small_object_yaw),
                                  scenario.small_object_position))
    return box, small


def _filter_self_collisions(plant: MultibodyPlant, scene_graph: SceneGraph) -> None:
    """Exclude contact between links that touch by design.

    Each arm with its hand is one group (the capsules of neighbouring links overlap at the
    joints); the torso, the arm bases, the shoulders and the head form another.
    """
    def bodies(instance):
        return [plant.get_body(i) for i in plant.GetBodyIndices(instance)]

    idx = DexterIndices.from_plant(plant)
    inner = [plant.GetBodyByName("torso")] + bodies(idx.head)
    for side in ("left", "right"):
        group = bodies(idx.arm(side)) + bodies(idx.hand(side))
        scene_graph_filter(plant, scene_graph, group)
        inner += [plant.GetBodyByName(n, idx.arm(side)) for n in ("wam_base", "link1", "link2")]
    scene_graph_filter(plant, scene_graph, inner)


def scene_graph_filter(plant: MultibodyPlant, scene_graph: SceneGraph, group: list) -> None:
    geometries: GeometrySet = plant.CollectRegisteredGeometries(group)
    scene_graph.collision_filter_manager().Apply(
        CollisionFilterDeclaration().ExcludeWithin(geometries)
    )


def _robot_state_selector(plant: MultibodyPlant, control_plant: MultibodyPlant) -> np.ndarray:
    """Matrix S with x_robot = S x, mapping the full plant's state to the robot-only plant's."""
    S = np.zeros((control_plant.num_multibody_states(), plant.num_multibody_states()))
    nq, nv = plant.num_positions(), plant.num_velocities()
    cq, cv = control_plant.num_positions(), control_plant.num_velocities()
    for joint_index in control_plant.GetJointIndices():
        joint = control_plant.get_joint(joint_index)
        if joint.num_positions() == 0:
            continue
        instance_name = control_plant.GetModelInstanceName(joint.model_instance())
        full = plant.GetJointByName(joint.name(), plant.GetModelInstanceByName(instance_name))
        for k in range(joint.num_positions()):
            S[joint.position_start() + k, full.position_start() + k] = 1.0
        for k in range(joint.num_velocities()):
            S[cq + joint.velocity_start() + k, nq + full.velocity_start() + k] = 1.0
    assert cq + cv == S.shape[0] and nq + nv == S.shape[1]
    return S


def _gravity_to_actuation(plant: MultibodyPlant, control_plant: MultibodyPlant) -> np.ndarray:
    """Matrix G with u_ff = G τ_g: gravity torques of the arm and head joints onto their actuators.

    The hands get none: their implicit PD holds the light fingers, and their coupled joints have
    no one-to-one actuator.
    """
    idx = DexterIndices.from_plant(plant)
    G = np.zeros((plant.num_actuated_dofs(), control_plant.num_velocities()))
    gravity_compensated = {idx.left_arm, idx.right_arm, idx.head}
    for a in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(a)
        joint = actuator.joint()
        if joint.model_instance() not in gravity_compensated:
            continue
        name = plant.GetModelInstanceName(joint.model_instance())
        control_joint = control_plant.GetJointByName(
            joint.name(), control_plant.GetModelInstanceByName(name)
        )
        G[actuator.input_start(), control_joint.velocity_start()] = 1.0
    return G


def build_station(scenario: Scenario | None = None, meshcat: Meshcat | None = None) -> Station:
    """Build Dexter's station diagram for `scenario` (defaults: box on the table, ROM-centre posture)."""
    scenario = scenario or Scenario()
    scenario.validate()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(scenario.plant_config, builder)
    add_dexter(plant, scenario.robot_model)
    box, small = _add_objects(plant, scenario)
    plant.Finalize()
    try:
        idx = DexterIndices.from_plant(plant)
    except (ValueError, RuntimeError) as e:
        raise ModelError(f"robot model {scenario.robot_model} is not Dexter: {_first_line(e)}") from None
    for side, q in (("left", scenario.left_arm_q), ("right", scenario.right_arm_q)):
        plant.SetDefaultPositions(idx.arm(side), q)
    plant.SetDefaultPositions(idx.head, scenario.head_q)
    _filter_self_collisions(plant, scene_graph)

    # Arms and head: integrate the commanded velocity into a desired position.
    n = COMMANDED_JOINT_COUNT
    velocity_command = builder.AddNamedSystem("velocity_command", PassThrough(n))
    integrator = builder.AddNamedSystem(
        "joint_velocity_integrator", DiscreteTimeIntegrator(n, scenario.time_step)
    )
    builder.Connect(velocity_command.get_output_port(), integrator.get_input_port())
    sizes = [7, 7, 2]
    q_split = builder.AddSystem(Demultiplexer(sizes))
    v_split = builder.AddSystem(Demultiplexer(sizes))
    builder.Connect(integrator.get_output_port(), q_split.get_input_port())
    builder.Connect(velocity_command.get_output_port(), v_split.get_input_port())
    for k, instance in enumerate((idx.left_arm, idx.right_arm, idx.head)):
        desired = builder.AddSystem(Multiplexer([sizes[k], sizes[k]]))
        builder.Connect(q_split.get_output_port(k), desired.get_input_port(0))
        builder.Connect(v_split.get_output_port(k), desired.get_input_port(1))
        builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(instance))

    # Hands: commanded positions, zero desired velocity.
    hand_command = builder.AddNamedSystem("hand_command", PassThrough(8))
    hand_split = builder.AddSystem(Demultiplexer([4, 4]))
    builder.Connect(hand_command.get_output_port(), hand_split.get_input_port())
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(4)))
    for k, name in enumerate(HANDS):
        instance = find_model_instance(plant, name)
        desired = builder.AddSystem(Multiplexer([4, 4]))
        builder.Connect(hand_split.get_output_port(k), desired.get_input_port(0))
        builder.Connect(zero.get_output_port(), desired.get_input_port(1))
        builder.Connect(desired.get_output_port(), plant.get_desired_state_input_port(instance))

    # Gravity compensation as the PD's feed-forward, from a robot-only plant.
    control_plant = MultibodyPlant(scenario.time_step)
    add_dexter(control_plant, scenario.robot_model)
    control_plant.Finalize()
    gravity = builder.AddNamedSystem(
        "gravity_compensation",
        InverseDynamics(control_plant, InverseDynamics.InverseDynamicsMode.kGravityCompensation),
    )
    select = builder.AddSystem(MatrixGain(_robot_state_selector(plant, control_plant)))
    to_actuation = builder.AddSystem(MatrixGain(_gravity_to_actuation(plant, control_plant)))
    builder.Connect(plant.get_state_output_port(), select.get_input_port())
    builder.Connect(select.get_output_port(), gravity.get_input_port_estimated_state())
    builder.Connect(gravity.get_output_port_generalized_force(), to_actuation.get_input_port())
    builder.Connect(to_actuation.get_output_port(), plant.get_actuation_input_port())

    cameras = _add_cameras(builder, plant, scene_graph, idx) if scenario.cameras else {}

    visualizer = None
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat)

    builder.ExportInput(velocity_command.get_input_port(), "joint_velocity_command")
    builder.ExportInput(hand_command.get_input_port(), "hand_position_command")
    builder.ExportOutput(plant.get_state_output_port(), "state")
    builder.ExportOutput(integrator.get_output_port(), "desired_positions")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    for name, sensor in cameras.items():
        builder.ExportOutput(sensor.color_image_output_port(), f"{name}_rgb")
    diagram = builder.Build()
    diagram.set_name("dexter_station")
    label = label_pattern(scenario.barcode, scenario.barcode_candidates) if box is not None else None
    return Station(diagram, plant, scene_graph, idx, scenario, integrator, box, small, control_plant,
                   cameras, label, visualizer)


def _add_cameras(builder: DiagramBuilder, plant: MultibodyPlant, scene_graph: SceneGraph,
                 idx: DexterIndices) -> dict:
    """An RgbdSensor on each of the head's camera frames (X_PC: the frame's pose on its body)."""
    cameras = {}
    for name in CAMERA_NAMES:
        frame = plant.GetFrameByName(name, idx.head)
        parent = plant.GetBodyFrameIdOrThrow(frame.body().index())
        cameras[name] = add_camera(builder, scene_graph, parent,
                                   frame.GetFixedPoseInBodyFrame(), name)
    return cameras


__all__ = ["ARMS", "ModelError", "Station", "build_station", "add_dexter"]
