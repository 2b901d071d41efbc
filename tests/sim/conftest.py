"""Fixtures for the simulator tests (builders live in ``simkit``)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from simkit import TABLE_TOP, slab

from neurosym.sim.world import World


@pytest.fixture
def table_world() -> Iterator[World]:
    """A table slab and nothing on it."""
    world = World()
    world.add_part(slab("table", (-0.4, 0.3, 0.0), (0.4, 0.9, TABLE_TOP)))
    yield world
    world.close()
