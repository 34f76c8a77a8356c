"""A dynamic plant in the loop: the law's joint velocity through Drake's inverse dynamics and PID.

A control law commands the joint velocity q̇_c of its commanded joints. A `MultibodyPlant` with
dynamics (mass, gravity) takes generalized forces, so `add_velocity_driver` turns the command
into a desired state and tracks it by computed torque with Drake's own systems
(`pydrake.systems.controllers`): a `PidController` on the state error gives the desired
acceleration, `InverseDynamics` the generalized force — the composition Drake's
`InverseDynamicsController` makes, without its requirement of one actuator per DOF (a URDF without
transmissions has none), since the force goes to the plant's ``applied_generalized_force`` input:

    q̇_h(t) = q̇_c(kT)                    for kT ≤ t < (k+1)T   (ZeroOrderHold, period T)
    q_d[k+1] = q_d[k] + T·q̇_c(kT)        (DiscreteTimeIntegrator, q_d[0] = q0)
    x_d = [q_d; q̇_h]                     (the other DOFs of the plant: [q0; 0], held)
    τ = M(q) v̇* + C(q, v) v − τ_g(q),    v̇* = k_p (q_d − q) + k_d (v_d − v) + k_i ∫(q_d − q) dt

(τ in N·m or N, the plant's generalized forces; k_p in 1/s², k_d in 1/s, k_i in 1/s³). Both the
hold and the integrator sample the command at t = kT, so the law (its primitives and composer)
is evaluated once per period, however the plant is integrated. The controller's model is the
plant itself: with the model exact, each joint's error obeys ë + k_d ė + k_p e = 0 (critically
damped at the defaults, k_d = 2√k_p), and gravity is compensated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.controllers import InverseDynamics, PidController
from pydrake.systems.framework import DiagramBuilder, InputPort
from pydrake.systems.primitives import (
    AffineSystem,
    DiscreteTimeIntegrator,
    Multiplexer,
    PassThrough,
    ZeroOrderHold,
)

from dexter_drake.control.errors import ControlError
from dexter_drake.control.fields.joints import CommandedJoints


@dataclass(frozen=True)
class VelocityDriver:
    """The systems `add_velocity_driver` added.

    Connect the law's joint velocity to ``velocity_input``; the primitives read the plant's own
    ``state`` output. The others are there to log.

    Attributes:
        velocity_input: The input to connect the law's q̇ to: vector (n), rad/s or m/s, the
            commanded joints' order.
        hold: The zero-order hold of q̇ at the period T.
        integrator: q_d[k+1] = q_d[k] + T·q̇_c(kT).
        desired_state: x_d = [q_d; v_d]; its output is a vector of the plant's n_q + n_v.
        pid: Drake's `PidController`; its ``control`` output (n_v) is the desired acceleration v̇*.
        inverse_dynamics: Drake's `InverseDynamics`; its ``generalized_force`` output (n_v), N·m or
            N, goes to the plant's ``applied_generalized_force`` input.
    """

    velocity_input: InputPort
    hold: ZeroOrderHold
    integrator: DiscreteTimeIntegrator
    desired_state: AffineSystem
    pid: PidController
    inverse_dynamics: InverseDynamics


def add_velocity_driver(builder: DiagramBuilder, plant: MultibodyPlant, joints, period: float, *,
                        q0=None, kp: float = 100.0, kd: float | None = None,
                        ki: float = 0.0) -> VelocityDriver:
    """Drive `plant` with a commanded joint velocity (module docstring).

    Holds and integrates the command at `period` T, tracks [q_d; q̇] by PID and inverse dynamics
    on the plant (its own model), whose generalized force goes to the plant's
    ``applied_generalized_force`` input, the plant's ``state`` output feeding both. The plant must
    have n_q = n_v (no quaternion floating base) for the PID on [q; v].

    .. pydrake_system::

        name: velocity_driver
        input_ports:
        - velocity
        output_ports:
        - (plant) applied_generalized_force

    Ports:
        - ``velocity`` (the returned `VelocityDriver.velocity_input`): vector, the commanded joints'
          q̇ (n), rad/s or m/s.
        - the plant's ``applied_generalized_force`` (connected here): vector, τ (n_v), N·m or N.

    Args:
        builder: The builder that holds `plant`.
        plant: The plant, already in `builder`, finalized.
        joints: The law's commanded joints (a CommandedJoints, Joint objects or names; a
            CommandedJoints with mimic couplers makes each follower's desired state follow its
            leader's, q_d,f = q0_f + ρ·(q_d,l − q0_l), q̇_d,f = ρ·q̇_l).
        period: The control period T, s.
        q0: The plant's positions the desired state starts from (n_q,); default the plant's default
            positions (`MultibodyPlant.SetDefaultPositions`); the DOFs not commanded are held there.
            Keyword-only, as are the gains.
        kp: The PID's proportional gain on every DOF, 1/s².
        kd: The derivative gain, 1/s; default 2√kp (critically damped).
        ki: The integral gain, 1/s³.

    Returns:
        The systems added, and the input to connect the law's velocity to.

    Raises:
        ControlError: `period` not positive; the plant has n_q ≠ n_v; `q0` not n_q values; or a bad
            joint (`CommandedJoints.of`).
    """
    if not period > 0:
        raise ControlError(f"period must be positive, got {period}")
    joints = CommandedJoints.of(plant, joints)
    n, nq, nv = len(joints), plant.num_positions(), plant.num_velocities()
    if nq != nv:
        raise ControlError(f"the PID on [q; v] needs nq = nv; the plant has {nq} and {nv}")
    q0 = plant.GetDefaultPositions() if q0 is None else np.asarray(q0, float)
    if q0.shape != (nq,):
        raise ControlError(f"q0 has {q0.size} values for the plant's {nq} positions")
    kd = 2.0 * np.sqrt(kp) if kd is None else kd

    entry = builder.AddNamedSystem("velocity_command", PassThrough(n))
    hold = builder.AddNamedSystem("velocity_hold", ZeroOrderHold(period, n))
    integrator = builder.AddNamedSystem("velocity_integrator", DiscreteTimeIntegrator(n, period))
    stack = builder.AddNamedSystem("desired_joints", Multiplexer([n, n]))
    # x_d = D [∫q̇; q̇_h] + [q0; 0]: the integral from 0 plus the start, in the plant's order.
    D = np.zeros((nq + nv, 2 * n))
    D[joints.q, np.arange(n)] = 1.0
    D[nq + joints.v, n + np.arange(n)] = 1.0
    for coupler in joints.couplers:  # a mimic joint's desired state follows its leader's
        k = joints.column(coupler.leader)
        D[coupler.follower.position_start(), k] = coupler.ratio
        D[nq + coupler.follower.velocity_start(), n + k] = coupler.ratio
    y0 = np.concatenate([q0, np.zeros(nv)])
    desired = builder.AddNamedSystem("desired_state", AffineSystem(D=D, y0=y0))
    pid = builder.AddNamedSystem("state_pid", PidController(
        np.full(nv, float(kp)), np.full(nv, float(ki)), np.full(nv, float(kd))))
    dynamics = builder.AddNamedSystem("inverse_dynamics", InverseDynamics(
        plant, InverseDynamics.InverseDynamicsMode.kInverseDynamics))
    for source, sink in ((entry.get_output_port(), hold.get_input_port()),
                         (entry.get_output_port(), integrator.get_input_port()),
                         (integrator.get_output_port(), stack.get_input_port(0)),
                         (hold.get_output_port(), stack.get_input_port(1)),
                         (stack.get_output_port(), desired.get_input_port()),
                         (desired.get_output_port(), pid.get_input_port_desired_state()),
                         (plant.get_state_output_port(), pid.get_input_port_estimated_state()),
                         (pid.get_output_port_control(), dynamics.get_input_port_desired_acceleration()),
                         (plant.get_state_output_port(), dynamics.get_input_port_estimated_state()),
                         (dynamics.get_output_port_generalized_force(),
                          plant.get_applied_generalized_force_input_port())):
        builder.Connect(source, sink)
    return VelocityDriver(entry.get_input_port(), hold, integrator, desired, pid, dynamics)
