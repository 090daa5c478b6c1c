"""The residual tests' shared simulators: PushCube's world with two training handoffs, and a StackPyramid env
on one training handoff (two restored objects), each made once per session."""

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


@pytest.fixture(scope="session")
def stackpyramid_env():
    from invman.residual.env import ResidualEnv
    from invman.tasks.config import load_task

    config = load_task("stackpyramid")
    world = World(config)
    handoff = next(h for seed in range(1_000_000, 1_000_010) if (h := valid_handoff(config, world, seed)))
    yield ResidualEnv(config, world, [handoff], target_for(config, forward_operator(config)))
    world.close()
