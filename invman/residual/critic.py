"""The learner's policy: SB3's SAC policy for dict observations, whose critic may be a sum over the
restored objects (``critic = "per_object"`` in ``[residual.sac]``).

Eq. 4 is a sum over the literals of I(o), and each at_pose term reads one restored object. SB3's
critic reads every object's numbers in one network, so what one object's numbers say (where the hand
is relative to a second cube, where that cube lies) can stand in for what the first one's say: on
StackPyramid a second cube's numbers kept the learner from moving the first (results/NOTES.md). The
per-object critic is Q(s, a) = sum_i q(s_i, s_shared, a, i): one network over each object's own
numbers (its position relative to the hand, its velocity, its achieved and desired goal), the numbers
no object owns (the gripper, the time left, the other literals' terms, the turns), the action and the
object's index; so one object's numbers can change only its own term. With one object it is SB3's
critic over the same numbers in another order (and a constant index). The actor is SB3's, over
everything: it has one action to choose for all the objects. A joint critic's file is SB3's as before.
"""

from __future__ import annotations

from typing import Any

import torch as th
from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.torch_layers import create_mlp
from stable_baselines3.sac.policies import MultiInputPolicy

from invman.errors import ConfigError
from invman.residual.observation import ObservationLayout
from invman.tasks.settings import CRITICS


class PerObjectCritic(ContinuousCritic):
    """SAC's twin critics, each a sum over the restored objects of one network's value."""

    # each object's own numbers: hand relative to it (3), its xy velocity (2), achieved and desired goal (3 + 3)
    OWN = 11

    def __init__(
        self, observation_space: Any, action_space: Any, net_arch: list[int], *args: Any, **kwargs: Any
    ) -> None:
        super().__init__(observation_space, action_space, net_arch, *args, **kwargs)
        k = int(observation_space["achieved_goal"].shape[0]) // 3
        size = int(observation_space["observation"].shape[0])
        self.objects = k
        shared = 1 + size - ObservationLayout.time_left_at(k)  # the width, and the time left onward
        inputs = self.OWN + shared + int(action_space.shape[0]) + k
        activation = kwargs.get("activation_fn", th.nn.ReLU)
        for index in range(self.n_critics):  # SB3's networks replaced, under the names its state dict uses
            network = th.nn.Sequential(*create_mlp(inputs, 1, net_arch, activation))
            self.add_module(f"qf{index}", network)
            self.q_networks[index] = network

    def per_object_inputs(self, obs: dict[str, th.Tensor], actions: th.Tensor) -> th.Tensor:
        """Each object's row (batch, k, inputs): its own numbers, the shared ones, the action, its index."""
        k = self.objects
        observation = obs["observation"].float()
        batch = observation.shape[0]
        width, time_left = ObservationLayout.width_at(k), ObservationLayout.time_left_at(k)
        own = th.cat(
            [
                observation[:, : 3 * k].reshape(batch, k, 3),
                observation[:, width + 1 : time_left].reshape(batch, k, 2),
                obs["achieved_goal"].float().reshape(batch, k, 3),
                obs["desired_goal"].float().reshape(batch, k, 3),
            ],
            dim=2,
        )
        shared = th.cat([observation[:, width : width + 1], observation[:, time_left:], actions], dim=1)
        index = th.eye(k, dtype=own.dtype).expand(batch, k, k)
        return th.cat([own, shared.unsqueeze(1).expand(batch, k, shared.shape[1]), index], dim=2)

    def _value(self, network: th.nn.Module, rows: th.Tensor) -> th.Tensor:
        return network(rows).sum(dim=1)  # (batch, k, 1) summed over the objects

    def forward(self, obs: Any, actions: th.Tensor) -> tuple[th.Tensor, ...]:
        rows = self.per_object_inputs(obs, actions)
        return tuple(self._value(network, rows) for network in self.q_networks)

    def q1_forward(self, obs: Any, actions: th.Tensor) -> th.Tensor:
        return self._value(self.q_networks[0], self.per_object_inputs(obs, actions))


class ResidualPolicy(MultiInputPolicy):
    """SB3's SAC policy for dict observations; ``critic="per_object"`` sums its critic over the objects."""

    def __init__(self, *args: Any, critic: str = "joint", **kwargs: Any) -> None:
        if critic not in CRITICS:
            raise ConfigError(f"[residual.sac] critic must be one of {list(CRITICS)}, got {critic!r}")
        self.critic_kind = critic  # read by make_critic, which SB3's __init__ calls
        super().__init__(*args, **kwargs)

    def make_critic(self, features_extractor: Any = None) -> ContinuousCritic:
        if self.critic_kind == "joint":
            return super().make_critic(features_extractor)
        kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        return PerObjectCritic(**kwargs).to(self.device)
