"""The residual tests' shared simulator: one world and two training handoffs per session."""

from __future__ import annotations

import pytest

from invman.pipeline import forward_operator, target_for
from invman.residual.handoffs import valid_handoff
from invman.sim.world import World


@pytest.fixture(scope="session")
def handoff_setup(pushcube):
    world = World(pushcube)
    handoffs = [valid_handoff(pushcube, world, seed) for seed in range(1_000_000, 1_000_002)]
    assert all(handoffs), "PushCube's first two training seeds give valid handoffs"
    target = target_for(pushcube, forward_operator(pushcube))
    yield world, handoffs, target
    world.close()
