"""The control-basis primitive: a LeafSystem that publishes a (Jacobian, error) pair.

Every controller φ_i is a task (J_i, e_i) over the joints it commands —
J_i (m_i × n) is the Jacobian of its objective w.r.t. those joints, e_i (m_i) the desired rate of
the objective. A scalar potential c(q) is the 1 × n task J = ∇c(q)ᵀ, e = ±α‖∇c‖², so that
J⁺e = ±α∇c is plain gradient ascent (+) or descent (−). The `NullspaceComposer` stacks tasks by
priority and never special-cases a field.

A primitive is built from a plant, the joints it commands in a stated order (`CommandedJoints`:
the columns of every J) and the frames it needs; it knows no robot. Dexter is one configuration
(`dexter_drake.dexter.control`).

Ports: input ``state`` (the plant's [q; v]); outputs ``jacobian`` (abstract, m × n ndarray) and
``error`` (abstract, m ndarray). Each primitive keeps a private plant context for its kinematics
and never writes into the diagram's; `share_kinematics` makes the primitives of one diagram share
one such context, so that forward kinematics are computed once per control tick, not once per
primitive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.framework import Context, LeafSystem, ValueProducer

from dexter_drake.control._names import default_system_name
from dexter_drake.control.errors import ControlError
from dexter_drake.control.fields.joints import CommandedJoints


@dataclass(frozen=True)
class Task:
    """One level of a prioritized stack: J (m × n) and the desired objective rate e (m).

    Attributes:
        jacobian: J, m × n, the objective's Jacobian w.r.t. the commanded joints.
        error: e (m,), the desired rate of the objective (its units per second).
        value: The objective's current value, for logs (κ_m, MoL, c_rom, …); NaN where none.
    """

    jacobian: np.ndarray
    error: np.ndarray
    value: float = float("nan")  # the objective's current value, for logs (κ_m, MoL, c_rom, …)


class ScratchContext:
    """A private plant context whose state is written only when it changes.

    Drake recomputes a context's kinematics (poses, Jacobian caches) after every state write, even
    of the same values; writing only a new state lets every primitive sharing this context at one
    control tick reuse the kinematics the first one computed. Reads return the same numbers as a
    context of one's own.

    Args:
        plant: The plant, finalized.

    Attributes:
        plant: The plant.
        context: The plant context (read it; write it only through `set_state`).
    """

    def __init__(self, plant: MultibodyPlant):
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        self._key: bytes | None = None

    def set_state(self, x: np.ndarray) -> Context:
        """The context at plant state x = [q; v].

        Args:
            x: The plant's state [q; v] (n_q + n_v,).

        Returns:
            The context, its state x.
        """
        key = x.tobytes()
        if key != self._key:
            self.plant.SetPositionsAndVelocities(self.context, x)
            self._key = key
        return self.context


def share_kinematics(primitives) -> None:
    """Give the primitives built on the same plant one `ScratchContext` (kinematics once per tick).

    Args:
        primitives: Primitives (or limits: anything with ``plant`` and ``scratch``); their
            ``scratch`` is replaced.
    """
    shared: list[ScratchContext] = []
    for primitive in primitives:
        scratch = next((c for c in shared if c.plant is primitive.plant), None)
        if scratch is None:
            scratch = ScratchContext(primitive.plant)
            shared.append(scratch)
        primitive.scratch = scratch


def potential_task(gradient: np.ndarray, gain: float, ascend: bool, value: float) -> Task:
    """The 1 × n task of a potential field c(q): J = ∇cᵀ, e = ±gain·‖∇c‖², so J⁺e = ±gain·∇c.

    Args:
        gradient: ∇c (n,), per rad (or m).
        gain: α ≥ 0, 1/s.
        ascend: True to ascend c, False to descend it.
        value: c(q), for logs.

    Returns:
        The task, one row.
    """
    rate = gain * float(gradient @ gradient)
    return Task(gradient[None, :], np.array([rate if ascend else -rate]), value)


class LevelJacobian(np.ndarray):
    """A level's Jacobian J (m × n) carrying the damping its composer inverts it with: `damping`
    and `lm_damping` (`prioritized_solve`). A `Primitive`'s ``jacobian`` port publishes one, so a
    composer wired by hand damps each level as its primitive says unless told otherwise."""

    def __new__(cls, jacobian, damping: float, lm_damping: float = 0.0):
        out = np.asarray(jacobian, dtype=float).view(cls)
        out.damping, out.lm_damping = float(damping), float(lm_damping)
        return out

    def __array_finalize__(self, obj) -> None:
        self.damping = getattr(obj, "damping", 1e-3)
        self.lm_damping = getattr(obj, "lm_damping", 0.0)

    def __reduce__(self):  # a pickled copy keeps its dampings
        return LevelJacobian, (np.asarray(self), self.damping, self.lm_damping)


class Primitive(LeafSystem):
    """Base class: subclasses implement `compute_task(plant_context) -> Task`.

    `damping` (a class attribute) is the singularity-robust damping the composer uses to invert this
    level (`prioritized_solve`): small for tasks that must be met exactly (φ_pos, φ_wc, φ_obs), 1 for
    potential fields (φ_kc, φ_rom, φ_vc), which makes their level the projected gradient.
    `lm_damping` (λ ≥ 0, default 0) adds the error-scaled damping λ‖e‖² of the level's published
    error e. Both travel with the ``jacobian`` port's value (a `LevelJacobian`); set them before
    the primitive runs (a task already computed keeps the dampings it was computed with).

    `weights` (None, or one positive number per task row): per-axis weights within the level,
    W = diag(w) applied as (W·J, W·e) before the composer damps and inverts it. Where the level
    can be met exactly the weights change nothing; where it cannot (a singular or conflicting
    task, or a damped one) the rows with larger weights are met first. Set them with
    `set_weights`.

    .. pydrake_system::

        name: Primitive
        input_ports:
        - state
        output_ports:
        - jacobian
        - error
        - value

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``jacobian`` (output): abstract, an m × n ndarray, J (n the commanded joints).
        - ``error`` (output): abstract, an ndarray of m, e, the desired rate of the objective.
        - ``value`` (output): vector of 1, the objective's current value (for logs).

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (a `CommandedJoints`, or Joint objects or names, 1-DOF
            revolute or prismatic), in the order of the columns of every J.
        name: The system's name; default a unique name from `default_name`.

    Attributes:
        damping: The composer's damping of this level (class attribute).
        weights: The per-row weights, or None.
        joints: The resolved `CommandedJoints`.
        num_joints: n.

    Raises:
        ControlError: A bad joint (`CommandedJoints.of`).
    """

    damping: float = 1e-3
    lm_damping: float = 0.0
    weights: np.ndarray | None = None
    default_name = "primitive"

    def __init__(self, plant: MultibodyPlant, joints, *, name: str | None = None):
        super().__init__()
        self.set_name(default_system_name(self.default_name) if name is None else name)
        self.plant = plant
        self.joints = CommandedJoints.of(plant, joints)
        self.scratch = ScratchContext(plant)
        self.num_joints = len(self.joints)
        self._state_port = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        n = self.num_joints
        # The task at the context's inputs, in Drake's cache: the jacobian and error ports (and
        # the value port, where the task is computed) read it at one lookup instead of the
        # memo's key. The memo below still computes a task once per distinct input.
        self._task_entry = self.DeclareCacheEntry(
            description="task", value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make(Task(np.zeros((0, n)), np.zeros(0))),
                calc=self._calc_task),
            prerequisites_of_calc={self.all_sources_ticket()})
        self.DeclareAbstractOutputPort(
            "jacobian", lambda: AbstractValue.Make(np.zeros((0, n))), self._calc_jacobian
        )
        self.DeclareAbstractOutputPort(
            "error", lambda: AbstractValue.Make(np.zeros(0)), self._calc_error
        )
        self.DeclareVectorOutputPort("value", 1, self._calc_value)
        self._memo_key: bytes | None = None
        self._memo: Task | None = None
        self._value_key: bytes | None = None  # `value`'s own memo, where the task is not computed
        self._value = float("nan")
        self._input_in_progress: bytes | None = None

    def set_weights(self, weights) -> None:
        """Per-row weights of this level's task (class docstring).

        Args:
            weights: One positive finite number per task row, or None: unweighted.

        Raises:
            ControlError: A weight that is not positive and finite, or none given. (A count that
                does not match the task's rows raises ControlError when the task is computed.)
        """
        if weights is None:
            self.weights = None
        else:
            w = np.asarray(weights, dtype=float).ravel()
            if w.size == 0 or not (np.isfinite(w).all() and (w > 0).all()):
                raise ControlError(f"{self.get_name()}: weights must be positive finite numbers, "
                                 f"got {list(w)}")
            self.weights = w
        self.forget()

    def _weighted(self, task: Task) -> Task:
        """The task as the ports publish it: weighted, its Jacobian a `LevelJacobian`."""
        w = self.weights
        if w is not None:
            if w.size != task.error.size:
                raise ControlError(f"{self.get_name()}: {w.size} weights for its {task.error.size} "
                                   "task rows")
            task = Task(task.jacobian * w[:, None], task.error * w, task.value)
        return Task(LevelJacobian(task.jacobian, self.damping, self.lm_damping), task.error, task.value)

    @property
    def task_rows(self) -> int | None:
        """The number of rows of this primitive's task where it is known before it runs (the
        length `set_weights` needs); None where it depends on the state (φ_obs's pairs in range)."""
        return None

    # Subclasses -------------------------------------------------------------------------------
    def compute_task(self, plant_context: Context) -> Task:  # pragma: no cover - abstract
        """The task at the scratch plant context; subclasses implement it.

        Args:
            plant_context: The primitive's scratch plant context at the state input (`prepare` has
                read the other inputs).

        Returns:
            The (unweighted) task.

        Raises:
            NotImplementedError: In the base class.
        """
        raise NotImplementedError

    def commanded_columns(self, J_full: np.ndarray) -> np.ndarray:
        """Columns of a plant-velocity Jacobian for the commanded joints, in order.

        A mimic joint's column is folded onto its leader's (`CommandedJoints.fold`).

        Args:
            J_full: A Jacobian w.r.t. the plant's velocities, shape (…, n_v).

        Returns:
            Its commanded columns, shape (…, n).
        """
        if self.joints.couplers:
            return self.joints.fold(J_full)
        return J_full[..., self.joints.v]

    # Evaluation -------------------------------------------------------------------------------
    def _input_key(self, context: Context) -> tuple[np.ndarray, bytes]:
        """(x, key): the state input and the bytes of every input the task depends on."""
        x = self._state_port.Eval(context)
        return x, self._extra_key(context) + x.tobytes()

    def _prepared(self, context: Context, x: np.ndarray, key: bytes) -> Context:
        """The scratch plant context at x, the other inputs read (`prepare`); `key` is the input
        being computed until the computation ends (`_input_in_progress`, for a subclass's own
        memos; None outside `task` and `value`, e.g. for compute_task called directly)."""
        plant_context = self.scratch.set_state(x)
        self.prepare(context)
        self._input_in_progress = key
        return plant_context

    def task(self, context: Context) -> Task:
        """The task at the context's state; computed once per distinct input (ports share it).

        Args:
            context: This system's context.

        Returns:
            The weighted task.

        Raises:
            ControlError: The weights do not match the task's rows.
        """
        x, key = self._input_key(context)
        if key != self._memo_key:
            self._memo = self._weighted(self.compute_task(self._prepared(context, x, key)))
            self._memo_key = key
            self._input_in_progress = None
        return self._memo

    def value(self, context: Context) -> float:
        """The objective's value at the context's state.

        The ``value`` port, logged every control tick whether or not a law in force uses this
        primitive: the task's where it is computed, else `compute_value`'s, which a subclass may give
        without the task's Jacobians.

        Args:
            context: This system's context.

        Returns:
            The value (NaN where the primitive has none).
        """
        x, key = self._input_key(context)
        if key == self._memo_key:
            return self._memo.value
        if key != self._value_key:
            plant_context = self._prepared(context, x, key)
            value = self.compute_value(plant_context)
            if value is None:  # no cheaper path: the task itself
                self._memo = self._weighted(self.compute_task(plant_context))
                self._memo_key = key
            else:
                self._value, self._value_key = value, key
            self._input_in_progress = None
            if value is None:
                return self._memo.value
        return self._value

    def forget(self) -> None:
        """Drop the memos: the task changed at the same inputs (a new feature, a held object)."""
        self._memo_key = self._value_key = None

    def compute_value(self, plant_context: Context) -> float | None:
        """The task's ``value`` alone, bit for bit as `compute_task` gives it, where a subclass computes
        it more cheaply.

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The value, or None (the default): compute the task.
        """
        return None

    @property
    def plant_context(self) -> Context:
        """This primitive's scratch plant context (shared with others by `share_kinematics`)."""
        return self.scratch.context

    def prepare(self, context: Context) -> None:
        """Read this primitive's other input ports (references, contacts) before compute_task.

        Args:
            context: This system's context.
        """

    def _extra_key(self, context: Context) -> bytes:
        """Bytes of the other inputs that the task depends on (for the memo)."""
        return b""

    def _calc_task(self, context, value) -> None:
        value.set_value(self.task(context))

    def _calc_jacobian(self, context, output) -> None:
        output.set_value(self._task_entry.Eval(context).jacobian)

    def _calc_error(self, context, output) -> None:
        output.set_value(self._task_entry.Eval(context).error)

    def _calc_value(self, context, output) -> None:
        if self._task_entry.is_out_of_date(context):
            output.SetAtIndex(0, self.value(context))
        else:
            output.SetAtIndex(0, self._task_entry.Eval(context).value)


class PotentialField(Primitive):
    """A primitive that follows the gradient of a scalar field c(q) (one task row, damping 1).

    .. pydrake_system::

        name: PotentialField
        input_ports:
        - state
        output_ports:
        - jacobian
        - error
        - value

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``jacobian`` (output): abstract, a 1 × n ndarray, ∇cᵀ, J (n the commanded joints).
        - ``error`` (output): abstract, an ndarray of 1, e, the desired rate of the objective.
        - ``value`` (output): vector of 1, the objective's current value (for logs).

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (`Primitive`).
        name: The system's name.
    """

    damping = 1.0

    @property
    def task_rows(self) -> int:
        """One row: the field's gradient."""
        return 1
