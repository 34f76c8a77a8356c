"""Default names of the library's systems, unique in a process as Drake needs them in a diagram.

Two systems with one name fail in `DiagramBuilder.Build` ("Non-unique name"). A primitive or limit
built without a name takes its class's ``default_name`` ("pos") the first time and
"pos_2", "pos_3", … after, so that two hand-wired `PositionController` s build; a law's wiring
(`reach`, Dexter's station) names every system it builds.
"""

from __future__ import annotations

from collections import Counter

_TAKEN: Counter[str] = Counter()


def default_system_name(base: str) -> str:
    """`base` the first time it is asked for in this process, then `base`_2, `base`_3, …"""
    _TAKEN[base] += 1
    count = _TAKEN[base]
    return base if count == 1 else f"{base}_{count}"
