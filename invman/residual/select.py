"""Choose among trained policies on validation episodes drawn from the training handoffs only.

Training seeds differ in the policy they give (ours: 0.72-1.09 mm on the held-out seeds). Choosing the
shipped one by its held-out score would tune on the evaluation seeds; this ranks them on episodes from
the training handoff pool with offsets from VALIDATION_SEED (neither the periodic evaluation's nor any
training episode's offsets), so the held-out seeds stay unseen until ``invman eval``.
"""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from invman.atomic import write_bytes_via
from invman.config import TaskConfig
from invman.errors import ConfigError, PolicyError
from invman.residual.env import ResidualEnv
from invman.residual.handoffs import training_handoffs
from invman.residual.train import evaluate_policy_on
from invman.sim.episode import forward_operator, target_for
from invman.sim.world import World

VALIDATION_SEED = 31_337  # not train.EVAL_SEED (tested)


def rank_key(result: dict[str, Any]) -> tuple[float, float, float]:
    """Better first: more successes, then fewer fence violations, then a smaller mean distance."""
    return (-result["success"], result["fence_violation_rate"], result["distance_mm"])


def validate(
    config: TaskConfig, policies: Sequence[str | Path], episodes: int, handoffs: str | Path | None = None
) -> list[dict[str, Any]]:
    """Each policy on the same ``episodes`` validation episodes; best first (``rank_key``)."""
    from invman.evaluation.methods import load_policy

    if config.residual is None:
        raise ConfigError(f"task {config.name} has no [residual] section in task.toml")
    if episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {episodes}")
    if not policies:
        raise ConfigError("no policies given; pass one or more policy.zip files")
    missing = [str(p) for p in policies if not Path(p).is_file()]
    if missing:
        raise PolicyError(f"policy files {missing} do not exist; train them with invman train")
    world = World(config)
    try:
        pool = training_handoffs(config, world, Path(handoffs) if handoffs else None)
        env = ResidualEnv(config, world, pool, target_for(config, forward_operator(config)))
        results = []
        for path in policies:
            model = load_policy(path, env)
            results.append({"policy": str(path), **evaluate_policy_on(env, model, episodes, VALIDATION_SEED)})
    finally:
        world.close()
    return sorted(results, key=rank_key)


def copy_best(results: Sequence[dict[str, Any]], destination: str | Path) -> Path:
    """Copy the best-ranked policy file to ``destination`` atomically."""
    return write_bytes_via(destination, lambda tmp: shutil.copyfile(results[0]["policy"], tmp))
