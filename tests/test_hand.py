"""The BarrettHand model: names, published numbers, couplers in simulation, compliant pads."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.geometry import Role
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from dexter_drake.dexter.models import BARRETT_HAND_URL, add_package
from dexter_drake.dexter.paths import MODELS_DIR, package_xml

JOINTS = (
    "f1_spread", "f2_spread",
    "f1_proximal", "f1_distal", "f2_proximal", "f2_distal", "f3_proximal", "f3_distal",
)  # fmt: skip
ACTUATED = ("f1_spread", "f1_proximal", "f2_proximal", "f3_proximal")
# docs/models.md (BarrettHand spec): spread 0-180°, proximal 0-140°, distal 0-48°.
RANGES = {
    "spread": (0.0, np.pi),
    "proximal": (0.0, np.deg2rad(140)),
    "distal": (0.0, np.deg2rad(48)),
}
# docs/models.md (jhu-lcsr barrett_model): link masses, kg.
MASSES = {
    "palm": 0.506,
    **{f"f{n}_prox_link": 0.141 for n in (1, 2)},
    **{f"f{n}_med_link": 0.062 for n in (1, 2, 3)},
    **{f"f{n}_dist_link": 0.041 for n in (1, 2, 3)},
}

# A free box between the fingertip pads, for the squeeze test (rigid hydroelastic, 0.2 kg).
BOX_SDF = """<?xml version="1.0"?>
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="box">
    <link name="box">
      <inertial><mass>0.2</mass>
        <inertia><ixx>1.0e-4</ixx><iyy>1.3e-4</iyy><izz>1.7e-4</izz>
          <ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial>
      <collision name="collision">
        <geometry><box><size>0.08 0.06 0.04</size></box></geometry>
        <drake:proximity_properties>
          <drake:rigid_hydroelastic/>
          <drake:mu_dynamic>1.0</drake:mu_dynamic><drake:mu_static>1.1</drake:mu_static>
        </drake:proximity_properties>
      </collision>
    </link>
  </model>
