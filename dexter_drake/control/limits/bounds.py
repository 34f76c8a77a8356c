"""`Bounds`: one inequality level lower ≤ A·q̇ ≤ upper, as limits publish it and the hierarchical
solve reads it."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Bounds:
    """An inequality level: lower ≤ matrix · q̇ ≤ upper, row by row (±inf for no bound).

    Attributes:
        matrix: The rows A, m × n (a 1-D matrix is one row).
        lower: The lower bounds (m,), ±inf for none; in the units of A·q̇.
        upper: The upper bounds (m,), ±inf for none.
        names: Optional labels of the rows (e.g. the joint or the body pair), for diagnostics.
        unit_rows: Every row of `matrix` has norm 1 (a box): no scaling needed.
    """

    matrix: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    names: tuple[str, ...] = ()
    unit_rows: bool = False  # every row of `matrix` has norm 1 (a box): no scaling needed

    @classmethod
    def box(cls, lower, upper, names: Sequence[str] = ()) -> Bounds:
        """lower ≤ q̇ ≤ upper, elementwise (n rows of the identity).

        Args:
            lower: The lower bounds (n,), rad/s (or m/s), −inf for none.
            upper: The upper bounds (n,), +inf for none.
            names: Optional labels of the rows (the joints).

        Returns:
            The bounds, with `unit_rows` set.
        """
        lower, upper = np.asarray(lower, float), np.asarray(upper, float)
        return cls(_identity(len(lower)), lower, upper, tuple(names), unit_rows=True)


def _identity(n: int) -> np.ndarray:
    eye = _IDENTITIES.get(n)
    if eye is None:
        eye = _IDENTITIES[n] = np.eye(n)
        eye.flags.writeable = False
    return eye


_IDENTITIES: dict[int, np.ndarray] = {}
