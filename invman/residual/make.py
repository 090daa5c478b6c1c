"""The one way a residual env is made: invman's trainer and ``gymnasium.make`` both come through here.

The env SAC sees is the residual env wrapped by ``ResidualActions``: its action is the residual over
the task's base controller (``base = "none"``: the whole action, ``residual_scale`` its reach). Its
observation is a goal dict and ``compute_reward`` recomputes Eq. 4 for relabelled goals, so SB3's
``HerReplayBuffer`` works on it (with ``copy_info_dict=True``: the reward of a relabelled goal needs
the step's stored margins).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from invman.pipeline import forward_operator, target_for
from invman.residual.base_controller import ResidualActions
from invman.residual.env import ResidualEnv
from invman.residual.handoffs import HandoffSnapshot, pool_cache, training_handoffs, training_pool
from invman.sim.world import World
from invman.symbolic.inverse import InverseTarget
from invman.tasks.config import TaskConfig, load_task
from invman.tasks.overrides import as_overlay


class OwnWorldResidualActions(ResidualActions):
    """A residual env in a world of its own, which ``close`` closes."""

    def close(self) -> None:
        super().close()
        self.residual_env.world.close()


def residual_env(
    config: TaskConfig, handoffs: list[HandoffSnapshot], reward: str = "one_sided", target: InverseTarget | None = None
) -> ResidualActions:
    """A residual env of ``config`` over a pool of handoffs, in a world of its own, acting on the residual;
    ``target`` (I(o)) is derived from the task's demos when not given."""
    target = target or target_for(config, forward_operator(config))
    world = World(config)
    try:
        env = ResidualEnv(config, world, handoffs, target, reward=reward)
    except BaseException:
        world.close()
        raise
    settings = config.residual
    return OwnWorldResidualActions(env, settings.base, settings.residual_scale, settings.gripper)


def make_residual_env(
    task: str | Path,
    reward: str = "one_sided",
    overrides: Sequence[str] | Mapping[str, Any] = (),
    domains: Sequence[str | Path] = (),
    handoffs: str | Path | None = None,
    progress: bool = False,
) -> ResidualActions:
    """The residual env of ``task`` as ``gymnasium.make`` gives it.

    ``overrides``: ``--set`` assignments (``["base=none", "residual_scale=0.25"]``) or the nested
    mapping of an overlay. ``handoffs``: a pool file (``invman train``'s ``handoffs.pt``); by default
    the training pool is made once (about 20 s) and kept in the user's cache.
    """
    config = load_task(task, domains=domains, overlay=as_overlay(overrides))
    if handoffs is not None:  # a given pool is an input: read, never remade over
        return residual_env(config, training_handoffs(config, Path(handoffs), progress), reward)
    cache = pool_cache(config)
    cache.parent.mkdir(parents=True, exist_ok=True)
    return residual_env(config, training_pool(config, "handoff", cache, progress), reward)
