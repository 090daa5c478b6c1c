"""The learner: SAC's critic on the derived reward, an actor that clones the teacher and follows the critic.

``pretrain`` clones the teacher's episodes (``teacher.py``) into the actor before any RL.
``add_demonstrations`` grows the cloning set while training: the states the learner visits, labelled
by the teacher (DAgger, Ross et al. 2011), so the cloning term covers the states the learner's own
mistakes lead to, not only the teacher's.

Each gradient step trains SAC's critic (soft Q of the derived reward, HER-relabelled, the entropy
coefficient held) and then the actor on one loss: the cloning term plus ``q_weight`` x (-Q of the
policy's mean action) divided by the batch's mean |Q| (TD3+BC, Fujimoto & Gu 2021), so the reward
steers the policy at a share that does not depend on the reward's scale. With ``q_weight`` 0 the
actor only clones. There is no second actor step (SAC's own, with an Adam of its own): two Adams
stepping one actor each take steps of the learning rate's size whatever their losses' weights, and
SAC's step beside the cloning one undoes the clone (results/NOTES.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3 import SAC

# Cloning weighs each action dimension's error by ((1 + f) / (|a_demo| + f))^2: the teacher's last
# millimetres are small actions (0.03-0.1), and a plain squared error lets the clone answer them with 0
# and stall short of the goal, still holding the object
ACTION_FLOOR = 0.1
PRETRAIN_STD = 0.1  # the cloned policy's spread before the squashing: about SAC's target entropy (-dim A)


def _grown(array: np.ndarray, size: int) -> np.ndarray:
    """``array`` copied into the front of a zero array of ``size`` rows."""
    grown = np.zeros((size, *array.shape[1:]), dtype=array.dtype)
    grown[: len(array)] = array
    return grown


class DemoSAC(SAC):
    """SAC's critic plus an actor trained on ``bc_weight`` x cloning + ``q_weight`` x the normalised -Q."""

    def __init__(self, *args: Any, bc_weight: float = 1.0, q_weight: float = 0.0, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.bc_weight = bc_weight
        self.q_weight = q_weight
        self.clone_optimizer: Any = None  # the actor's one Adam (SAC's own actor optimizer is never stepped)
        self.demo_observations: dict[str, np.ndarray] = {}
        self.demo_actions = np.zeros((0, 4), dtype=np.float32)
        self._demo_count = 0  # rows of demo_actions in use; the rest is room to grow

    def _excluded_save_params(self) -> list[str]:
        # the demonstrations live in the run folder, not in every policy file
        return [*super()._excluded_save_params(), "demo_observations", "demo_actions", "_demo_count", "clone_optimizer"]

    def set_demonstrations(self, observations: dict[str, np.ndarray], actions: np.ndarray) -> None:
        """The (observation, action) pairs to clone; observations keyed like the env's dict space."""
        self.demo_observations = {k: np.asarray(v, dtype=np.float32) for k, v in observations.items()}
        self.demo_actions = np.asarray(actions, dtype=np.float32)
        self._demo_count = len(self.demo_actions)

    def add_demonstrations(self, observations: dict[str, np.ndarray], actions: np.ndarray) -> None:
        """Append labelled pairs (DAgger: the learner's own states with the demonstrator's actions)."""
        actions = np.asarray(actions, dtype=np.float32).reshape(-1, self.demo_actions.shape[1])
        count, extra = self._demo_count, len(actions)
        if count + extra > len(self.demo_actions):  # grow by doubling: one copy per doubling, not per step
            size = max(2 * len(self.demo_actions), count + extra, 1024)
            self.demo_actions = _grown(self.demo_actions, size)
            self.demo_observations = {k: _grown(v, size) for k, v in self.demo_observations.items()}
        self.demo_actions[count : count + extra] = actions
        for key, value in observations.items():
            self.demo_observations[key][count : count + extra] = value
        self._demo_count = count + extra

    def demonstrations(self) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """The pairs cloned so far (a view, without the spare room)."""
        count = self._demo_count
        return {k: v[:count] for k, v in self.demo_observations.items()}, self.demo_actions[:count]

    def pretrain(self, steps: int, learning_rate: float | None = None, batch_size: int = 256) -> float:
        """Clone the demonstrations into the actor before any RL (unfiltered); returns the last loss.

        ``learning_rate`` (default: SAC's) holds only for these steps; cloning beside RL uses SAC's.
        """
        optimizer = self._clone_optimizer()
        for group in optimizer.param_groups:
            group["lr"] = self.lr_schedule(1.0) if learning_rate is None else learning_rate
        loss = float("nan")
        try:
            for _ in range(steps):
                loss = self._clone(batch_size, weight=1.0, fit_spread=True)
        finally:
            for group in optimizer.param_groups:
                group["lr"] = self.lr_schedule(1.0)
        return loss

    def _clone_optimizer(self) -> Any:
        import torch as th

        if self.clone_optimizer is None:
            self.clone_optimizer = th.optim.Adam(self.actor.parameters(), lr=self.lr_schedule(1.0))
        return self.clone_optimizer

    def _clone(self, batch_size: int, weight: float, fit_spread: bool = False) -> float:
        """One cloning step; returns its loss."""
        loss = self._clone_loss(batch_size, weight, fit_spread)
        optimizer = self._clone_optimizer()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        return float(loss.detach())

    def _clone_loss(self, batch_size: int, weight: float, fit_spread: bool = False) -> Any:
        """The cloning loss on a batch of demonstration pairs.

        ``fit_spread`` also pulls the policy's log standard deviation to log(PRETRAIN_STD): cloning
        only the mean would leave the untrained spread (std ~1 before the squashing, nearly uniform
        actions), and SAC's first episodes would explore with a policy that no longer resembles the
        demonstrations.
        """
        import torch as th

        count = self._demo_count
        index = np.random.randint(0, count, size=min(batch_size, count))
        obs = {k: th.as_tensor(v[index], device=self.device) for k, v in self.demo_observations.items()}
        demo = th.as_tensor(self.demo_actions[index], device=self.device)
        pre_tanh, log_std, _ = self.actor.get_action_dist_params(obs)
        mean = th.tanh(pre_tanh)
        # relative error: a 0.02 miss on a 0.08 fine-positioning action matters as much as 0.25 on a full one
        scale = ((1.0 + ACTION_FLOOR) / (demo.abs() + ACTION_FLOOR)) ** 2
        loss = weight * (scale * (mean - demo) ** 2).sum(dim=1).mean()
        if fit_spread:
            loss = loss + ((log_std - np.log(PRETRAIN_STD)) ** 2).sum(dim=1).mean()
        return loss

    def _actor_step(self, observations: Any, batch_size: int) -> tuple[float, float]:
        """Cloning plus ``q_weight`` x (-Q of the mean action) over mean |Q|, one step; both losses' values.

        The mean action, as TD3+BC's deterministic actor: SAC's sampled objective also trains the spread,
        and its entropy term widens it until the training episodes knock the object away. The spread
        stays where the cloning set it.
        """
        import torch as th

        clone = self._clone_loss(batch_size, self.bc_weight)
        pre_tanh, _, _ = self.actor.get_action_dist_params(observations)
        q = self.min_q(observations, th.tanh(pre_tanh))
        objective = -q.mean() / q.abs().mean().detach().clamp(min=1e-6)
        loss = clone + self.q_weight * objective
        optimizer = self._clone_optimizer()
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        return float(clone.detach()), float(objective.detach())

    def min_q(self, observations: Any, actions: Any) -> Any:
        """The smaller of the twin critics' Q values per row: SAC's pessimistic estimate."""
        import torch as th

        return th.min(th.cat(self.critic(observations, actions), dim=1), dim=1).values

    def held_ent_coef(self) -> Any:
        """The entropy coefficient of the critic-only path: its start value, never tuned there."""
        import torch as th

        return th.exp(self.log_ent_coef.detach()) if self.log_ent_coef is not None else self.ent_coef_tensor

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """SAC's critic step without SAC's actor step or entropy tuning, then the actor's step.

        The critic learns the soft Q of the derived reward for the current policy, as in ``SAC.train``
        with the entropy coefficient held at its start. With ``q_weight`` > 0 the actor's combined step
        (``_actor_step``) follows each critic step; with 0 the actor clones (``_clone``).
        """
        import torch as th
        import torch.nn.functional as F
        from stable_baselines3.common.utils import polyak_update

        self.policy.set_training_mode(True)
        self._update_learning_rate([self.critic.optimizer])
        critic_losses, clone_losses, objectives = [], [], []
        # no entropy tuning: no step on this path trains the spread, so it stays below SAC's target
        # entropy and the tuning would raise log(alpha) by about the learning rate every step until the
        # soft Q is the entropy bonus's; alpha is held at its start instead
        ent_coef = self.held_ent_coef()
        for gradient_step in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            with th.no_grad():
                next_actions, next_log_prob = self.actor.action_log_prob(data.next_observations)
                next_q = th.min(
                    th.cat(self.critic_target(data.next_observations, next_actions), dim=1), dim=1, keepdim=True
                )[0]
                next_q = next_q - ent_coef * next_log_prob.reshape(-1, 1)
                target_q = data.rewards + (1 - data.dones) * self.gamma * next_q
            critic_loss = 0.5 * sum(F.mse_loss(q, target_q) for q in self.critic(data.observations, data.actions))
            assert isinstance(critic_loss, th.Tensor)
            critic_losses.append(critic_loss.item())
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()
            if self.q_weight > 0 and self._demo_count:
                clone_loss, objective = self._actor_step(data.observations, batch_size // 2)
                clone_losses.append(clone_loss)
                objectives.append(objective)
            if gradient_step % self.target_update_interval == 0:
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", float(ent_coef))
        self.logger.record("train/critic_loss", float(np.mean(critic_losses)))
        if objectives:
            self.logger.record("train/bc_loss", float(np.mean(clone_losses)))
            self.logger.record("train/actor_objective", float(np.mean(objectives)))
        if self.q_weight > 0 or self.bc_weight <= 0 or self._demo_count == 0:
            return
        losses = [self._clone(batch_size // 2, self.bc_weight) for _ in range(gradient_steps)]
        self.logger.record("train/bc_loss", float(np.mean(losses)))
