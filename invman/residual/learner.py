"""The learner: SAC on the residual, starting from the base controller alone (or, with no base, from
holding the handoff still with the fingers open).

Four changes to stable-baselines3's SAC, each because the residual starts from a base that already
restores the object and random residuals only undo that:
- the actor's mean starts at the hold-still action (its last layer zeroed; with no base and the finger
  entry a target, that entry open, the handoff's gripper_open() fence) and its spread at
  ``initial_std``: the first policy is the base plus noise, not the base plus a random function;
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
Each change goes through what SB3 exposes, so its training loop (``SAC.train``) stays its own: the
optimizers are Adam with a hold and a step hook (``HookedAdam``), made in ``_setup_model``; the
penalty's batch is the replay buffer's last sample (``her.LastSample``); ``train`` sets the holds and
calls SB3's. The critic's weights take no gradient from the actor's loss (frozen between the critic's
step and the actor's), which SB3 would compute and discard. ``TESTED_SB3`` is the release line this
was checked against: a test fails outside it, since a hook SB3 moves would change training silently.
``base``, ``residual_scale``, ``gripper``, ``task``, ``reward`` and the observation shapes are saved with
the model, so a policy file says how it acts and for what (``policy.RECORD``, ``policy.acting``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import torch as th
from stable_baselines3 import SAC

from invman.errors import PolicyError
from invman.tasks.settings import ACTIONS, BASE_ENTRIES, ResidualSettings

_SHIPPED = ResidualSettings()  # the defaults are the settings' own, written once (invman/tasks/settings.py)

# the no-base policy's first mean gripper action: nearly open (the squashing never reaches 1)
OPEN_FINGERS = 0.9

TESTED_SB3 = "2.9"  # the stable-baselines3 release line whose SAC.train these hooks were checked against


class HookedAdam(th.optim.Adam):
    """Adam whose step can be held, with a call just before each step and one just after it."""

    def __init__(self, params: Any, **options: Any) -> None:
        super().__init__(params, **options)
        self.held = False
        self.before_step: Callable[[], None] | None = None
        self.after_step: Callable[[], None] | None = None

    def step(self, closure: Any = None) -> Any:  # type: ignore[override]
        if self.before_step is not None:
            self.before_step()
        loss = None if self.held else super().step(closure)
        if self.after_step is not None:
            self.after_step()
        return loss


def _hooked(optimizer: th.optim.Optimizer) -> HookedAdam:
    """A HookedAdam over ``optimizer``'s parameters with its settings (made before any step)."""
    return HookedAdam([group["params"] for group in optimizer.param_groups][0], **optimizer.defaults)


class ResidualSAC(SAC):
    """SAC whose actor starts at a zero residual and waits ``critic_warmup`` gradient steps for the critic."""

    def __init__(
        self,
        *args: Any,
        base: str = _SHIPPED.base,
        residual_scale: float = _SHIPPED.residual_scale,
        gripper: str = _SHIPPED.gripper,  # a file from before the record moved its fingers so
        initial_std: float = _SHIPPED.initial_std,
        critic_warmup: int = _SHIPPED.critic_warmup,
        residual_penalty: float = _SHIPPED.residual_penalty,
        task: str | None = None,
        reward: str | None = None,
        settings_digest: str | None = None,
        **kwargs: Any,
    ) -> None:
        self.residual_penalty = residual_penalty  # read by _setup_model's hooks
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
        self.gripper = gripper
        self.critic_warmup = critic_warmup
        shape = getattr(getattr(self, "action_space", None), "shape", None)
        self.action_layout = next((name for name, entries in ACTIONS.items() if shape == (len(entries),)), None)
        if kwargs.get("_init_setup_model", True):  # SB3's load builds the model later, then loads its weights
            # the gripper is the 4th entry of every layout (ACTIONS)
            # the fingers' entry holds them open as a move's 0, as a target only near 1
            open_fingers = base == "none" and gripper == "target" and self.action_layout is not None
            self._start_at_hold(initial_std, open_fingers=open_fingers)

    def _setup_model(self) -> None:
        from gymnasium import spaces

        from invman.residual.her import LastSample, LastSampleDictReplayBuffer, LastSampleReplayBuffer

        if self.replay_buffer_class is None:  # SB3's choice, keeping its last sample
            dict_space = isinstance(self.observation_space, spaces.Dict)
            self.replay_buffer_class = LastSampleDictReplayBuffer if dict_space else LastSampleReplayBuffer
        if self.residual_penalty > 0 and not issubclass(self.replay_buffer_class, LastSample):
            raise PolicyError(
                f"ResidualSAC with residual_penalty {self.residual_penalty} needs a replay buffer that keeps its "
                f"last sample (invman.residual.her.LastSample); {self.replay_buffer_class.__name__} does not"
            )
        super()._setup_model()
        self.actor.optimizer = _hooked(self.actor.optimizer)
        self.critic.optimizer = _hooked(self.critic.optimizer)
        if self.ent_coef_optimizer is not None:
            self.ent_coef_optimizer = _hooked(self.ent_coef_optimizer)
        # the actor's loss reaches the critic's weights too: frozen from the critic's step to the
        # actor's, those gradients (which the critic's next step would zero first) are not computed
        self.critic.optimizer.after_step = lambda: self._critic_gradients(False)
        self.actor.optimizer.before_step = self._add_penalty
        self.actor.optimizer.after_step = lambda: self._critic_gradients(True)

    def _start_at_hold(self, std: float, open_fingers: bool) -> None:
        """Start the actor's mean at the action that holds the handoff: a zero residual over a base; with
        no base the arm still and the fingers open (the handoff's gripper_open fence), since the action
        0 would close them halfway."""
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
        """SAC's own steps; during the warm-up the actor's and the entropy coefficient's held."""
        warm_up = self._n_updates < self.critic_warmup
        for optimizer in (self.actor.optimizer, self.ent_coef_optimizer):
            if isinstance(optimizer, HookedAdam):
                optimizer.held = warm_up
        super().train(gradient_steps, batch_size)

    def _add_penalty(self) -> None:
        """Before the actor's step: the gradient of ``residual_penalty`` x the mean squared residual of the
        policy's mean action on the step's batch, added to the actor's loss's."""
        if self.residual_penalty <= 0 or getattr(self.actor.optimizer, "held", False):
            return
        observations = self.replay_buffer.last_sample.observations  # type: ignore[union-attr]
        # the entries a base drives (the first four of every layout, ACTIONS): a wrist's turn has no base
        # to stay near, so it is the residual's whole (``composed_action_for``) and costs nothing here
        mean_action = th.tanh(self.actor.get_action_dist_params(observations)[0])[:, :BASE_ENTRIES]
        penalty = (mean_action**2).sum(dim=1).mean()
        (self.residual_penalty * penalty).backward()
        self.logger.record_mean("train/residual_penalty", penalty.item())

    def _critic_gradients(self, enabled: bool) -> None:
        """Whether the critic's optimised weights (not a features extractor it shares with the actor) take gradients."""
        for group in self.critic.optimizer.param_groups:
            for parameter in group["params"]:
                parameter.requires_grad_(enabled)

    def ent_coef_now(self) -> Any:
        """The entropy coefficient as it stands (tuned or fixed), without a gradient."""
        return th.exp(self.log_ent_coef.detach()) if self.log_ent_coef is not None else self.ent_coef_tensor

    def min_q(self, observations: Any, actions: Any) -> Any:
        """The smaller of the twin critics' Q values per row: SAC's pessimistic estimate."""
        return th.min(th.cat(self.critic(observations, actions), dim=1), dim=1).values
