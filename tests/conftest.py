"""Shared fixtures: one built station per test module (building costs ~0.2 s, simulating more)."""

from __future__ import annotations

import pytest

from dexter_drake.station import build_station


@pytest.fixture(scope="module")
def station():
    return build_station()
