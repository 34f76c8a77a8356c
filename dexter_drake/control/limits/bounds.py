"""`Bounds`: one inequality level lower ≤ A·q̇ ≤ upper, as limits publish it and the hierarchical
solve reads it."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Bounds:
    """An inequality level: lower ≤ matrix · q̇ ≤ upper, row by row (±inf for no bound).

    matrix: m × n (a 1-D matrix is one row); lower, upper: m. `names` optionally labels the rows
    (e.g. the joint or the body pair), for diagnostics.
    """

    matrix: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    names: tuple[str, ...] = ()
    unit_rows: bool = False  # every row of `matrix` has norm 1 (a box): no scaling needed

    @classmethod
    def box(cls, lower, upper, names: Sequence[str] = ()) -> Bounds:
        """lower ≤ q̇ ≤ upper, elementwise (n rows of the identity)."""
        lower, upper = np.asarray(lower, float), np.asarray(upper, float)
        return cls(_identity(len(lower)), lower, upper, tuple(names), unit_rows=True)


def _identity(n: int) -> np.ndarray:
    eye = _IDENTITIES.get(n)
    if eye is None:
        eye = _IDENTITIES[n] = np.eye(n)
        eye.flags.writeable = False
    return eye


_IDENTITIES: dict[int, np.ndarray] = {}
