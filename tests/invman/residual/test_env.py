"""The residual env on the real simulator: SB3's env checker, snapshot resets, relabelled rewards."""

from __future__ import annotations

import numpy as np
import pytest

from invman.residual.env import ResidualEnv
from invman.residual.observation import ObservationLayout, observation_space_for

pytestmark = pytest.mark.sim
GOAL_SCALE, TIME_LEFT = ObservationLayout.GOAL_SCALE, ObservationLayout.time_left_at(1)


def test_check_env_and_fast_snapshot_reset(pushcube, handoff_setup):
    from stable_baselines3.common.env_checker import check_env

    world, handoffs, target = handoff_setup
    env = ResidualEnv(pushcube, world, handoffs, target)
    check_env(env, skip_render_check=True)
    assert env.observation_space["observation"].shape == (10,)
    assert env.observation_space == observation_space_for(pushcube, target)  # known without a simulator
    obs, info = env.reset(options={"handoff": 0, "offset": [0.015, -0.01]})
    assert info["distance_mm"] == pytest.approx(np.hypot(15, 10), abs=3.0)
    assert list(env.active_mask) == [True, False, False, False]  # only at_pose(cube,src) is active
    offset = (obs["achieved_goal"] - obs["desired_goal"])[:2] * GOAL_SCALE
    np.testing.assert_allclose(offset, [0.015, -0.01], atol=2e-3)
    assert obs["observation"][TIME_LEFT] == 1.0  # the share of the step budget left
    obs, *_ = env.step(np.zeros(4, dtype=np.float32))
    assert obs["observation"][TIME_LEFT] == pytest.approx(1.0 - 1.0 / pushcube.residual.episode_steps)


def test_relabelled_rewards_are_eq4_with_the_relabelled_pose(pushcube, handoff_setup):
    world, handoffs, target = handoff_setup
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


def test_a_snapshot_that_waives_a_literal_leaves_it_out_of_success_fences_and_reward(pushcube, handoff_setup):
    from dataclasses import replace

    from invman.symbolic.structs import Literal

    world, handoffs, target = handoff_setup
    waived = "not at_pose(cube,goal)"
    env = ResidualEnv(pushcube, world, [replace(handoffs[0], waived=(Literal.parse(waived),))], target)
    _, info = env.reset(options={"handoff": 0, "offset": [0.0, 0.0]})
    index = env.literal_names.index(waived)
    assert not info["counted"][index] and info["counted"].sum() == len(env.literal_names) - 1
    assert not env.active_mask[index] and [str(lit) for lit in env.episode_target().waived] == [waived]
    # the episode now fails that literal (its margin made positive in the stored info): nothing changes
    broken = dict(info, margins=np.where(np.arange(len(info["margins"])) == index, 0.05, info["margins"]))
    kept = env.compute_reward(np.zeros(3), np.zeros(3), dict(info))
    assert env.compute_reward(np.zeros(3), np.zeros(3), broken) == pytest.approx(kept)
    plain = ResidualEnv(pushcube, world, handoffs[:1], target)
    _, plain_info = plain.reset(options={"handoff": 0, "offset": [0.0, 0.0]})
    assert plain_info["counted"].all()
    assert plain.compute_reward(np.zeros(3), np.zeros(3), dict(plain_info, margins=broken["margins"])) < kept - 0.5


def test_a_symmetric_fence_is_paid_once(stackpyramid_env):
    """StackPyramid's I(o) lists not next_to(cubeA,cubeB) and not next_to(cubeB,cubeA), one fact: cubeA
    pushed against cubeB costs that fence's term once, and counts as one violated fence."""
    env = stackpyramid_env
    obs, info = env.reset(options={"handoff": 0, "offset": [0.0, 0.0, 0.0, 0.0]})
    first, second = (env.literal_names.index(n) for n in ("not next_to(cubeA,cubeB)", "not next_to(cubeB,cubeA)"))
    assert info["counted"][first] and not info["counted"][second]
    assert info["literals_hold"][first] and not env.active_mask[first], "the handoff keeps the two apart: a fence"
    touching = info["margins"].copy()
    touching[[first, second]] = 0.01  # next_to holds by 1 cm: the fence misses by as much
    kept = env.compute_reward(obs["achieved_goal"], obs["desired_goal"], dict(info))
    broken = env.compute_reward(obs["achieved_goal"], obs["desired_goal"], dict(info, margins=touching))
    scale = env.config.predicates["next_to"].scale
    assert broken == pytest.approx(kept + np.tanh(-0.01 / scale), abs=1e-5)
    status = env._info(touching, env._arrays())
    assert status["fence_violations"] == info["fence_violations"] + 1 and not status["success"]
