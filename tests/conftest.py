"""Shared fixtures: one built station per test module (building costs ~0.2 s, simulating more)."""

from __future__ import annotations

import pytest
from hypothesis import settings

from dexter_drake.dexter.station import build_station

# One seed, one report: hypothesis draws the same examples on every run (a property test that
# fails fails every time, on every machine), and keeps no database of earlier failures.
settings.register_profile("seeded", derandomize=True, database=None)
settings.load_profile("seeded")


@pytest.fixture(scope="module")
def station():
    return build_station()


def pytest_collection_modifyitems(items):
    """Under pytest-xdist's ``--dist loadgroup`` (pyproject.toml), a module without an
    ``xdist_group`` mark is a group of its own, as under ``--dist loadscope`` (its module fixtures
    built once); the modules that share `recorded_inspection`, a per-process cache, carry one group
    mark so that one worker runs them and the inspection once."""
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(item.module.__name__))
