"""Plain data for JSON: what the experiments return and the commands print."""

from __future__ import annotations

import math

import numpy as np


def json_safe(value):
    """`value` with NaN and inf as None and numpy scalars as Python numbers (JSON-safe)."""
    if isinstance(value, float):
        return None if not math.isfinite(value) else value
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.generic):
        return json_safe(value.item())
    return value
