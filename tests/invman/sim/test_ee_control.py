"""The arm controllers' arithmetic in numpy gives ManiSkill's numbers bit for bit: the pose algebra on
random poses (no simulator), and whole trajectories in both control modes on the real CPU simulator."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from invman.sim import ee_control
from invman.sim.ee_control import hand_at_base, shifted


def _random_poses(rng: np.random.Generator, count: int) -> tuple[np.ndarray, np.ndarray]:
    q = rng.normal(size=(count, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return rng.uniform(-1.0, 1.0, (count, 3)).astype(np.float32), q.astype(np.float32)


def test_the_hand_at_base_and_its_shift_are_maniskills_bit_for_bit():
    from mani_skill.utils.structs import Pose

    rng = np.random.default_rng(0)
    root_p, root_q = _random_poses(rng, 100)
    hand_p, hand_q = _random_poses(rng, 100)
    deltas = rng.uniform(-0.1, 0.1, (100, 3)).astype(np.float32)
    for i in range(100):
        root = Pose.create_from_pq(torch.from_numpy(root_p[i : i + 1]), torch.from_numpy(root_q[i : i + 1]))
        hand = Pose.create_from_pq(torch.from_numpy(hand_p[i : i + 1]), torch.from_numpy(hand_q[i : i + 1]))
        at_base = root.inv() * hand
        target = Pose.create(torch.from_numpy(deltas[i : i + 1])) * at_base
        p, q = hand_at_base(root_p[i], root_q[i], hand_p[i], hand_q[i])
        assert np.array_equal(np.array(p, dtype=np.float32), at_base.p[0].numpy())
        assert np.array_equal(np.array(q, dtype=np.float32), at_base.q[0].numpy())
        shifted_p, shifted_q = shifted(tuple(np.float32(v) for v in deltas[i]), p, q)
        assert np.array_equal(np.array(shifted_p, dtype=np.float32), target.p[0].numpy())
        assert np.array_equal(np.array(shifted_q, dtype=np.float32), target.q[0].numpy())


def _flat_state(world) -> np.ndarray:
    values: list[np.ndarray] = []

    def walk(node) -> None:
        if isinstance(node, dict):
            for key in sorted(node):
                walk(node[key])
        else:
            values.append(np.asarray(node).ravel())

    walk(world.state())
    return np.concatenate(values)


@pytest.mark.sim
@pytest.mark.parametrize("task", ["stackcube", "turncube"])  # base mode delta position; delta pose
def test_control_steps_leave_the_states_maniskills_controller_leaves(task):
    from invman.sim.world import World
    from invman.tasks.config import load_task

    world = World(load_task(task))
    initial = world.unwrapped.agent.control_mode
    rng = np.random.default_rng(1)
    actions: list = []
    current = None
    for i in range(80):  # both modes, switched by a named mode; plain and batched arrays; beyond [-1, 1]
        mode = "pd_ee_delta_pose" if (i // 15) % 2 else "pd_ee_delta_pos"
        values = rng.uniform(-1.4, 1.4, 7 if mode == "pd_ee_delta_pose" else 4).astype(np.float32)
        values[-1] = rng.choice([-1.0, 1.0])
        if mode == current and rng.random() < 0.5:
            actions.append(values if mode == initial and rng.random() < 0.5 else values[None])
        else:
            actions.append({"control_mode": mode, "action": torch.from_numpy(values[None])})
        current = mode
    trajectories = []
    try:
        world.reset(4)
        for action in actions[:1] + actions[15:16]:  # each mode's action is this module's to set
            assert ee_control.set_action(world.unwrapped, action)
        for ours in (True, False):
            world.reset(4)
            states = []
            for action in actions:
                if ours:
                    world.step(action)
                else:
                    with torch.no_grad():
                        world.unwrapped._step_action(action)
                states.append(_flat_state(world))
            trajectories.append(np.stack(states))
        world.reset(4)
        with pytest.raises(ValueError, match="NaN"):
            world.step({"control_mode": "pd_ee_delta_pos", "action": torch.full((1, 4), float("nan"))})
    finally:
        world.close()
    ours, maniskills = trajectories
    for step in range(len(actions)):
        assert np.array_equal(ours[step], maniskills[step]), f"{task}: step {step} differs"
    assert np.abs(ours[-1] - ours[0]).max() > 0.01  # the arm moved: the comparison has content
