"""Policies: the shipped one fits the env; run and eval check a policy before any simulation."""

from __future__ import annotations

import json

import pytest

from invman.residual.env import ResidualEnv
from invman.residual.policy import load_policy
from invman.residual.train import replay_buffer

pytestmark = pytest.mark.sim


def test_run_with_a_policy_and_a_mismatched_policy(pushcube, handoff_setup, tmp_path, capsys):
    import gymnasium as gym
    from stable_baselines3 import SAC

    from invman.cli import main
    from invman.residual.learner import ResidualSAC

    world, handoffs, target = handoff_setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    model = ResidualSAC(
        "MultiInputPolicy",
        env,
        seed=0,
        learning_starts=10,
        device="cpu",
        base="none",
        residual_scale=1.0,
        task="pushcube",
        reward="one_sided",
        **replay_buffer(4),
    )
    model.save(tmp_path / "policy.zip")
    # a plain SB3 file does not say how it acts: refused, not guessed
    SAC("MultiInputPolicy", env, seed=0, device="cpu", **replay_buffer(4)).save(tmp_path / "plain.zip")
    assert main(["run", "--task", "pushcube", "--seed", "7", "--policy", str(tmp_path / "plain.zip")]) == 2
    assert "does not record its base and residual_scale" in capsys.readouterr().err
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
    assert "pendulum.zip does not record its base" in capsys.readouterr().err


def test_the_shipped_policy_fits_the_env(pushcube, handoff_setup):
    world, handoffs, target = handoff_setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    # raises if it was made for another env
    model = load_policy(pushcube.directory / "policy.zip", pushcube, target)
    obs, _ = env.reset(options={"handoff": 0, "offset": [0.01, 0.0]})
    assert env.action_space.contains(model.predict(obs, deterministic=True)[0])


def test_a_policy_of_another_action_layout_is_refused_naming_both():
    from invman.errors import PolicyError
    from invman.pipeline import forward_operator, target_for
    from invman.tasks.config import load_task
    from invman.tasks.overrides import setting_overlay

    turning = load_task("pushcube", overlay=setting_overlay(["residual.action=position_yaw"]))
    target = target_for(turning, forward_operator(turning))
    with pytest.raises(
        PolicyError,
        match=r"acts with action layout 'position' \(dx, dy, dz, gripper\), task pushcube's env takes 'position_yaw' \(dx, dy, dz, gripper, dyaw\)",
    ):
        load_policy(turning.directory / "policy.zip", turning, target)


def test_each_restored_object_is_measured_where_there_are_several(pushcube, handoff_setup, stackpyramid_env):
    import numpy as np

    from invman.residual.policy import evaluate_policy_on, final_infos

    def still(obs):  # the fingers open, the arm still: whatever the handoff left is measured
        return np.array([0.0, 0.0, 0.0, 1.0], dtype=np.float32)

    world, handoffs, target = handoff_setup
    single = evaluate_policy_on(ResidualEnv(pushcube, world, handoffs, target), still, 1, 0)
    assert "by_object" not in single  # one object: its distance is the distance
    env = stackpyramid_env
    infos = final_infos(env, still, 3, 0)
    result = evaluate_policy_on(env, still, 3, 0)
    assert set(result["by_object"]) == {"cubeA", "cubeC"}
    for info in infos:
        each = info["by_object"]
        assert info["distance_mm"] == pytest.approx(max(o["distance_mm"] for o in each.values()))
        holds = dict(zip(env.literal_names, info["literals_hold"], strict=True))
        assert [each[o]["restored"] for o in ("cubeA", "cubeC")] == [
            float(holds["at_pose(cubeA,srcA)"]),
            float(holds["at_pose(cubeC,srcC)"]),
        ]
    mean_a = np.mean([i["by_object"]["cubeA"]["distance_mm"] for i in infos])
    assert result["by_object"]["cubeA"]["distance_mm"] == pytest.approx(mean_a)
