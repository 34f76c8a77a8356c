"""The station under a control law: primitives, composers, a law switch and a zero-order hold.

One diagram holds every law an experiment needs (e.g. R1, φ_cg, φ_R3 ◁ φ_wc); a `LawSwitch`
selects the active law's composer (or ramps one law's command into the next's), a discrete
first-order filter samples its command at the control rate (the scenario's ``control_period``,
10 ms by default — the Python primitives are evaluated only then), and the station integrates the
velocity command under its joint control at the plant's step (5 ms by default). Laws share
primitives by name. Each primitive's objective value (κ_m, MoL, c_rom, …) is logged at the control
ticks by a `VectorLogSink`.

The hands: if a primitive has a ``hand_command`` output (φ_wc closes the fingers), it drives the
station's ``hand_position_command``; otherwise that input is exported and held at zero (open) by
`create_context`. A primitive's ``grasp`` output (φ_wc's diagnostics) is logged too, as
"<name>.grasp".
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Context, Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    ConstantValueSource,
    LinearSystem,
    LogVectorOutput,
    VectorLogSink,
    ZeroOrderHold,
)

from dexter_drake.control.composers.nullspace import NullspaceComposer
from dexter_drake.control.drivers.law_switch import LawSwitch
from dexter_drake.control.law.language import Law, LawError
from dexter_drake.control.law.registry import PrimitiveRegistry
from dexter_drake.control.law.wiring import add_law, connect_primitive
from dexter_drake.control.primitives.primitive import Primitive, share_kinematics
from dexter_drake.dexter.robot import commanded_velocity_limits
from dexter_drake.dexter.scenario import Scenario
from dexter_drake.dexter.station import Station, build_station

PrimitiveFactory = Callable[[str, Station], Primitive]


@dataclass
class ControlledStation:
    diagram: Diagram
    station: Station
    station_system: Diagram
    primitives: dict[str, Primitive]
    composers: dict[str, NullspaceComposer]
    switch: LawSwitch
    law_names: list[str]
    loggers: dict[str, VectorLogSink] = field(default_factory=dict)
    control_period: float = 0.010

    @property
    def plant(self):
        return self.station.plant

    def create_context(self) -> Context:
        context = self.diagram.CreateDefaultContext()
        self.station.reset_integrator(context)
        self.select(context, self.law_names[0])
        if self.diagram.HasInputPort("hand_position_command"):
            self.diagram.GetInputPort("hand_position_command").FixValue(context, np.zeros(8))
        return context

    def select(self, context: Context, law_name: str, ramp_s: float = 0.0) -> None:
        """Make `law_name` the active law from now on, its command ramped in from the previous
        law's over `ramp_s` s (`LawSwitch.select`; 0: at once)."""
        self.switch.select(self.switch.GetMyMutableContextFromRoot(context), law_name, ramp_s)

    def plant_context(self, context: Context) -> Context:
        return self.plant.GetMyContextFromRoot(context)

    def log(self, context: Context, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(times, values) logged for primitive `name`'s objective value."""
        times, data = self.log_matrix(context, name)
        return times, data[0]

    def log_matrix(self, context: Context, name: str) -> tuple[np.ndarray, np.ndarray]:
        """(times, data (size × samples)) of logger `name` ("state", "wc.grasp", …).

        "state" is the plant's state as published at each control tick, "command" the smoothed
        joint-velocity command the station receives from that tick on. A primitive's logs are
        its outputs at the control ticks t_k as the composer used them (`_log_at_control_ticks`);
        the last tick's value is not in the log yet.
        """
        log = self.loggers[name].FindLog(context)
        times, data = log.sample_times().copy(), log.data().copy()
        if name in ("state", "command"):
            return times, data
        # The hold's sample of tick t_k is published at t_{k+1}.
        return times[1:] - self.control_period, data[:, 1:]


def _log_at_control_ticks(builder: DiagramBuilder, port, period: float) -> VectorLogSink:
    """Log `port` as sampled by a ZeroOrderHold at the control ticks.

    The hold samples in the same discrete update as the composer, from the same state, so a
    primitive's memo serves both. A logger on the port itself publishes at a state the composer
    did not see at every tick that coincides with a plant step, and made every primitive compute
    its task a second time there (about one and a half evaluations per tick, measured).
    """
    hold = builder.AddSystem(ZeroOrderHold(period, port.size()))
    builder.Connect(port, hold.get_input_port())
    return LogVectorOutput(hold.get_output_port(), builder, period)


def _level_parameters(laws: Mapping[str, Law], make_primitive) -> dict[str, dict]:
    """Each controller key's law parameters, checked before anything is built: by the registry's
    factories where `make_primitive` is a `PrimitiveRegistry`; refused where it is a plain
    callable, which could only ignore them. One key, one set of parameters across the laws."""
    parameters: dict[str, dict] = {}
    for law in laws.values():
        for key in law.names:
            given = law.parameters_of(key)
            if parameters.setdefault(key, given) != given:
                raise LawError(f"controller '{key}' is given different parameters in two laws "
                               f"({parameters[key]} and {given})")
    given = [f"{k}({', '.join(p)})" for k, p in sorted(parameters.items()) if p]
    if not given:
        return parameters
    if not isinstance(make_primitive, PrimitiveRegistry):
        raise LawError(f"law parameters need a PrimitiveRegistry to build with; these controllers "
                       f"take no parameters in the law ({'; '.join(given)})")
    for key, p in parameters.items():
        make_primitive.check_parameters(key, p)
    return parameters


def build_controlled_station(
    laws: Mapping[str, Law],
    make_primitive: PrimitiveFactory,
    scenario: Scenario | None = None,
    control_period: float | None = None,
    command_time_constant: float = 0.05,
    meshcat: Meshcat | None = None,
    references: Mapping[str, object] | None = None,
) -> ControlledStation:
    """Build the station with `laws` (name → Law); `make_primitive(name, station)` builds each
    primitive the laws use. `references` gives constant values for primitives' extra abstract
    inputs, keyed "primitive.port" (e.g. {"pos.reference": [X_WT_left, X_WT_right]});
    `control_period` (s) defaults to the scenario's."""
    parameters = _level_parameters(laws, make_primitive)
    builder = DiagramBuilder()
    station = build_station(scenario, meshcat=meshcat)
    control_period = station.scenario.control_period if control_period is None else control_period
    station_system = builder.AddNamedSystem("station", station.diagram)
    names = sorted({n for law in laws.values() for n in law.names})
    primitives = {}
    for n in names:
        primitive = builder.AddSystem(
            make_primitive.build(n, station, parameters=parameters[n])
            if isinstance(make_primitive, PrimitiveRegistry) else make_primitive(n, station))
        connect_primitive(builder, station_system, primitive)
        primitives[n] = primitive
    share_kinematics(primitives.values())  # one scratch plant context: kinematics once per tick
    for key, value in (references or {}).items():
        prim, port = key.split(".")
        source = builder.AddSystem(ConstantValueSource(AbstractValue.Make(value)))
        builder.Connect(source.get_output_port(), primitives[prim].GetInputPort(port))
    v_max = commanded_velocity_limits(station.plant)
    n_cmd = len(station.indices.commanded_v)
    switch = builder.AddNamedSystem("law_switch", LawSwitch(n_cmd, list(laws)))
    composers = {}
    for law_name, law in laws.items():
        composer = add_law(builder, law, primitives, v_max=v_max, name=f"composer[{law_name}]")
        builder.Connect(composer.GetOutputPort("velocity"), switch.GetInputPort(law_name))
        composers[law_name] = composer
    # Sampled at the control rate and smoothed by a first-order lag (time constant τ): the joint
    # servos' acceleration limit. A law switch then ramps the command in instead of stepping it,
    # which a grasped object notices (τ = 0 is a plain zero-order hold).
    a = math.exp(-control_period / command_time_constant) if command_time_constant > 0 else 0.0
    eye = np.eye(n_cmd)
    hold = builder.AddNamedSystem(
        "command_smoothing",
        LinearSystem(a * eye, (1 - a) * eye, eye, np.zeros((n_cmd, n_cmd)), control_period))
    builder.Connect(switch.get_output_port(), hold.get_input_port())
    builder.Connect(hold.get_output_port(), station_system.GetInputPort("joint_velocity_command"))
    hand_drivers = [p for p in primitives.values() if p.HasOutputPort("hand_command")]
    if len(hand_drivers) > 1:
        raise ValueError(f"more than one primitive drives the hands: {[p.get_name() for p in hand_drivers]}")
    if hand_drivers:
        builder.Connect(hand_drivers[0].GetOutputPort("hand_command"),
                        station_system.GetInputPort("hand_position_command"))
    else:
        builder.ExportInput(station_system.GetInputPort("hand_position_command"),
                            "hand_position_command")
    for name in ("state", "contact_results", "query_object", "body_poses"):
        builder.ExportOutput(station_system.GetOutputPort(name), name)
    loggers = {n: _log_at_control_ticks(builder, p.GetOutputPort("value"), control_period)
               for n, p in primitives.items()}
    for n, p in primitives.items():
        if p.HasOutputPort("grasp"):
            loggers[f"{n}.grasp"] = _log_at_control_ticks(builder, p.GetOutputPort("grasp"), control_period)
    loggers["state"] = LogVectorOutput(station_system.GetOutputPort("state"), builder, control_period)
    # The joint-velocity command the station received, at the control ticks (benchmarks replay it).
    loggers["command"] = LogVectorOutput(hold.get_output_port(), builder, control_period)
    diagram = builder.Build()
    diagram.set_name("dexter_controlled")
    return ControlledStation(diagram, station, station_system, primitives, composers, switch,
                             list(laws), loggers, control_period)
