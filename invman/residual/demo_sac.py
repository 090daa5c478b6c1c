"""SAC with a behaviour-cloning term on demonstrations, for the scripted restorations of ``demos.py``.

``pretrain`` clones the demonstrations into the actor before any RL. After each SAC gradient step the
actor takes one more step on a batch of demonstration pairs, pulling its mean action toward the
demonstrated one, optionally only where the critic rates the demonstrated action higher than the
actor's own (the Q filter of Nair et al. 2018, "Overcoming exploration in RL with demonstrations";
measured worse here, so task.toml turns it off).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3 import SAC


class DemoSAC(SAC):
    """SAC plus ``bc_weight`` x (optionally Q-filtered) behaviour cloning on (observation, action) pairs."""

    def __init__(self, *args: Any, bc_weight: float = 1.0, bc_filter: bool = True, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.bc_weight = bc_weight
        self.bc_filter = bc_filter
        self.demo_observations: dict[str, np.ndarray] = {}
        self.demo_actions = np.zeros((0, 4), dtype=np.float32)

    def _excluded_save_params(self) -> list[str]:
        # the demonstrations live in the run folder, not in every policy file
        return [*super()._excluded_save_params(), "demo_observations", "demo_actions"]

    def set_demonstrations(self, observations: dict[str, np.ndarray], actions: np.ndarray) -> None:
        """The (observation, action) pairs to clone; observations keyed like the env's dict space."""
        self.demo_observations = {k: np.asarray(v, dtype=np.float32) for k, v in observations.items()}
        self.demo_actions = np.asarray(actions, dtype=np.float32)

    def pretrain(self, steps: int, batch_size: int = 256) -> float:
        """Clone the demonstrations into the actor before any RL (unfiltered); returns the last loss."""
        loss = float("nan")
        for _ in range(steps):
            loss, _ = self._clone(batch_size, weight=1.0, use_filter=False)
        return loss

    def _clone(self, batch_size: int, weight: float, use_filter: bool) -> tuple[float, float]:
        """One cloning step; returns its loss and the share of the batch the Q filter kept."""
        import torch as th

        index = np.random.randint(0, len(self.demo_actions), size=min(batch_size, len(self.demo_actions)))
        obs = {k: th.as_tensor(v[index], device=self.device) for k, v in self.demo_observations.items()}
        demo = th.as_tensor(self.demo_actions[index], device=self.device)
        mean = self.actor(obs, deterministic=True)
        keep = th.ones(len(index), device=self.device)
        if use_filter:
            with th.no_grad():
                q_demo = th.min(th.cat(self.critic(obs, demo), dim=1), dim=1).values
                q_actor = th.min(th.cat(self.critic(obs, mean.detach()), dim=1), dim=1).values
                keep = (q_demo > q_actor).float()
        loss = weight * (keep * ((mean - demo) ** 2).sum(dim=1)).mean()
        self.actor.optimizer.zero_grad()
        loss.backward()
        self.actor.optimizer.step()
        return float(loss.detach()), float(keep.mean())

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        super().train(gradient_steps, batch_size)
        if self.bc_weight <= 0 or len(self.demo_actions) == 0:
            return
        kept = [self._clone(batch_size // 2, self.bc_weight, self.bc_filter)[1] for _ in range(gradient_steps)]
        self.logger.record("train/bc_kept", float(np.mean(kept)))
