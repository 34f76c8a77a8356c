"""The law switch: which law's joint-velocity command goes to the robot, and the ramp between two.

A `LawSwitch` has one vector input per law (each a composer's ``velocity``) and outputs the
selected one. Selecting a law with a ramp of T seconds blends the two commands over T,

    q̇(t) = (1 − s) q̇_from(t) + s q̇_to(t),   s = smoothstep((t − t_0) / T) = 3u² − 2u³,

both evaluated at the current state, instead of stepping from one to the other. Where both laws
have the same superior level (φ_wc in a wrench-closure law and in φ_cg = φ_R2 ◁ φ_wc), each
command meets that level's task (J q̇ = e), so every blend of them meets it too: the switch adds
no motion to the superior task. A filter over time (a first-order lag on the command) does not
keep that: it mixes commands made for Jacobians of earlier states. With T = 0 (the default) the
output is the selected input, bit for bit.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, Context, LeafSystem


class LawSwitch(LeafSystem):
    """One of `num_laws` joint-velocity commands, or the ramp from one to another (module doc).

    Args:
        size: the command's size (the commanded joints).
        names: the laws' names, one input port each, in this order.

    Ports:
        - ``<names[k]>`` (input): vector of `size`, law k's joint-velocity command (one per law).
        - ``velocity`` (output): vector of `size`, the selected command, or the blend of two.

    .. pydrake_system::

        name: LawSwitch
        input_ports:
        - <names[0]>
        - ...
        output_ports:
        - velocity
    """

    def __init__(self, size: int, names: list[str]):
        super().__init__()
        if not names:
            raise ValueError("a LawSwitch needs at least one law")
        self.names = list(names)
        self._inputs = [self.DeclareVectorInputPort(n, size) for n in self.names]
        # [to, from (−1: none), t_0 (s), T (s)]
        self._selection = self.DeclareNumericParameter(BasicVector([0.0, -1.0, 0.0, 0.0]))
        self.DeclareVectorOutputPort("velocity", size, self._calc_velocity)

    def select(self, context: Context, name: str, ramp_s: float = 0.0) -> None:
        """Make law `name` the output from `context`'s time on, ramped in over `ramp_s` s (0: at
        once) from the law selected before.

        Args:
            context: This system's context.
            name: The law to select (one of `names`).
            ramp_s: The ramp's duration, s (0: at once).

        Raises:
            ValueError: an unknown law or a negative ramp.
        """
        if name not in self.names:
            raise ValueError(f"unknown law {name!r}; the laws are {self.names}")
        if not ramp_s >= 0.0:
            raise ValueError(f"a law switch's ramp must be at least 0 s, not {ramp_s}")
        selection = context.get_mutable_numeric_parameter(self._selection)
        previous = selection.GetAtIndex(0)  # mid-ramp, the ramp restarts from the law it went to
        selection.SetFromVector([float(self.names.index(name)), previous if ramp_s > 0 else -1.0,
                                 context.get_time(), ramp_s])

    def blend(self, context: Context) -> tuple[int, int, float, float]:
        """Where the switch stands at `context`'s time.

        Args:
            context: This system's context.

        Returns:
            (to, from, s, t_0): the selected law's index, the law ramped from (−1: none), the
            blend weight s ∈ [0, 1] of `to` at `context`'s time, and when the ramp began.
        """
        to, source, t0, ramp = context.get_numeric_parameter(self._selection).get_value()
        to, source = int(to), int(source)
        if source < 0 or source == to or ramp <= 0.0:
            return to, -1, 1.0, t0
        u = min(max((context.get_time() - t0) / ramp, 0.0), 1.0)
        s = u * u * (3.0 - 2.0 * u)
        return (to, -1, 1.0, t0) if s >= 1.0 else (to, source, s, t0)

    def _calc_velocity(self, context: Context, output: BasicVector) -> None:
        to, source, s, _ = self.blend(context)
        v_to = self._inputs[to].Eval(context)
        if source < 0:
            output.SetFromVector(v_to)
            return
        v_from = self._inputs[source].Eval(context)
        output.SetFromVector((1.0 - s) * np.asarray(v_from) + s * np.asarray(v_to))
