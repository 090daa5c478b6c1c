"""The residual env on the real simulator: SB3's env checker, snapshot resets, determinism of SAC."""

from __future__ import annotations

import numpy as np
import pytest

from invman.residual.env import ResidualEnv
from invman.residual.handoffs import make_handoffs
from invman.sim.episode import forward_operator, target_for
from invman.sim.world import World

pytestmark = pytest.mark.sim


@pytest.fixture(scope="module")
def setup(pushcube):
    world = World(pushcube)
    handoffs = make_handoffs(pushcube, world, range(1_000_000, 1_000_002), progress=False)
    target = target_for(pushcube, forward_operator(pushcube))
    yield world, handoffs, target
    world.close()


def test_check_env_and_fast_snapshot_reset(pushcube, setup):
    from stable_baselines3.common.env_checker import check_env

    world, handoffs, target = setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    check_env(env, skip_render_check=True)
    assert env.observation_space.shape == (14,)
    obs, info = env.reset(options={"handoff": 0, "offset": [0.015, -0.01]})
    assert info["distance_mm"] == pytest.approx(np.hypot(15, 10), abs=3.0)
    assert list(env.active_mask) == [True, False, False, False]  # only at_pose(cube,src) is active


def test_sac_is_deterministic_for_a_seed(pushcube, setup):
    import torch
    from stable_baselines3 import SAC

    world, handoffs, target = setup
    torch.set_num_threads(1)
    actions = []
    for _ in range(2):
        env = ResidualEnv(pushcube, world, handoffs, target)
        model = SAC("MlpPolicy", env, seed=3, learning_starts=100, batch_size=64, device="cpu")
        model.learn(250)
        obs, _ = env.reset(options={"handoff": 1, "offset": [0.01, 0.01]})
        actions.append(model.predict(obs, deterministic=True)[0])
    np.testing.assert_allclose(actions[0], actions[1], atol=1e-6)


def test_run_with_a_policy_and_a_mismatched_policy(pushcube, setup, tmp_path, capsys):
    import json

    import gymnasium as gym
    from stable_baselines3 import SAC

    from invman.cli import main

    world, handoffs, target = setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    SAC("MlpPolicy", env, seed=0, learning_starts=10, buffer_size=100, device="cpu").learn(20)
    model = SAC("MlpPolicy", env, seed=0, learning_starts=10, buffer_size=100, device="cpu")
    model.save(tmp_path / "policy.zip")
    assert main(["run", "--task", "pushcube", "--seed", "7", "--policy", str(tmp_path / "policy.zip"), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["residual_steps"] == pushcube.residual.episode_steps
    assert data["residual_active"] == ["at_pose(cube,src)"] or data["perturbed_distance_mm"] < 10.0
    assert set(data["final_literals"]) == set(data["literals"])
    SAC("MlpPolicy", gym.make("Pendulum-v1"), device="cpu").save(tmp_path / "pendulum.zip")
    argv = [
        "eval",
        "--task",
        "pushcube",
        "--method",
        "ours",
        "--seeds",
        "0:1",
        "--policy",
        str(tmp_path / "pendulum.zip"),
    ]
    assert main(argv) == 2
    assert "expects observations of shape (3,)" in capsys.readouterr().err
