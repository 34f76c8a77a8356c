"""The range-of-motion field c_rom (Eqs. 6-8) and its gradient, pure numpy."""

from __future__ import annotations

import numpy as np

# --- Range-of-motion field (Sec. V-C) -------------------------------------------------------------


def rom_constants(q_min, q_max) -> tuple[np.ndarray, np.ndarray]:
    """(q̄, π/(q_max − q_min)): the centre of each range and dr_i/dq_i (Eq. 7).

    A joint with an infinite limit (a continuous revolute joint, an unbounded prismatic one) has no
    centre: it gets q̄ = 0 and scale 0, so r_i ≡ 0 — it is treated as centred everywhere, with zero
    gradient and no term in c_rom (`rom_field`). Finite limits give the values of Eq. 7 unchanged.

    Args:
        q_min: Lower joint limits (n,), rad (revolute) or m (prismatic); may be −inf.
        q_max: Upper joint limits (n,), same units; may be +inf.

    Returns:
        (centre, scale): q̄ (n,) in rad (or m) and π/(q_max − q_min) (n,) in 1/rad (or 1/m).
    """
    q_min, q_max = np.asarray(q_min, dtype=float), np.asarray(q_max, dtype=float)
    bounded = np.isfinite(q_min) & np.isfinite(q_max)
    if bounded.all():
        return 0.5 * (q_max + q_min), np.pi / (q_max - q_min)
    lo, hi = np.where(bounded, q_min, 0.0), np.where(bounded, q_max, 1.0)
    return np.where(bounded, 0.5 * (hi + lo), 0.0), np.where(bounded, np.pi / (hi - lo), 0.0)


def rom_field(q: np.ndarray, centre: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, float]:
    """(dc_rom/dq, c_rom) at q from `rom_constants` (Eqs. 6–8).

    One phase r(q) for both, the values of `rom_gradient` and `rom_potential` bit for bit (a
    controller's every tick). Only bounded joints (scale ≠ 0) are weighed: an unbounded joint's
    gradient is 0 and its cosine is left out of the sum, so c_rom's minimum is −(number of bounded
    joints).

    Args:
        q: Joint positions (n,), rad (or m).
        centre: q̄ (n,) from `rom_constants`.
        scale: π/(q_max − q_min) (n,) from `rom_constants`, 0 for an unbounded joint.

    Returns:
        (gradient, value): dc_rom/dq (n,) and c_rom (dimensionless).
    """
    r = (q - centre) * scale
    cosines = np.cos(r)
    if not scale.all():
        cosines = cosines[scale != 0]
    return scale * np.sin(r), float(-np.sum(cosines))


def rom_potential(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray) -> float:
    """c_rom(q) = −Σ_i cos(π (q_i − q̄_i)/(q_max,i − q_min,i)) (Eqs. 6-7) over the bounded joints.

    Minimal (−their number) at q̄; a joint with an infinite limit has no term (`rom_constants`).
    q̄ = (q_max + q_min)/2 — the range's centre, as the text says; Eq. 7 misprints a difference.

    Args:
        q: Joint positions (n,), rad (or m).
        q_min: Lower joint limits (n,), same units; may be −inf.
        q_max: Upper joint limits (n,), same units; may be +inf.

    Returns:
        c_rom (dimensionless).
    """
    centre, scale = rom_constants(q_min, q_max)
    return rom_field(np.asarray(q, dtype=float), centre, scale)[1]


def rom_gradient(q: np.ndarray, q_min: np.ndarray, q_max: np.ndarray) -> np.ndarray:
    """dc_rom/dq (n,): π/(q_max − q_min) · sin(r(q)), 0 for a joint with an infinite limit.

    Eq. 8's potential is p_rom = −dc_rom/dq; φ_rom follows p_rom, i.e. *descends* c_rom, toward
    the centre of each bounded joint's range.

    Args:
        q: Joint positions (n,), rad (or m).
        q_min: Lower joint limits (n,), same units; may be −inf.
        q_max: Upper joint limits (n,), same units; may be +inf.

    Returns:
        dc_rom/dq, shape (n,), in 1/rad (or 1/m).
    """
    centre, scale = rom_constants(q_min, q_max)
    return rom_field(np.asarray(q, dtype=float), centre, scale)[0]
