"""The arm's numbers that restate ManiSkill's: the gripper's joint targets, read off the live controller."""

from __future__ import annotations

import numpy as np
import pytest

from invman.sim.arm import FINGER_TARGETS, finger_entry


@pytest.mark.sim
def test_a_finger_entry_targets_the_width_it_was_made_for():
    from invman.sim.world import World
    from invman.tasks.config import load_task

    world = World(load_task("pushcube"))
    try:
        world.reset(0)
        gripper = world.unwrapped.agent.controller.controllers["gripper"]
        assert (float(gripper.config.lower), float(gripper.config.upper)) == FINGER_TARGETS
        widths = []
        for width in (0.05, 0.07):  # the fingers free in the air above the table
            for _ in range(15):
                world.step(np.array([0.0, 0.0, 0.0, finger_entry(width)], dtype=np.float32))
            qpos = np.asarray(world.unwrapped.agent.robot.get_qpos()).reshape(-1)
            widths.append(float(qpos[-1] + qpos[-2]))
    finally:
        world.close()
    np.testing.assert_allclose(widths, [0.05, 0.07], atol=0.002)
