"""The residual env on the real simulator: SB3's env checker, snapshot resets, determinism of SAC."""

from __future__ import annotations

import json

import numpy as np
import pytest

from invman.residual.env import GOAL_SCALE, TIME_LEFT, ResidualEnv
from invman.residual.handoffs import make_handoffs
from invman.residual.train import replay_buffer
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
    assert env.observation_space["observation"].shape == (10,)
    obs, info = env.reset(options={"handoff": 0, "offset": [0.015, -0.01]})
    assert info["distance_mm"] == pytest.approx(np.hypot(15, 10), abs=3.0)
    assert list(env.active_mask) == [True, False, False, False]  # only at_pose(cube,src) is active
    offset = (obs["achieved_goal"] - obs["desired_goal"])[:2] * GOAL_SCALE
    np.testing.assert_allclose(offset, [0.015, -0.01], atol=2e-3)
    assert obs["observation"][TIME_LEFT] == 1.0  # the share of the step budget left
    obs, *_ = env.step(np.zeros(4, dtype=np.float32))
    assert obs["observation"][TIME_LEFT] == pytest.approx(1.0 - 1.0 / pushcube.residual.episode_steps)


def test_relabelled_rewards_are_eq4_with_the_relabelled_pose(pushcube, setup):
    world, handoffs, target = setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    env.reset(options={"handoff": 0, "offset": [0.02, 0.0]})
    rng = np.random.default_rng(0)
    rewards, infos, achieved, desired = [], [], [], []
    for _ in range(8):
        obs, reward, _, _, info = env.step(rng.uniform(-0.3, 0.3, 4).astype(np.float32))
        rewards.append(reward)
        infos.append(info)
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
    # the real goal gives back the rewards the env paid, and the stored infos stay as they were (HER reads them uncopied)
    stored = [{k: np.array(v, copy=True) for k, v in i.items()} for i in infos]
    np.testing.assert_allclose(env.compute_reward(np.array(achieved), np.array(desired), infos), rewards, atol=1e-5)
    env.compute_reward(np.array(achieved), np.zeros_like(np.array(desired)), infos)
    for before, after in zip(stored, infos, strict=True):
        assert all(np.array_equal(before[k], after[k]) for k in before)
    # relabel with a goal at the object's final place: at_pose(cube, goal) holds there now
    at_pose = pushcube.predicates["at_pose"]
    tau, last, goal = at_pose.params["tau"], dict(infos[-1]), np.array(achieved[-1:])
    fences = rewards[-1] - np.tanh((tau - last["distance_mm"] / 1000) / 0.02)  # the real goal's at_pose was active
    # ... and did not at the start (2 cm away): active, it pays sigma tanh((tau - 0) / c) on top of the fences
    last["start"] = goal[0] * GOAL_SCALE + np.array([0.02, 0.0, 0.0])
    assert env.compute_reward(goal, goal, [last])[0] == pytest.approx(np.tanh(tau / 0.02) + fences, abs=0.02)
    # ... and held at the start too: a fence, which pays nothing while it holds
    last["start"] = goal[0] * GOAL_SCALE
    assert env.compute_reward(goal, goal, [last])[0] == pytest.approx(fences, abs=0.02)


def test_sac_is_deterministic_for_a_seed(pushcube, setup):
    import torch
    from stable_baselines3 import SAC

    _, handoffs, target = setup
    torch.set_num_threads(1)
    actions = []
    for _ in range(2):
        # a World of its own, as each `invman train` has: a second training in the scene the first one
        # used gave other actions (measured; snapshot restores do not undo all the simulator's history)
        world = World(pushcube)
        env = ResidualEnv(pushcube, world, handoffs, target)
        model = SAC(
            "MultiInputPolicy", env, seed=3, learning_starts=100, batch_size=64, device="cpu", **replay_buffer(4)
        )
        model.learn(250)
        obs, _ = env.reset(options={"handoff": 1, "offset": [0.01, 0.01]})
        actions.append(model.predict(obs, deterministic=True)[0])
        world.close()
    np.testing.assert_allclose(actions[0], actions[1], atol=1e-6)


def test_run_with_a_policy_and_a_mismatched_policy(pushcube, setup, tmp_path, capsys):
    import json

    import gymnasium as gym
    from stable_baselines3 import SAC

    from invman.cli import main

    world, handoffs, target = setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    model = SAC("MultiInputPolicy", env, seed=0, learning_starts=10, device="cpu", **replay_buffer(4))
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
    assert "expects observations (3,)" in capsys.readouterr().err


def test_scripted_demonstrations_restore_fill_the_buffer_and_are_cloned(pushcube, setup, tmp_path):
    from invman.residual.demo_sac import DemoSAC
    from invman.residual.demos import seed_replay_buffer

    world, handoffs, target = setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    model = DemoSAC("MultiInputPolicy", env, seed=0, device="cpu", bc_weight=1.0, bc_filter=False, **replay_buffer(4))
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


def test_the_shipped_policy_fits_the_env(pushcube, setup):
    from invman.config import DOMAINS_DIR
    from invman.evaluation.methods import load_policy

    world, handoffs, target = setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    model = load_policy(DOMAINS_DIR / "pushcube" / "policy.zip", env)  # raises if it was made for another env
    obs, _ = env.reset(options={"handoff": 0, "offset": [0.01, 0.0]})
    assert env.action_space.contains(model.predict(obs, deterministic=True)[0])


def test_training_with_dagger_checkpoints_and_resumes(pushcube, tmp_path):
    """A tiny real training: demonstrations, cloning, DAgger labels, a checkpoint, then --resume."""
    import dataclasses

    from invman.residual.train import train

    assert pushcube.residual is not None
    small = dataclasses.replace(
        pushcube.residual,
        handoff_pool=2,
        demo_episodes=2,
        demo_pretrain_steps=20,
        eval_episodes=1,
        eval_every=100,
        checkpoint_every=100,
    )
    config = dataclasses.replace(pushcube, residual=small)
    out = tmp_path / "run"
    first = train(config, 250, 0, out, progress=False)
    demo_steps = 2 * small.episode_steps
    assert first["steps"] == 250 and first["demos"]["steps"] == demo_steps
    with np.load(out / "checkpoint" / "demos.npz") as data:
        # the demonstrations, then one demonstrator label per state the learner visited
        assert len(data["actions"]) == demo_steps + (250 - demo_steps)
        assert set(data) == {"actions", "obs_observation", "obs_achieved_goal", "obs_desired_goal"}
    again = train(config, 350, 0, out, progress=False, resume=True)
    assert again["steps"] == 350
    with np.load(out / "checkpoint" / "demos.npz") as data:
        assert len(data["actions"]) == 350  # the resumed run kept the pairs and went on labelling
    assert [c["steps"] for c in json.loads((out / "curve.json").read_text())] == [100, 200, 250, 300, 350]
