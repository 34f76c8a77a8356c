"""Hold a posture under joint control: the station's smoke test and the foundation's main job.

Builds Dexter for a scenario, holds the scenario's posture under the station's joint control
(zero commanded velocity) for a few simulated seconds, and reports the model, how far the flanges
and the box moved, and the measure of manipulability κ_m = sqrt(det(J Jᵀ)) (paper Eq. 2) of each
arm's flange Jacobian in its base frame.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

import numpy as np
from pydrake.multibody.tree import ModelInstanceIndex
from pydrake.systems.analysis import Simulator

from dexter_drake.control.fields.kinematics import ChainKinematics
from dexter_drake.control.fields.manipulability import manipulability
from dexter_drake.dexter.robot import ARM_JOINTS
from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import Station, build_station


@dataclass
class ModelSummary:
    name: str
    positions: int
    actuators: int
    mass_kg: float


@dataclass
class HoldReport:
    duration_s: float
    models: list[ModelSummary]
    manipulability: dict[str, float]
    flange_drift_m: dict[str, float]
    box_drift_m: float | None
    realtime_factor: float
    wall_s: float = field(default=0.0)

    def to_dict(self) -> dict:
        return asdict(self)


def arm_kinematics(station: Station, side: str) -> ChainKinematics:
    """κ_m's chain: the flange of one WAM w.r.t. its joints j1..j7, measured in its base frame."""
    plant, arm = station.plant, station.indices.arm(side)
    return ChainKinematics(
        plant,
        plant.GetFrameByName("flange", arm),
        [plant.GetJointByName(j, arm) for j in ARM_JOINTS],
        frame_A=plant.GetFrameByName("base", arm),
    )


def model_summaries(station: Station) -> list[ModelSummary]:
    plant = station.plant
    out = []
    for i in range(2, plant.num_model_instances()):  # skip the world and default instances
        instance = ModelInstanceIndex(i)
        bodies = [plant.get_body(b) for b in plant.GetBodyIndices(instance)]
        out.append(ModelSummary(
            name=plant.GetModelInstanceName(instance),
            positions=plant.num_positions(instance),
            actuators=plant.num_actuated_dofs(instance),
            mass_kg=round(sum(b.default_mass() for b in bodies), 4),
        ))
    return out


def hold_posture(scenario: Scenario | None = None, duration: float = 3.0) -> HoldReport:
    """Simulate `duration` seconds of Dexter holding the scenario's posture; return the report."""
    start = time.perf_counter()
    station = build_station(scenario)
    plant = station.plant
    context = station.create_context()
    station.diagram.GetInputPort("joint_velocity_command").FixValue(context, np.zeros(16))
    station.diagram.GetInputPort("hand_position_command").FixValue(context, np.zeros(8))
    plant_context = plant.GetMyContextFromRoot(context)
    chains = {side: arm_kinematics(station, side) for side in ("left", "right")}

    def flange_positions():
        return {side: chain.point(plant_context).copy() for side, chain in chains.items()}

    def box_position():
        if station.box is None:
            return None
        return plant.EvalBodyPoseInWorld(plant_context, station.box).translation().copy()

    flanges_0, box_0 = flange_positions(), box_position()
    simulator = Simulator(station.diagram, context)
    sim_start = time.perf_counter()
    simulator.AdvanceTo(duration)
    sim_wall = time.perf_counter() - sim_start
    flanges_1, box_1 = flange_positions(), box_position()
    kappa = {side: manipulability(chain.jacobian(plant_context)) for side, chain in chains.items()}
    return HoldReport(
        duration_s=duration,
        models=model_summaries(station),
        manipulability=kappa,
        flange_drift_m={s: float(np.linalg.norm(flanges_1[s] - flanges_0[s])) for s in chains},
        box_drift_m=None if box_0 is None else float(np.linalg.norm(box_1 - box_0)),
        realtime_factor=duration / sim_wall,
        wall_s=time.perf_counter() - start,
    )
