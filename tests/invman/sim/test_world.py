"""Real ManiSkill on CPU: a world's control step leaves the state ManiSkill's own ``env.step`` leaves."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from invman.sim.arm import POSE_MODE
from invman.sim.world import World
from invman.tasks.config import load_task

pytestmark = pytest.mark.sim
BASE_MODE = "pd_ee_delta_pos"


def _flat(state: dict, prefix: str = "") -> dict[str, torch.Tensor]:
    out: dict[str, torch.Tensor] = {}
    for key, value in state.items():
        if isinstance(value, dict):
            out.update(_flat(value, f"{prefix}{key}/"))
        else:
            out[prefix + key] = value.clone()
    return out


def _trajectory(world: World, through_gym: bool) -> list[dict[str, torch.Tensor]]:
    """Random actions that close the fingers on and knock the cubes, in both control modes."""
    world.reset(3)
    rng = np.random.default_rng(0)
    states = []
    for i in range(60):
        # the residual's 4-D action in the base mode, then the primitives' delta pose; each switches
        # the control mode as the residual env and the primitives do
        mode, size = (BASE_MODE, 4) if i % 20 < 10 else (POSE_MODE, 7)
        action = {
            "control_mode": mode,
            "action": torch.from_numpy(rng.uniform(-0.6, 0.6, size).astype(np.float32)[None]),
        }
        if through_gym:
            world.env.step(action)
        else:
            world.step(action)
        states.append(_flat(world.state()))
    return states


def test_a_control_step_leaves_the_state_envs_step_leaves():
    world = World(load_task("stackcube"))  # two objects: where the skipped evaluation costs most
    try:
        ours, gyms = _trajectory(world, through_gym=False), _trajectory(world, through_gym=True)
    finally:
        world.close()
    for step, (a, b) in enumerate(zip(ours, gyms, strict=True)):
        for key in a:
            assert torch.equal(a[key], b[key]), f"step {step}: {key} differs"
    robot = next(key for key in ours[0] if key.startswith("articulations/"))
    assert float((ours[-1][robot] - ours[0][robot]).abs().max()) > 0.01  # the arm moved: the comparison has content
