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
from invman.symbolic.inverse import InverseTarget
from invman.tasks.config import TaskConfig

VALIDATION_SEED = 31_337  # not periodic.EVAL_SEED (tested)


def rank_key(result: dict[str, Any]) -> tuple[float, float, float]:
    """Better first: more successes, then fewer fence violations, then a smaller mean distance."""
    return (-result["success"], result["fence_violation_rate"], result["distance_mm"])


def validate(
    config: TaskConfig,
    policies: Sequence[str | Path],
    episodes: int,
    handoffs: str | Path | None = None,
    workers: int = 1,
) -> list[dict[str, Any]]:
    """Each policy on the same ``episodes`` validation episodes; best first (``rank_key``); ``workers``:
    how many are judged at once (``validate_on``)."""
    if episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {episodes}")
    if not policies:
        raise ConfigError("no policies given; pass one or more policy.zip files")
    missing = [str(p) for p in policies if not Path(p).is_file()]
    if missing:
        raise PolicyError(f"policy files {missing} do not exist; train them with invman train")
    if handoffs is not None and not Path(handoffs).is_file():
        raise ConfigError(f"--handoffs {str(handoffs)!r} is not a file; give a training run's handoffs.pt")
    pool = training_handoffs(config, Path(handoffs) if handoffs else None)
    return validate_on(config, policies, episodes, pool, workers)


def validate_on(
    config: TaskConfig,
    policies: Sequence[str | Path],
    episodes: int,
    pool: list[HandoffSnapshot],
    workers: int = 1,
) -> list[dict[str, Any]]:
    """``validate`` on a pool already read: the handoffs, or rl_only's post-forward starts; with
    ``workers`` > 1 the policies are judged in that many spawned processes at once."""
    target = target_for(config, forward_operator(config))
    models = [load_policy(path, config, target) for path in policies]  # a file that does not fit fails here
    workers = min(workers, len(policies))
    if workers <= 1:
        results = [_validated(config, model, episodes, pool, target) for model in models]
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        from invman.runtime.workers import start_worker

        # spawn: a fork would copy this process's simulator and tensor threads into the workers
        with ProcessPoolExecutor(workers, multiprocessing.get_context("spawn"), start_worker) as judges:
            futures = [judges.submit(_judged, config, str(path), episodes, pool, target) for path in policies]
            results = [future.result() for future in futures]
    return sorted(
        ({"policy": str(path), **metrics} for path, metrics in zip(policies, results, strict=True)), key=rank_key
    )


def _validated(
    config: TaskConfig, model: Any, episodes: int, pool: list[HandoffSnapshot], target: InverseTarget
) -> dict[str, float]:
    """One policy on the validation episodes, in a world of its own: restores depend on what the scene
    simulated before (NOTES.md), so a shared world scored one policy by its place in the list."""
    world = World(config)
    try:
        return evaluate_policy_on(ResidualEnv(config, world, pool, target), acting(model), episodes, VALIDATION_SEED)
    finally:
        world.close()


def _judged(
    config: TaskConfig, path: str, episodes: int, pool: list[HandoffSnapshot], target: InverseTarget
) -> dict[str, float]:
    import contextlib
    import io

    with contextlib.redirect_stderr(io.StringIO()):  # what loading says, the parent has said
        model = load_policy(path, config, target)
    return _validated(config, model, episodes, pool, target)


def copy_best(results: Sequence[dict[str, Any]], destination: str | Path) -> Path:
    """Copy the best-ranked policy file to ``destination`` atomically."""
    return write_bytes_via(destination, lambda tmp: shutil.copyfile(results[0]["policy"], tmp))