</sdf>
"""


def build_welded_hand(q_desired, with_box=False):
    """Diagram of the hand, `mount` welded to the world (approach axis up), its implicit PD held at
    the actuated positions `q_desired` (plant actuator order) with zero desired velocity."""
    builder = DiagramBuilder()
    config = MultibodyPlantConfig(
        time_step=1e-3,
        discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback",
    )
    plant, scene_graph = AddMultibodyPlant(config, builder)
    parser = Parser(plant)
    add_package(parser)
    (hand,) = parser.AddModels(url=BARRETT_HAND_URL)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("mount", hand))
    if with_box:
        parser.AddModelsFromString(BOX_SDF, "sdf")
    plant.Finalize()
    x_desired = np.concatenate([q_desired, np.zeros(len(q_desired))])
    source = builder.AddSystem(ConstantVectorSource(x_desired))
    builder.Connect(source.get_output_port(), plant.get_desired_state_input_port(hand))
    return builder.Build(), plant, scene_graph, hand


@pytest.fixture(scope="module")
def closed_hand():
    """The hand after 1.5 s with gravity, commanded to spread 0.8 and proximal 1.5 rad."""
    q_desired = np.array([0.8, 1.5, 1.5, 1.5])
    diagram, plant, _, hand = build_welded_hand(q_desired)
    simulator = Simulator(diagram)
    simulator.AdvanceTo(1.5)
    context = plant.GetMyContextFromRoot(simulator.get_context())
    q = {name: plant.GetJointByName(name, hand).GetOnePosition(context) for name in JOINTS}
    return q, plant.GetVelocities(context, hand), q_desired


def test_package_paths():
    assert package_xml().is_file()
    assert (MODELS_DIR / "barrett_hand.sdf").is_file()


def test_joints_actuators_ranges_masses():
    _, plant, _, hand = build_welded_hand(np.zeros(4))
    revolute = [
        plant.get_joint(j).name()
        for j in plant.GetJointIndices(hand)
        if plant.get_joint(j).num_positions() == 1
    ]
    assert sorted(revolute) == sorted(JOINTS)
    assert plant.num_actuated_dofs(hand) == 4
    actuated = [
        plant.get_joint_actuator(a).joint().name() for a in plant.GetJointActuatorIndices(hand)
    ]
    assert tuple(actuated) == ACTUATED
    for name in JOINTS:
        joint = plant.GetJointByName(name, hand)
        lower, upper = RANGES[name.split("_")[1]]
        np.testing.assert_allclose(joint.position_lower_limits(), [lower], atol=1e-12)
        np.testing.assert_allclose(joint.position_upper_limits(), [upper], atol=1e-12)
    for name, mass in MASSES.items():
        assert plant.GetBodyByName(name, hand).default_mass() == pytest.approx(mass)
    total = sum(plant.get_body(b).default_mass() for b in plant.GetBodyIndices(hand))
    assert total == pytest.approx(1.097)
    for frame, z in (("mount", 0.0), ("palm_surface", 0.08), ("grasp_point", 0.12)):
        X_PF = plant.GetFrameByName(frame, hand).GetFixedPoseInBodyFrame()
        np.testing.assert_allclose(X_PF.translation(), [0, 0, z], atol=1e-12)


def test_couplers_hold_in_simulation(closed_hand):
    q, v, q_desired = closed_hand
    assert np.all(np.isfinite(list(q.values()))) and np.all(np.isfinite(v))
    assert np.max(np.abs(v)) < 1e-3
    assert q["f2_spread"] == pytest.approx(q["f1_spread"], abs=1e-3)
    assert q["f1_spread"] == pytest.approx(q_desired[0], abs=0.03)
    for n, target in zip((1, 2, 3), q_desired[1:], strict=True):
        assert q[f"f{n}_proximal"] == pytest.approx(target, abs=0.03)
        assert q[f"f{n}_distal"] == pytest.approx(q[f"f{n}_proximal"] / 3, abs=1e-3)


def test_closing_curls_fingers_towards_the_centre_line():
    """A small positive proximal angle moves every fingertip towards the palm's centre line y=0,
    and positive spread swings F1 to +x, F2 to -x."""
    _, plant, _, hand = build_welded_hand(np.zeros(4))
    context = plant.CreateDefaultContext()

    def tips():
        return {
            n: plant.CalcPointsPositions(
                context, plant.GetFrameByName(f"f{n}_dist_link", hand),
                [0, 0, 0.05], plant.world_frame(),
            ).ravel()
            for n in (1, 2, 3)
        }  # fmt: skip

    open_tips = tips()
    for n in (1, 2, 3):
        plant.GetJointByName(f"f{n}_proximal", hand).set_angle(context, 0.3)
    closed_tips = tips()
    for n in (1, 2, 3):
        assert abs(closed_tips[n][1]) < abs(open_tips[n][1])
        plant.GetJointByName(f"f{n}_proximal", hand).set_angle(context, 0.0)
    plant.GetJointByName("f1_spread", hand).set_angle(context, np.pi / 2)
    plant.GetJointByName("f2_spread", hand).set_angle(context, np.pi / 2)
    spread_tips = tips()
    assert spread_tips[1][0] > open_tips[1][0] + 0.04
    assert spread_tips[2][0] < open_tips[2][0] - 0.04


def test_pads_are_compliant_hydroelastic():
    _, _, scene_graph, hand = build_welded_hand(np.zeros(4))
    inspector = scene_graph.model_inspector()
    compliant = []
    for geometry_id in inspector.GetAllGeometryIds(Role.kProximity):
        properties = inspector.GetProximityProperties(geometry_id)
        if properties.HasProperty("hydroelastic", "compliance_type"):
            compliant.append(inspector.GetName(geometry_id))
    # Palm pad, three fingertip pads, and the knuckle tops (F3's on the palm, F1/F2's proximal
    # links), which stand proud of the palm and take a palm-opposition grasp's load.
    assert sorted(compliant) == sorted(
        ["barrett_hand::palm_pad_collision", "barrett_hand::f3_knuckle_collision"]
        + ["barrett_hand::pad_collision"] * 3 + ["barrett_hand::collision"] * 2
    )


def test_squeeze_holds_a_box_against_gravity():
    """Fingertip pads pre-touching a 0.2 kg box; squeezing holds it up by hydroelastic friction."""
    # Proximal angle at which the pads (at |y| = 0.039 when open) meet the box's y = ±0.03 faces.
    q_touch = 0.085
    diagram, plant, _, hand = build_welded_hand(np.array([0.0, 0.25, 0.25, 0.25]), with_box=True)
    simulator = Simulator(diagram)
    context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
    for n in (1, 2, 3):
        plant.GetJointByName(f"f{n}_proximal", hand).set_angle(context, q_touch)
        plant.GetJointByName(f"f{n}_distal", hand).set_angle(context, q_touch / 3)
    box = plant.GetBodyByName("box")
    z0 = 0.0754 + 0.06994 + 0.03  # pad centre height, fingers straight
    plant.SetFreeBodyPose(context, box, RigidTransform([0, 0, z0]))
    simulator.AdvanceTo(1.0)
    p_WBox = plant.EvalBodyPoseInWorld(context, box).translation()
    assert np.all(np.isfinite(p_WBox))
    assert abs(p_WBox[2] - z0) < 0.01
    contacts = plant.get_contact_results_output_port().Eval(context)
    assert contacts.num_hydroelastic_contacts() >= 3
