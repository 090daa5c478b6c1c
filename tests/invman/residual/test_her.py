"""The uncopied HER buffer samples exactly what SB3's copying one samples, and leaves the stored infos intact."""

import copy

import gymnasium as gym
import numpy as np

from invman.residual.her import StoredInfoHerReplayBuffer


class ReachGoal(gym.Env):
    """A point that moves by its action toward a goal; the reward reads a margin kept in the info."""

    def __init__(self) -> None:
        box = gym.spaces.Box(-10.0, 10.0, shape=(2,), dtype=np.float32)
        self.observation_space = gym.spaces.Dict({"observation": box, "achieved_goal": box, "desired_goal": box})
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self.position = np.zeros(2, dtype=np.float32)
        self.steps = 0

    def _obs(self) -> dict:
        return {
            "observation": self.position.copy(),
            "achieved_goal": self.position.copy(),
            "desired_goal": np.ones(2, np.float32),
        }

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.position, self.steps = np.zeros(2, dtype=np.float32), 0
        return self._obs(), {"offset": np.array([0.5])}

    def step(self, action):
        self.position = self.position + np.asarray(action, dtype=np.float32)
        self.steps += 1
        obs = self._obs()
        info = {"offset": np.array([0.1 * self.steps])}
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)[0])
        return obs, reward, False, self.steps >= 5, info

    def compute_reward(self, achieved, desired, info):
        infos = [info] if isinstance(info, dict) else list(info)
        offset = np.array([i["offset"][0] for i in infos])
        return -np.linalg.norm(np.atleast_2d(achieved) - np.atleast_2d(desired), axis=-1) + offset


def test_relabelled_samples_match_sb3_and_keep_the_stored_infos():
    from stable_baselines3 import HerReplayBuffer
    from stable_baselines3.common.vec_env import DummyVecEnv

    env = DummyVecEnv([ReachGoal])
    kwargs = {"n_sampled_goal": 4, "goal_selection_strategy": "future", "copy_info_dict": True}
    ours = StoredInfoHerReplayBuffer(200, env.observation_space, env.action_space, env=env, **kwargs)
    obs = env.reset()
    rng = np.random.default_rng(0)
    for _ in range(40):
        action = rng.uniform(-1, 1, (1, 2)).astype(np.float32)
        next_obs, reward, done, infos = env.step(action)
        ours.add(obs, next_obs, action, reward, done, infos)
        obs = next_obs
    theirs = HerReplayBuffer(200, env.observation_space, env.action_space, env=env, **kwargs)
    theirs.__dict__.update(copy.deepcopy({k: v for k, v in ours.__dict__.items() if k != "env"}))
    stored = copy.deepcopy(list(ours.infos[:40, 0]))
    np.random.seed(3)
    a = ours.sample(64)
    np.random.seed(3)
    b = theirs.sample(64)
    assert np.allclose(a.rewards.numpy(), b.rewards.numpy())
    assert len(np.unique(a.rewards.numpy())) > 5  # relabelled rewards read each transition's own info
    for key in a.observations:
        assert np.array_equal(a.observations[key].numpy(), b.observations[key].numpy())
    assert [i["offset"].tolist() for i in ours.infos[:40, 0]] == [i["offset"].tolist() for i in stored]
