"""The teacher as a function of the observation; on the simulator, its episodes fill the buffer and are cloned."""

from __future__ import annotations

import numpy as np
import pytest

from invman.residual.env import ObservationLayout, ResidualEnv
from invman.residual.teacher import AT_GOAL, LET_GO, PLACED, restoring_action
from invman.residual.train import replay_buffer

GOAL_SCALE, TIME_LEFT, TOOL_SCALE = (
    ObservationLayout.GOAL_SCALE,
    ObservationLayout.TIME_LEFT,
    ObservationLayout.TOOL_SCALE,
)


def _obs(tcp_minus_obj, width, obj, goal=(0.0, 0.0, 0.02), time_left=1.0):
    observation = np.zeros(10, dtype=np.float32)
    observation[:3] = np.asarray(tcp_minus_obj) / TOOL_SCALE
    observation[3] = width
    observation[TIME_LEFT] = time_left
    return {
        "observation": observation,
        "achieved_goal": (np.asarray(obj) / GOAL_SCALE).astype(np.float32),
        "desired_goal": (np.asarray(goal) / GOAL_SCALE).astype(np.float32),
    }


def test_the_phase_follows_from_the_observation():
    away = (0.02, 0.0, 0.02)  # the cube 2 cm from the goal in x
    # hand above the cube, open: descend onto it (down, fingers open)
    action = restoring_action(_obs((0.0, 0.0, 0.05), 1.0, away))
    assert action[2] < -0.9 and action[3] == 1.0
    # hand around the cube, still open: close without moving
    action = restoring_action(_obs((0.0, 0.0, 0.001), 1.0, away))
    np.testing.assert_allclose(action[:3], 0.0, atol=1e-6)
    assert action[3] == -1.0
    # holding it (fingers at the cube's 4 cm): carry it toward the goal (-x), fingers closed
    action = restoring_action(_obs((0.0, 0.0, 0.0), 0.5, away))
    assert action[0] < -0.5 and action[3] == -1.0
    # holding it at the goal: open without moving
    at_goal = (AT_GOAL / 2, 0.0, 0.02)
    action = restoring_action(_obs((0.0, 0.0, 0.0), 0.5, at_goal))
    assert action[3] == 1.0 and np.abs(action[:3]).max() < 1e-6
    # let go near the goal: back off upwards instead of grasping again
    placed = (PLACED / 2, 0.0, 0.02)
    action = restoring_action(_obs((0.0, 0.0, 0.0), 1.0, placed))
    assert action[2] > 0.9 and action[3] == 1.0
    # the same open hand with the cube beyond PLACED: grasp it again
    action = restoring_action(_obs((0.0, 0.0, 0.0), 1.0, (2 * PLACED, 0.0, 0.02)))
    assert action[3] == -1.0


def test_it_lets_go_when_the_budget_runs_out():
    away = (0.02, 0.0, 0.02)
    late = LET_GO / 2
    # still carrying the cube 2 cm short: open in place (rising while closed would lift and drop it)
    action = restoring_action(_obs((0.0, 0.0, 0.0), 0.5, away, time_left=late))
    assert action[3] == 1.0 and np.abs(action[:3]).max() < 1e-6
    # fingers open around it, far from the goal: back off upwards instead of grasping again
    action = restoring_action(_obs((0.0, 0.0, 0.0), 1.0, away, time_left=late))
    assert action[2] > 0.9 and action[3] == 1.0
    # hand above it: no new descent
    action = restoring_action(_obs((0.0, 0.0, 0.05), 1.0, away, time_left=late))
    assert action[2] >= 0.0 and action[3] == 1.0
    # the same states with time left: carry, grasp again, descend
    assert restoring_action(_obs((0.0, 0.0, 0.0), 0.5, away))[3] == -1.0
    assert restoring_action(_obs((0.0, 0.0, 0.0), 1.0, away))[3] == -1.0
    assert restoring_action(_obs((0.0, 0.0, 0.05), 1.0, away))[2] < -0.9


def test_actions_stay_in_the_action_box():
    rng = np.random.default_rng(0)
    for _ in range(200):
        obs = _obs(rng.uniform(-0.2, 0.2, 3), rng.uniform(0, 1), rng.uniform(-0.1, 0.1, 3), time_left=rng.uniform())
        action = restoring_action(obs)
        assert action.shape == (4,) and action.dtype == np.float32
        assert np.all(np.abs(action) <= 1.0)


@pytest.mark.sim
def test_scripted_demonstrations_restore_fill_the_buffer_and_are_cloned(pushcube, handoff_setup, tmp_path):
    from invman.residual.learner import DemoSAC
    from invman.residual.teacher import seed_replay_buffer

    world, handoffs, target = handoff_setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    model = DemoSAC("MultiInputPolicy", env, seed=0, device="cpu", bc_weight=1.0, **replay_buffer(4))
    summary, observations, actions = seed_replay_buffer(model, env, 4, seed=1)
    assert summary["steps"] == 4 * pushcube.residual.episode_steps == model.replay_buffer.size() == len(actions)
    assert summary["success"] >= 0.75  # the script grasps, carries and lets go within the budget
    assert set(observations) == {"observation", "achieved_goal", "desired_goal"}
    model.replay_buffer.sample(8)  # relabelled samples get their rewards from env.compute_reward
    model.set_demonstrations(observations, actions)
    first = model.pretrain(1)
    assert model.pretrain(300, learning_rate=1e-3) < first / 2  # the actor clones the script ...
    assert model.clone_optimizer.param_groups[0]["lr"] == model.learning_rate  # ... at SAC's rate after
    import torch as th

    batch = {k: th.as_tensor(v[:64]) for k, v in observations.items()}
    spread = model.actor.get_action_dist_params(batch)[1].exp().mean().item()
    assert 0.05 < spread < 0.3  # ... and its spread is pulled to PRETRAIN_STD (0.1), not left at ~1
    # DAgger pairs grow the cloning set; what was there stays
    model.add_demonstrations({k: v[:3] for k, v in observations.items()}, actions[:3])
    for _ in range(3):
        model.add_demonstrations(observations, actions)
    grown, grown_actions = model.demonstrations()
    assert len(grown_actions) == 4 * len(actions) + 3
    np.testing.assert_array_equal(grown["achieved_goal"][: len(actions)], observations["achieved_goal"])
    np.testing.assert_array_equal(grown_actions[-len(actions) :], actions)
    model.save(tmp_path / "policy.zip")
    assert "demo_actions" not in _saved_attributes(tmp_path / "policy.zip")  # demonstrations stay out of policies


def _saved_attributes(path):
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(path, device="cpu")
    return data
