"""The station in closed loop: joint control holds a posture, tracks velocities, the box rests."""

from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import Simulator

from dexter_drake.dexter.robot import HANDS, find_model_instance
from dexter_drake.experiments.hold import arm_kinematics


def _simulate(station, duration, velocity=None, hands=None):
    context = station.create_context()
    station.diagram.GetInputPort("joint_velocity_command").FixValue(
        context, np.zeros(16) if velocity is None else velocity)
    station.diagram.GetInputPort("hand_position_command").FixValue(
        context, np.zeros(8) if hands is None else hands)
    plant_context = station.plant.GetMyContextFromRoot(context)
    chains = {s: arm_kinematics(station, s) for s in ("left", "right")}
    start = {s: c.point(plant_context).copy() for s, c in chains.items()}
    box_0 = station.plant.EvalBodyPoseInWorld(plant_context, station.box).translation().copy()
    simulator = Simulator(station.diagram, context)
    simulator.AdvanceTo(duration)
    end = {s: c.point(plant_context).copy() for s, c in chains.items()}
    box_1 = station.plant.EvalBodyPoseInWorld(plant_context, station.box).translation().copy()
    return context, start, end, box_1 - box_0


def test_posture_holds_and_box_stays_put(station):
    _, start, end, box_motion = _simulate(station, 2.0)
    for side in start:
        assert np.linalg.norm(end[side] - start[side]) < 1e-3
    assert np.linalg.norm(box_motion) < 1e-3


def test_commanded_velocity_is_tracked(station):
    """A constant joint-velocity command moves each joint by v·t (within the PD's lag)."""
    v = np.zeros(16)
    v[[0, 3, 8, 15]] = [0.2, -0.1, 0.15, 0.1]
    context, *_ = _simulate(station, 1.0, velocity=v)
    plant_context = station.plant.GetMyContextFromRoot(context)
    q = station.plant.GetPositions(plant_context)[station.indices.commanded_q]
    q0 = station.initial_commanded_positions()
    np.testing.assert_allclose(q - q0, v * 1.0, atol=5e-3)


def test_hand_couplings_hold_closing_on_nothing(station):
    """Closing on nothing: distal = proximal / 3 within 1e-3 rad, f2 spread follows f1."""
    command = np.tile([0.6, 1.2, 1.2, 1.2], 2)
    context, *_ = _simulate(station, 1.0, hands=command)
    plant = station.plant
    plant_context = plant.GetMyContextFromRoot(context)
    for hand in HANDS:
        instance = find_model_instance(plant, hand)
        angle = {n: plant.GetJointByName(n, instance).get_angle(plant_context)
                 for n in ("f1_spread", "f2_spread", "f1_proximal", "f1_distal", "f2_proximal",
                           "f2_distal", "f3_proximal", "f3_distal")}
        assert abs(angle["f2_spread"] - angle["f1_spread"]) < 1e-3
        for f in (1, 2, 3):
            assert abs(angle[f"f{f}_distal"] - angle[f"f{f}_proximal"] / 3) < 1e-3
            assert abs(angle[f"f{f}_proximal"] - 1.2) < 0.05


def test_wrench_closure_takes_its_gains_as_one_dataclass_and_its_hands_by_side(station):
    """φ_wc's parameters are a `WrenchClosureParameters` (field overrides by keyword), and its
    hands are the sides of the palms mapping, in order."""
    import pytest

    from dexter_drake.control import WrenchClosureParameters
    from dexter_drake.dexter.control import DexterControl

    dexter = DexterControl(station.plant)
    inspector = station.scene_graph.model_inspector()
    wc = dexter.wc(inspector, station.box, residual_bound_Nm=0.8)
    assert wc.all_sides == wc.sides == ("left", "right")
    assert wc.parameters == WrenchClosureParameters(residual_bound_Nm=0.8)
    assert wc.residual_bound_Nm == 0.8 and wc.squeeze_target == WrenchClosureParameters().squeeze_target
    one = dexter.wc(inspector, station.box, hands="right", parameters=WrenchClosureParameters(k_a=2.0))
    assert one.sides == ("right",) and one.k_a == 2.0 and not one.bimanual
    with pytest.raises(ValueError, match=r"one of \['left', 'right'\], got 'middle'"):
        dexter.wc(inspector, station.box, hands="middle")
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="squeeze_target"):
            WrenchClosureParameters(squeeze_target=bad)


def test_wrench_closures_moment_bound_is_what_friction_resists(station):
    """Bimanually ρ_m's bound is d·a, a the couple's force at which friction (μ·F_min/s) carries
    it and half the weight: μ from the box's and the pads' proximity properties, d the hands'
    contact centroids' distance along the squeeze; one hand, the fixed bound."""
    import pytest

    from dexter_drake.control.primitives.wrench_closure import _HandForces
    from dexter_drake.dexter.control import DexterControl

    dexter = DexterControl(station.plant)
    inspector = station.scene_graph.model_inspector()
    wc = dexter.wc(inspector, station.box)
    assert wc.friction == pytest.approx(2 * 0.8 * 1.0 / (0.8 + 1.0))  # box.sdf's 0.8, the pads' 1.0
    assert wc.object_weight_N == pytest.approx(0.6 * 9.81)

    def hand(squeeze, y, moment=(0.0, 0.0, 0.0)):  # pressing along +y (left) or −y (right) at (0, y, 0)
        n = np.array([0.0, 1.0 if y < 0 else -1.0, 0.0])
        return _HandForces(squeeze * n, squeeze * n, np.array(moment), squeeze, np.array([0.0, y, 0.0]))
    friction, half_weight = wc.friction * 12.0 / wc.friction_safety, 0.3 * 9.81
    forces = {"left": hand(15.0, -0.1), "right": hand(12.0, 0.1)}  # no moment: the worst direction
    assert wc.moment_bound(forces) == pytest.approx(0.2 * (friction - half_weight))
    about_x = {"left": hand(15.0, -0.1, (0.3, 0.0, 0.0)), "right": hand(12.0, 0.1)}  # the couple along z
    assert wc.moment_bound(about_x) == pytest.approx(0.2 * (friction - half_weight))
    about_z = {"left": hand(15.0, -0.1, (0.0, 0.0, 0.3)), "right": hand(12.0, 0.1)}  # the couple along x
    assert wc.moment_bound(about_z) == pytest.approx(0.2 * np.sqrt(friction ** 2 - half_weight ** 2))
    assert wc.moment_bound({"left": hand(3.0, -0.1), "right": hand(3.0, 0.1)}) == 0.0  # cannot carry it
    assert wc.moment_bound({"left": hand(15.0, -0.1), "right": hand(0.0, 0.1)}) == 0.0
    one = dexter.wc(inspector, station.box, hands="right", residual_bound_Nm=0.7)
    assert one.moment_bound({"right": hand(12.0, 0.1)}) == 0.7
