"""Standard Denavit-Hartenberg kinematics of the 7-DOF Barrett WAM, pure numpy.

This is the independent reference the Drake model is checked against (docs/models.md; Barrett WAM
manual D1001 Tables 5-6, libbarrett ``wam7w.conf``): T_{i-1,i} = Rz(θ_i)·Tz(d_i)·Tx(a_i)·Rx(α_i).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class DHLink:
    """One standard-DH row: link length a (m), twist α (rad), offset d (m), joint limits (rad)."""

    a: float
    alpha: float
    d: float
    q_min: float
    q_max: float


WAM_DH: tuple[DHLink, ...] = (
    DHLink(0.0, -np.pi / 2, 0.0, -2.6, 2.6),
    DHLink(0.0, np.pi / 2, 0.0, -2.0, 2.0),
    DHLink(0.045, -np.pi / 2, 0.55, -2.8, 2.8),
    DHLink(-0.045, np.pi / 2, 0.0, -0.9, 3.1),
    DHLink(0.0, -np.pi / 2, 0.30, -4.76, 1.24),
    DHLink(0.0, np.pi / 2, 0.0, -1.6, 1.6),
    DHLink(0.0, 0.0, 0.060, -3.0, 3.0),
)

WAM_Q_MIN = np.array([link.q_min for link in WAM_DH])
WAM_Q_MAX = np.array([link.q_max for link in WAM_DH])


def dh_transform(link: DHLink, theta: float) -> np.ndarray:
    """Homogeneous transform from DH frame i-1 to frame i at joint angle θ."""
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(link.alpha), np.sin(link.alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, link.a * ct],
            [st, ct * ca, -ct * sa, link.a * st],
            [0.0, sa, ca, link.d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def frame_poses(q: np.ndarray, links: tuple[DHLink, ...] = WAM_DH) -> list[np.ndarray]:
    """Poses X_0i of DH frames 0..n in frame 0 (a list of n + 1 homogeneous matrices)."""
    X = [np.eye(4)]
    for link, theta in zip(links, q, strict=True):
        X.append(X[-1] @ dh_transform(link, theta))
    return X


def forward_kinematics(q: np.ndarray, links: tuple[DHLink, ...] = WAM_DH) -> np.ndarray:
    """Pose X_0n of the last DH frame (the WAM's flange, frame 7) in DH frame 0."""
    return frame_poses(q, links)[-1]


def geometric_jacobian(q: np.ndarray, links: tuple[DHLink, ...] = WAM_DH) -> np.ndarray:
    """6 × n geometric Jacobian [ω; v] of the last frame's origin, expressed in frame 0.

    Joint i rotates about z of DH frame i-1, so column i is [z_{i-1}; z_{i-1} × (p_n − p_{i-1})].
    """
    X = frame_poses(q, links)
    p_n = X[-1][:3, 3]
    J = np.zeros((6, len(links)))
    for i in range(len(links)):
        z = X[i][:3, 2]
        J[:3, i] = z
        J[3:, i] = np.cross(z, p_n - X[i][:3, 3])
    return J
