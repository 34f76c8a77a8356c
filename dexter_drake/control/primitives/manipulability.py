"""φ_kc, the kinematic conditioning controller: ascend the measure of manipulability (Eqs. 2, 4).

κ_m = sqrt(det(J Jᵀ)) (Yoshikawa) of each end frame's 6 × n spatial Jacobian w.r.t. the commanded
joints that move it (root to tip; the other commanded joints' columns are zero and do not change
κ_m). With several frames the objective is their mean κ_m — the paper's bimanual objective
(Sec. VI-B) generalised. The gradient comes in closed form from J's columns (the chain's
kinematic Hessian contracted analytically: no AutoDiff, no finite differences, no n × 6 × n
tensor; κ_m and its gradient in one compiled call, `conditioning.manipulability_and_gradient`); it
holds for revolute and prismatic joints alike (a prismatic column is [0; a], for which
the Hessian's two cases, `dexter_drake.control.conditioning.revolute_chain_hessian`, still hold).

A frame moved by a mimic joint (a follower of a commanded leader, `CommandedJoints.couplers`):
its chain holds the follower as a coordinate of its own, q_chain = M·q_c + offset (M's follower
row ρ at its leader's column), so J = J_chain·M over the commanded columns that move the frame and
∂κ_m/∂q_c = Mᵀ·(Σ_ab W_ab (H[j]·M)_ab)_j with the chain's Hessian H and W = ∂κ/∂J
(`conditioning.kappa_weight`) — the general contraction, not the compiled one.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import Frame

from dexter_drake.control.errors import ControlError
from dexter_drake.control.fields.conditioning import kappa, kappa_weight
from dexter_drake.control.fields.kinematics import ChainKinematics, inboard_joints, revolute_chain_hessian
from dexter_drake.control.fields.manipulability import manipulability, manipulability_and_gradient
from dexter_drake.control.primitives.primitive import PotentialField, Task, potential_task


class ManipulabilityController(PotentialField):
    """φ_kc: a 1 × n potential task ascending the mean κ_m of `frames` (Eq. 4).

    κ_m of a 6 × k Jacobian with k < 6 joints is identically 0, so a frame moved by 3 to 5
    commanded joints (a 5-joint arm such as the SO-100) is conditioned on the rows those joints
    can span: κ_m of its 3 × k translational Jacobian J_v, sqrt(det(J_v J_vᵀ)) (`measured_rows`;
    `notes` says so).

    .. pydrake_system::

        name: ManipulabilityController
        input_ports:
        - state
        output_ports:
        - jacobian
        - error
        - value

    Ports:
        - ``state`` (input): vector, the plant's [q; v] (n_q + n_v).
        - ``jacobian`` (output): abstract, a 1 × n ndarray, ∂κ̄_m/∂qᵀ (n the commanded joints).
        - ``error`` (output): abstract, an ndarray of 1, α‖∇κ̄_m‖².
        - ``value`` (output): vector of 1, the mean κ_m of the frames.

    Args:
        plant: The plant, finalized.
        joints: The commanded joints (a `CommandedJoints`, Joint objects or names), the columns of
            every J.
        frames: The end frames (e.g. one flange, or both of a bimanual robot); each moved by at
            least three commanded joints (below six, its translational κ_m; class docstring).
        gain: α, which sets e = α‖∇κ‖² (so J⁺e = α∇κ), 1/s.
        name: The system's name; default a unique name from `default_name`.

    Raises:
        ControlError: No frame, a frame moved by fewer than three commanded joints, or a bad
            joint (`CommandedJoints.of`).
    """

    default_name = "kc"

    def __init__(self, plant: MultibodyPlant, joints, frames: Sequence[Frame], *, gain: float = 5.0,
                 name: str | None = None):
        super().__init__(plant, joints, name=name)
        if not frames:
            raise ControlError("φ_kc needs at least one frame")
        self.gain = gain
        self.frames = list(frames)
        self._chains, self._columns, self._maps = [], [], []
        self.measured_rows: list[str] = []  # per frame: "spatial" (6 × k) or "translational" (3 × k)
        self.notes: list[str] = []
        for frame in self.frames:
            chain, columns, mapping = self._coupled_chain(frame)
            if len(columns) < 3:
                raise ControlError(
                    f"φ_kc: only {len(columns)} commanded joints move frame '{frame.name()}'; κ_m "
                    "needs at least 3 (the translational rows) or 6 (the spatial Jacobian)")
            if len(columns) < 6:
                self.measured_rows.append("translational")
                self.notes.append(
                    f"kc: {len(columns)} commanded joints move frame '{frame.name()}', too few for "
                    f"the 6 × n spatial κ_m (identically 0 below 6); conditioning κ_m of its "
                    f"3 × {len(columns)} translational Jacobian instead")
            else:
                self.measured_rows.append("spatial")
            self._chains.append(ChainKinematics(plant, frame, chain))
            self._columns.append(columns)
            self._maps.append(mapping)

    def _coupled_chain(self, frame):
        """(chain joints, their commanded columns, M or None): without mimic joints on the path
        `CommandedJoints.chain_to`'s; with them the chain also holds the followers and M maps the
        commanded columns that move the frame to the chain's coordinates (module docstring)."""
        if not self.joints.followers_moving(frame):
            chain, columns = self.joints.chain_to(frame)
            return chain, columns, None
        ratio = {c.follower.index(): (c.leader, c.ratio) for c in self.joints.couplers}
        chain, sources = [], []
        for joint in inboard_joints(self.plant, frame):
            if joint.index() in ratio:
                leader, rho = ratio[joint.index()]
                chain.append(joint)
                sources.append((self.joints.column(leader), rho))
            elif any(joint.index() == c.index() for c in self.joints.joints):
                chain.append(joint)
                sources.append((self.joints.column(joint), 1.0))
        columns = np.array(sorted({k for k, _ in sources}))
        mapping = np.zeros((len(chain), columns.size))
        for j, (k, rho) in enumerate(sources):
            mapping[j, int(np.searchsorted(columns, k))] += rho
        return chain, columns, mapping

    def _value_and_gradient(self, k: int, plant_context) -> tuple[float, np.ndarray]:
        """κ_m of frame k and its gradient over the frame's commanded columns."""
        J, M = self._chains[k].jacobian(plant_context), self._maps[k]
        rows = slice(0, 6) if self.measured_rows[k] == "spatial" else slice(3, 6)  # J = [ω; v]
        if M is None and rows.start == 0:
            return manipulability_and_gradient(J)
        H = revolute_chain_hessian(J)
        if M is not None:
            J, H = J @ M, H @ M
        W = kappa_weight(J[rows])
        gradient = np.einsum("ab,jab->j", W, H[:, rows, :])
        return kappa(J[rows]), gradient if M is None else M.T @ gradient

    def frame_manipulability(self, plant_context) -> list[float]:
        """κ_m of each frame, in the order of `frames` (alias: ``arm_manipulability``): of its
        translational rows where fewer than six joints move it.

        Args:
            plant_context: A plant context at the configuration.

        Returns:
            One κ_m per frame.
        """
        out = []
        for c, M, rows in zip(self._chains, self._maps, self.measured_rows, strict=True):
            J = c.jacobian(plant_context) if M is None else c.jacobian(plant_context) @ M
            out.append(manipulability(J) if rows == "spatial" else kappa(J[3:]))
        return out

    arm_manipulability = frame_manipulability

    def compute_task(self, plant_context) -> Task:
        """The task at `plant_context`: J = ∂κ̄_m/∂qᵀ, e = α‖∇κ̄_m‖², κ̄_m the frames' mean κ_m.

        Args:
            plant_context: The scratch plant context at the state input.

        Returns:
            The task; its value is κ̄_m.
        """
        gradient = np.zeros(self.num_joints)
        values = []
        for k, columns in enumerate(self._columns):
            value, frame_gradient = self._value_and_gradient(k, plant_context)
            values.append(value)
            gradient[columns] += frame_gradient
        k = len(self._chains)
        return potential_task(gradient / k, self.gain, ascend=True, value=sum(values) / k)
