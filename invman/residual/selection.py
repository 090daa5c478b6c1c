"""Choose among trained policies on validation episodes drawn from the training handoffs only.

Training seeds differ in the policy they give. Choosing the shipped one by its held-out score would
tune on the evaluation seeds; this ranks them on episodes from
the training handoff pool with offsets from VALIDATION_SEED (neither the periodic evaluation's nor any
training episode's offsets), so the held-out seeds stay unseen until ``invman eval``.
"""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from invman.errors import ConfigError, PolicyError
from invman.pipeline import forward_operator, target_for
from invman.residual.env import ResidualEnv
from invman.residual.handoffs import HandoffSnapshot, training_handoffs
from invman.residual.policy import acting, evaluate_policy_on, load_policy
from invman.runtime.atomic import write_bytes_via
from invman.sim.world import World
from invman.tasks.config import TaskConfig

VALIDATION_SEED = 31_337  # not train.EVAL_SEED (tested)


def rank_key(result: dict[str, Any]) -> tuple[float, float, float]:
    """Better first: more successes, then fewer fence violations, then a smaller mean distance."""
    return (-result["success"], result["fence_violation_rate"], result["distance_mm"])


def validate(
    config: TaskConfig, policies: Sequence[str | Path], episodes: int, handoffs: str | Path | None = None
) -> list[dict[str, Any]]:
    """Each policy on the same ``episodes`` validation episodes; best first (``rank_key``)."""
    if episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {episodes}")
    if not policies:
        raise ConfigError("no policies given; pass one or more policy.zip files")
    missing = [str(p) for p in policies if not Path(p).is_file()]
    if missing:
        raise PolicyError(f"policy files {missing} do not exist; train them with invman train")
    if handoffs is not None and not Path(handoffs).is_file():
        raise ConfigError(f"--handoffs {str(handoffs)!r} is not a file; give a training run's handoffs.pt")
    return validate_on(config, policies, episodes, training_handoffs(config, Path(handoffs) if handoffs else None))


def validate_on(
    config: TaskConfig, policies: Sequence[str | Path], episodes: int, pool: list[HandoffSnapshot]
) -> list[dict[str, Any]]:
    """``validate`` on a pool already read: the handoffs, or rl_only's post-forward starts."""
    target = target_for(config, forward_operator(config))
    models = [load_policy(path, config, target) for path in policies]
    results = []
    for path, model in zip(policies, models, strict=True):
        # a world of its own per policy: restores depend on what the scene simulated before (NOTES.md),
        # so a shared world scored one policy by its place in the list
        world = World(config)
        try:
            metrics = evaluate_policy_on(
                ResidualEnv(config, world, pool, target), acting(model), episodes, VALIDATION_SEED
            )
        finally:
            world.close()
        results.append({"policy": str(path), **metrics})
    return sorted(results, key=rank_key)


def copy_best(results: Sequence[dict[str, Any]], destination: str | Path) -> Path:
    """Copy the best-ranked policy file to ``destination`` atomically."""
    return write_bytes_via(destination, lambda tmp: shutil.copyfile(results[0]["policy"], tmp))
