"""The learner: SAC on the residual, starting from the base controller alone (or, with no base, from
holding the handoff still with the fingers open).

Four changes to stable-baselines3's SAC, each because the residual starts from a base that already
restores the object and random residuals only undo that:
- the actor's mean starts at the hold-still action (its last layer zeroed; with no base the gripper's
  entry open, the handoff's gripper_open() fence) and its spread at ``initial_std``: the first policy
  is the base plus noise, not the base plus a random function;
- the policy acts from the first step (SAC's uniform warm-up actions are residuals of the full box);
- for the first ``critic_warmup`` gradient steps only the critic trains (the entropy coefficient
  held): an actor step on an untrained critic moves the residual away from 0, and the base with it
  (results/NOTES.md).
- after the warm-up every step is SAC's (twin soft Q of the derived reward, HER-relabelled; alpha tuned
toward SAC's target entropy) with one term added to the actor's loss: ``residual_penalty`` x the mean
squared residual of the policy's mean action. Near the goal the reward (Eq. 4) changes by ~0.04 per
step and millimetre, below the critic's noise: without the term the residual drifts there and the
policy ends farther from the goal than its base (results/NOTES.md); with it the residual moves only
where the critic's gain outweighs it. Nothing clones a script.
``base``, ``residual_scale``, ``task``, ``reward`` and the observation shapes are saved with the model,
so a policy file says how it acts and for what (``policy.RECORD``, ``policy.acting``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3 import SAC

from invman.tasks.settings import ResidualSettings

_SHIPPED = ResidualSettings()  # the defaults are the settings' own, written once (invman/tasks/settings.py)

# the no-base policy's first mean gripper action: nearly open (the squashing never reaches 1)
OPEN_FINGERS = 0.9


class ResidualSAC(SAC):
    """SAC whose actor starts at a zero residual and waits ``critic_warmup`` gradient steps for the critic."""

    def __init__(
        self,
        *args: Any,
        base: str = _SHIPPED.base,
        residual_scale: float = _SHIPPED.residual_scale,
        initial_std: float = _SHIPPED.initial_std,
        critic_warmup: int = _SHIPPED.critic_warmup,
        residual_penalty: float = _SHIPPED.residual_penalty,
        task: str | None = None,
        reward: str | None = None,
        settings_digest: str | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(*args, **kwargs)
        # the policy file's record of itself (``policy.RECORD``), saved as plain JSON in its data
        self.task = task
        self.reward = reward
        self.settings_digest = settings_digest
        # a model SB3 loads is made without an env (its spaces and this record come from the file after)
        space = getattr(self, "observation_space", None)
        spaces = getattr(space, "spaces", {"observation": space} if space is not None else {})
        self.observation_shapes = {key: list(box.shape) for key, box in spaces.items()}
        self.base = base
        self.residual_scale = residual_scale
        self.critic_warmup = critic_warmup
        self.residual_penalty = residual_penalty
        if kwargs.get("_init_setup_model", True):  # SB3's load builds the model later, then loads its weights
            # the gripper is the 4th entry of the pd_ee_delta_pos action
            self._start_at_hold(initial_std, open_fingers=base == "none" and self.action_space.shape == (4,))

    def _start_at_hold(self, std: float, open_fingers: bool) -> None:
        """Start the actor's mean at the action that holds the handoff: a zero residual over a base; with
        no base the arm still and the fingers open (the handoff's gripper_open fence), since the action
        0 would close them halfway."""
        import torch as th

        mu, log_std = self.actor.mu, self.actor.log_std
        assert isinstance(mu, th.nn.Linear) and isinstance(log_std, th.nn.Linear)  # without gSDE both are layers
        with th.no_grad():
            mu.weight.zero_()
            mu.bias.zero_()
            if open_fingers:
                mu.bias[3] = float(np.arctanh(OPEN_FINGERS))
            log_std.weight.zero_()
            log_std.bias.fill_(float(np.log(std)))

    def _sample_action(self, learning_starts: int, action_noise: Any = None, n_envs: int = 1) -> Any:
        # the policy acts from the first step: learning_starts only delays the first gradient step
        return super()._sample_action(0, action_noise, n_envs)

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """SAC's step (``SAC.train``'s order of draws and updates), the actor's loss plus
        ``residual_penalty`` x the mean squared residual of the policy's mean; during the warm-up the
        critic's part alone, the entropy coefficient held."""
        import torch as th
        import torch.nn.functional as F
        from stable_baselines3.common.utils import polyak_update

        self.policy.set_training_mode(True)
        warm_up = self._n_updates < self.critic_warmup
        optimizers = [self.critic.optimizer]
        if not warm_up:
            optimizers += [self.actor.optimizer, *([self.ent_coef_optimizer] if self.ent_coef_optimizer else [])]
        self._update_learning_rate(optimizers)
        critic_losses, actor_losses, penalties, ent_coefs = [], [], [], []
        for gradient_step in range(gradient_steps):
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            actions_pi, log_prob = self.actor.action_log_prob(data.observations)
            log_prob = log_prob.reshape(-1, 1)
            ent_coef = self.ent_coef_now()
            if not warm_up and self.ent_coef_optimizer is not None and self.log_ent_coef is not None:
                assert isinstance(self.target_entropy, float)
                ent_coef_loss = -(self.log_ent_coef * (log_prob + self.target_entropy).detach()).mean()
                self.ent_coef_optimizer.zero_grad()
                ent_coef_loss.backward()
                self.ent_coef_optimizer.step()
            ent_coefs.append(float(ent_coef))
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
            if not warm_up:
                # the actor's loss reaches the critic's own weights too; those gradients would be
                # discarded (the critic's next step zeroes them first), so they are not computed
                self._critic_gradients(False)
                q_pi = th.min(th.cat(self.critic(data.observations, actions_pi), dim=1), dim=1, keepdim=True)[0]
                actor_loss = (ent_coef * log_prob - q_pi).mean()
                if self.residual_penalty > 0:
                    mean_action = th.tanh(self.actor.get_action_dist_params(data.observations)[0])
                    penalty = (mean_action**2).sum(dim=1).mean()
                    penalties.append(penalty.item())
                    actor_loss = actor_loss + self.residual_penalty * penalty
                actor_losses.append(actor_loss.item())
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self._critic_gradients(True)
                self.actor.optimizer.step()
            if gradient_step % self.target_update_interval == 0:
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.batch_norm_stats, self.batch_norm_stats_target, 1.0)
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", float(np.mean(ent_coefs)))
        self.logger.record("train/critic_loss", float(np.mean(critic_losses)))
        if actor_losses:
            self.logger.record("train/actor_loss", float(np.mean(actor_losses)))
        if penalties:
            self.logger.record("train/residual_penalty", float(np.mean(penalties)))

    def _critic_gradients(self, enabled: bool) -> None:
        """Whether the critic's optimised weights (not a features extractor it shares with the actor) take gradients."""
        for group in self.critic.optimizer.param_groups:
            for parameter in group["params"]:
                parameter.requires_grad_(enabled)

    def ent_coef_now(self) -> Any:
        """The entropy coefficient as it stands (tuned or fixed), without a gradient."""
        import torch as th

        return th.exp(self.log_ent_coef.detach()) if self.log_ent_coef is not None else self.ent_coef_tensor

    def min_q(self, observations: Any, actions: Any) -> Any:
        """The smaller of the twin critics' Q values per row: SAC's pessimistic estimate."""
        import torch as th

        return th.min(th.cat(self.critic(observations, actions), dim=1), dim=1).values
