"""A dynamic `MultibodyPlant` in the loop: the law's velocity through `add_velocity_driver`.

Needs the optional extra ``[robots]`` (example-robot-data) for the Panda; a few seconds.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.all import (
    AbstractValue,
    ConstantValueSource,
    DiagramBuilder,
    LogVectorOutput,
    RigidTransform,
    Simulator,
)

from dexter_drake.control import (
    CommandedJoints,
    ManipulabilityController,
    PointTarget,
    PositionController,
    RangeOfMotionController,
    add_law,
    parse_law,
)
from dexter_drake.control.drivers.velocity_driver import add_velocity_driver
from dexter_drake.robots.loading import example_robot, example_robot_data_dir, load_robot

pytestmark = pytest.mark.skipif(example_robot_data_dir() is None,
                                reason="example-robot-data not installed (pip install -e '.[robots]')")


def test_panda_with_dynamics_and_gravity_reaches_under_the_default_law():
    """A discrete (1 ms) Panda with gravity, driven by PID + inverse dynamics on the held and
    integrated command of rom ◁ kc ◁ pos at T = 10 ms: the hand ends within 1 mm of a reachable
    target after 4 s (measured 0.001 mm), the law is solved once per period only, and the
    fingers (not commanded) stay where they started."""
    plant = load_robot(*example_robot("panda")[:2], time_step=1e-3).plant
    assert plant.gravity_field().gravity_vector()[2] == pytest.approx(-9.81)
    joints = CommandedJoints.of(plant, [f"panda_joint{i}" for i in range(1, 8)])
    q0 = plant.GetDefaultPositions()
    q0[joints.q] = (joints.lower_limits() + joints.upper_limits()) / 2
    plant.SetDefaultPositions(q0)
    builder, T = DiagramBuilder(), 0.01
    builder.AddSystem(plant)
    driver = add_velocity_driver(builder, plant, joints, T)
    hand = plant.GetFrameByName("panda_hand_tcp")
    primitives = {"pos": PositionController(plant, joints, [PointTarget(hand)], max_speed=0.5),
                  "kc": ManipulabilityController(plant, joints, [hand]),
                  "rom": RangeOfMotionController(plant, joints)}
    for primitive in primitives.values():
        builder.AddSystem(primitive)
        builder.Connect(plant.get_state_output_port(), primitive.GetInputPort("state"))
    target = builder.AddSystem(ConstantValueSource(AbstractValue.Make([RigidTransform([0.4, 0.2, 0.5])])))
    builder.Connect(target.get_output_port(), primitives["pos"].GetInputPort("reference"))
    law = add_law(builder, parse_law("rom <| kc <| pos"), primitives, v_max=joints.velocity_limits())
    builder.Connect(law.velocity_output, driver.velocity_input)
    distance = LogVectorOutput(primitives["pos"].GetOutputPort("value"), builder, T)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    solves = []
    solve = law.solve
    law.solve = lambda c: solves.append(c.get_time()) or solve(c)
    Simulator(diagram, context).AdvanceTo(4.0)
    d = distance.FindLog(context).data()[0]
    assert d[0] > 0.1 and d[-1] < 1e-3
    ticks = np.array(solves) / T
    assert np.abs(ticks - np.round(ticks)).max() < 1e-9
    q = plant.GetPositions(plant.GetMyContextFromRoot(context))
    np.testing.assert_allclose(q[7:], q0[7:], atol=1e-6)
    with pytest.raises(ValueError, match="period must be positive"):
        add_velocity_driver(DiagramBuilder(), plant, joints, 0.0)
