"""The handoff posture on the simulator: where the residual's arm starts."""

from __future__ import annotations

import numpy as np
import pytest

from invman.residual.handoffs import perturb, restore, settle_posture


def _tcp_x(world) -> float:
    return float(world.unwrapped.agent.tcp.pose.p[0, 0])


@pytest.mark.sim
def test_a_handoff_beyond_the_upright_reach_is_pitched_so_the_hand_moves_outward(pushcube, handoff_setup):
    world, handoffs, _ = handoff_setup
    restore(world, handoffs[0], pushcube.control_mode)
    # the cube set out at x = 0.16 (StackCube's cubes lie there): upright, the base mode's IK stops short
    perturb(world, "obj", np.array([0.16 - world.position("cube")[0], 0.0]))
    settle_posture(world, pushcube.residual.handoff_height, ["cube"])
    start = _tcp_x(world)
    for _ in range(6):  # 3 cm targets outward: upright, the hand stops within 5 mm of the start
        world.env.step(np.array([0.3, 0.0, 0.0, 1.0], dtype=np.float32))
    assert _tcp_x(world) > start + 0.025
