"""The residual env through gymnasium: registered ids, gymnasium's and SB3's env checkers, HER, errors."""

from __future__ import annotations

import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


def _readme_example(heading: str) -> str:
    text = README.read_text()
    section = text.split(heading, 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)  # type: ignore[union-attr]


def test_every_task_has_an_id():
    import invman.envs  # noqa: F401  (registers the ids)

    ids = {name for name in gym.registry if name.startswith("invman/")}
    assert {
        "invman/Residual-v0",
        "invman/PushCube-Residual-v0",
        "invman/StackPyramid-Residual-v0",
        "invman/TurnCube-Residual-v0",
    } <= ids


def test_a_bad_task_or_override_is_gymnasiums_error_with_invmans_message():
    with pytest.raises(gym.error.Error, match="invman: unknown task 'nosuch'.*found tasks"):
        gym.make("invman.envs:invman/Residual-v0", task="nosuch")
    with pytest.raises(gym.error.Error, match=r"invman: .*residual_scale must lie in"):
        gym.make("invman.envs:invman/PushCube-Residual-v0", overrides=["residual_scale=5"])
    with pytest.raises(gym.error.Error, match="takes task, reward, overrides"):
        gym.make("invman.envs:invman/PushCube-Residual-v0", colour="red")


@pytest.mark.sim
def test_it_passes_gymnasiums_and_sb3s_checks_and_takes_overrides():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    from invman.residual.base_controller import ResidualActions

    env = gym.make("invman.envs:invman/PushCube-Residual-v0", overrides=["base=none", "residual_scale=0.25"])
    try:
        check_env(env.unwrapped, skip_render_check=True)
        acting = env
        while not isinstance(acting, ResidualActions):  # gymnasium's wrappers do not pass compute_reward on
            acting = acting.env
        sb3_check_env(acting, warn=True)
        assert env.unwrapped.config.residual.base == "none"
        obs, info = env.reset(seed=3)
        again, _ = env.reset(seed=3)
        np.testing.assert_array_equal(obs["observation"], again["observation"])
        reward = env.get_wrapper_attr("compute_reward")(obs["achieved_goal"], obs["desired_goal"], info)
        assert np.isfinite(reward)
    finally:
        env.close()


@pytest.mark.sim
def test_the_turning_env_passes_the_checks_with_a_five_entry_action(tmp_path, monkeypatch):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    from invman.residual.base_controller import ResidualActions

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # a small pool of its own
    env = gym.make("invman.envs:invman/TurnCube-Residual-v0", overrides=["handoff_pool=2"])
    try:
        check_env(env.unwrapped, skip_render_check=True)
        acting = env
        while not isinstance(acting, ResidualActions):
            acting = acting.env
        sb3_check_env(acting, warn=True)
        assert env.action_space.shape == (5,)
        obs, info = env.reset(seed=1)
        turn = env.unwrapped.turn[0]
        assert 0 < abs(turn) <= np.radians(10) and info["yaw_error_deg"] > 5
        # the observation's last two numbers: sin and cos of the signed turn left, as a share of a quarter turn
        sin, cos = obs["observation"][-2:]
        assert sin**2 + cos**2 == pytest.approx(1.0, abs=1e-5)
        start = info["yaw_error_deg"]
        sign = -1.0 if sin > 0 else 1.0
        for _ in range(12):  # close on the cube, then turn the wrist the way the observation says
            obs, _, _, _, info = env.step(np.array([0.0, 0.0, -0.5, -1.0, 0.0], dtype=np.float32))
        closed_error = info["yaw_error_deg"]
        for _ in range(3):
            obs, _, _, _, info = env.step(np.array([0.0, 0.0, 0.0, -1.0, sign], dtype=np.float32))
        assert start > 5 and info["yaw_error_deg"] != pytest.approx(closed_error, abs=0.5)
    finally:
        env.close()


@pytest.mark.sim
def test_the_readmes_sb3_example_trains(monkeypatch):
    """The README's example, run as written with its step count cut to a few hundred."""
    code = _readme_example("## The residual env in gymnasium").replace("learn(5_000)", "learn(300)")
    assert "make_learner" in code and len(code.strip().splitlines()) <= 15
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    model = namespace["model"]
    assert model.num_timesteps == 300 and model.replay_buffer.size() > 0


def test_the_ids_are_declared_as_a_gymnasium_plugin():
    """gymnasium < 1.0 calls the ``gymnasium.envs`` entry points on import; the one declared registers."""
    from importlib.metadata import entry_points

    (plugin,) = [e for e in entry_points(group="gymnasium.envs") if e.name == "invman"]
    plugin.load()()
    import gymnasium as gym

    assert "invman/PushCube-Residual-v0" in gym.registry
