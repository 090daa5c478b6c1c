"""The learner's replay buffers: each keeps its last sample (the batch of the gradient step under
way, for the actor's penalty: ``learner.py``), and hindsight relabelling reads the stored step infos
instead of deep-copying them.

SB3's ``HerReplayBuffer`` with ``copy_info_dict`` deep-copies every sampled transition's info dict
before recomputing its reward, a large share of a training step. The residual
env's ``compute_reward`` reads the stored margins without modifying them (it stacks copies), so the
infos are passed as stored. Everything else is SB3's ``_get_virtual_samples`` (stable-baselines3 2.x).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3 import HerReplayBuffer
from stable_baselines3.common.buffers import DictReplayBuffer, ReplayBuffer
from stable_baselines3.common.type_aliases import DictReplayBufferSamples


class LastSample:
    """A replay buffer that keeps what its last ``sample`` returned."""

    last_sample: DictReplayBufferSamples | None = None

    def sample(self, batch_size: int, env: Any = None) -> DictReplayBufferSamples:
        self.last_sample = super().sample(batch_size, env)  # type: ignore[misc]
        return self.last_sample


class LastSampleDictReplayBuffer(LastSample, DictReplayBuffer):  # type: ignore[misc]
    """SB3's buffer for dict observations, without hindsight relabelling (``relabel_goals = 0``)."""


class LastSampleReplayBuffer(LastSample, ReplayBuffer):  # type: ignore[misc]
    """SB3's buffer for array observations."""


class StoredInfoHerReplayBuffer(LastSample, HerReplayBuffer):  # type: ignore[misc]
    """HER ("future" goals) whose relabelled rewards see the stored infos, uncopied: compute_reward must not write to them."""

    def _get_virtual_samples(
        self, batch_indices: np.ndarray, env_indices: np.ndarray, env: Any = None
    ) -> DictReplayBufferSamples:
        obs = {key: obs[batch_indices, env_indices, :] for key, obs in self.observations.items()}
        next_obs = {key: obs[batch_indices, env_indices, :] for key, obs in self.next_observations.items()}
        infos = self.infos[batch_indices, env_indices] if self.copy_info_dict else [{} for _ in batch_indices]
        new_goals = self._sample_goals(batch_indices, env_indices)
        obs["desired_goal"] = new_goals
        next_obs["desired_goal"] = new_goals  # the next observation keeps the same (new) goal
        assert self.env is not None, "HER needs the VecEnv to compute the rewards of relabelled goals"
        # r_t = reward(s_{t+1}'s achieved goal, the new goal), as in SB3
        rewards = self.env.env_method("compute_reward", next_obs["achieved_goal"], new_goals, infos, indices=[0])
        rewards = rewards[0].astype(np.float32)
        obs = self._normalize_obs(obs, env)  # type: ignore[assignment]
        next_obs = self._normalize_obs(next_obs, env)  # type: ignore[assignment]
        return DictReplayBufferSamples(
            observations={key: self.to_torch(o) for key, o in obs.items()},
            actions=self.to_torch(self.actions[batch_indices, env_indices]),
            next_observations={key: self.to_torch(o) for key, o in next_obs.items()},
            dones=self.to_torch(
                self.dones[batch_indices, env_indices] * (1 - self.timeouts[batch_indices, env_indices])
            ).reshape(-1, 1),
            rewards=self.to_torch(self._normalize_reward(rewards.reshape(-1, 1), env)),
        )
