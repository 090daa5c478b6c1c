"""Evaluation methods on held-out seeds: the prefix alone, prefix + random, prefix + SAC (ours), baselines.

Every method sees the same episodes: seed S runs the real forward skill and (for prefix, random and
ours) the real plan, then the cube is displaced by an offset drawn from ``numpy.random.default_rng(S)``
(uniform +-r in x and y), and the method has the residual step budget. ``rl_only`` starts from the
post-forward state (perturbed the same way) with the same budget; ``rewind`` replays the forward
skill's recorded actions reversed and negated from the post-forward state (its budget is the length of
the forward skill). ``replan`` (ours, beyond the paper) plans I(o) again from the perturbed handoff,
with the cube's current place as a new pose object, and executes it on the primitives. Seeds at or above TRAIN_SEED_BASE are refused: they are
where training handoffs come from.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from invman.config import TaskConfig
from invman.errors import ConfigError, PolicyError
from invman.residual.demos import restoring_action
from invman.residual.env import ResidualEnv
from invman.residual.handoffs import TRAIN_SEED_BASE, settle_posture, snapshot
from invman.sim.episode import forward_operator, run_prefix, target_for
from invman.sim.forward import run_skill
from invman.sim.primitives import Primitives
from invman.sim.world import World

METHODS = ("prefix", "random", "ours", "rewind", "rl_only", "replan", "scripted")
POLICY_METHODS = ("ours", "rl_only")


@dataclass(frozen=True)
class EpisodeResult:
    """One evaluation episode's end state."""

    seed: int
    distance_mm: float
    success: bool
    fence_violations: int
    steps: int
    wall_s: float
    failing: list[str]  # the literals of I(o) that do not hold at the end


def _space_shapes(space: Any) -> Any:
    """A space's shape, or for a dict space its key -> shape mapping (what a policy was built for)."""
    spaces = getattr(space, "spaces", None)
    if isinstance(spaces, dict):
        return {key: tuple(sub.shape) for key, sub in spaces.items()}
    return tuple(space.shape)


def load_policy(path: str | Path, env: ResidualEnv) -> Any:
    """Load a SAC policy and check it fits the env's observation and action spaces."""
    from stable_baselines3 import SAC

    path = Path(path)
    if not path.is_file():
        raise PolicyError(f"policy file {str(path)!r} does not exist; train one with invman train")
    try:
        # a policy acts without its replay buffer; a HER buffer would insist on an env to load
        no_buffer: dict[str, Any] = {"replay_buffer_class": None, "replay_buffer_kwargs": {}, "buffer_size": 1}
        model = SAC.load(path, device="cpu", custom_objects=no_buffer)
    except Exception as exc:  # SB3 raises zipfile, pickle and value errors
        raise PolicyError(f"cannot load policy {str(path)!r}: {exc}") from exc
    if _space_shapes(model.observation_space) != _space_shapes(env.observation_space):
        raise PolicyError(
            f"policy {path} expects observations {_space_shapes(model.observation_space)}, "
            f"the env gives {_space_shapes(env.observation_space)}"
        )
    if model.action_space.shape != env.action_space.shape:
        raise PolicyError(
            f"policy {path} acts in shape {model.action_space.shape}, the env takes {env.action_space.shape}"
        )
    return model


def check_seeds(seeds: Sequence[int]) -> None:
    """Refuse empty ranges and seeds from the training range."""
    if not seeds:
        raise ConfigError("no evaluation seeds: give A:B with A < B")
    leaked = [s for s in seeds if s >= TRAIN_SEED_BASE]
    if leaked:
        raise ConfigError(
            f"seeds {leaked[:3]}... are training seeds (>= {TRAIN_SEED_BASE}); evaluate on seeds below it"
        )


def episode_offset(seed: int, radius: float) -> np.ndarray:
    """The held-out perturbation of episode ``seed``."""
    return np.random.default_rng(seed).uniform(-radius, radius, 2)


def residual_episode(
    config: TaskConfig, world: World, target: Any, offset: np.ndarray, settle: bool = True
) -> tuple[ResidualEnv, dict[str, np.ndarray], dict[str, Any]]:
    """Start a residual episode from the world's current state: (settle the posture,) snapshot, perturb."""
    assert config.residual is not None
    if settle:
        settle_posture(world, config.residual.handoff_height)
    env = ResidualEnv(config, world, [snapshot(world)], target)
    obs, info = env.reset(options={"handoff": 0, "offset": offset})
    return env, obs, info


def evaluate(
    config: TaskConfig,
    method: str,
    seeds: Sequence[int],
    policy: str | Path | None = None,
    planner: str = "bfs",
    progress: bool = True,
    on_episode: Callable[[EpisodeResult], None] | None = None,
) -> list[EpisodeResult]:
    """Run ``method`` on every seed and return one result per episode."""
    if method not in METHODS:
        raise ConfigError(f"unknown method {method!r}; valid are {list(METHODS)}")
    if config.residual is None:
        raise ConfigError(f"task {config.name} has no [residual] section in task.toml")
    if method in POLICY_METHODS and policy is None:
        raise ConfigError(f"method {method!r} needs --policy (e.g. domains/pushcube/policy.zip)")
    if method in POLICY_METHODS and not Path(policy).is_file():  # type: ignore[arg-type]
        raise PolicyError(f"policy file {str(policy)!r} does not exist; train one with invman train")
    check_seeds(seeds)
    world = World(config)
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    results = []
    model = None
    try:
        for seed in tqdm(list(seeds), desc=f"eval {method}", disable=not progress):
            started = time.monotonic()
            offset = episode_offset(seed, config.residual.perturbation)
            forward_actions: list[np.ndarray] = []
            if method in ("rewind", "rl_only"):
                world.reset(seed)
                primitives = Primitives(world)
                primitives.arm.log = forward_actions
                run_skill(primitives, config, config.forward_skill)
                if method == "rewind":
                    offset = np.zeros(2)  # nothing was handed off: rewind starts where the push ended
                else:
                    primitives.upright()
            else:
                run_prefix(config, world, seed, planner, extraction, target)
            env, obs, info = residual_episode(config, world, target, offset, settle=method not in ("rewind", "rl_only"))
            if method in POLICY_METHODS and model is None:
                model = load_policy(policy, env)  # type: ignore[arg-type]
            rng = np.random.default_rng(seed)
            if method == "replan":
                steps = replan(config, world, planner, extraction, target)
                info = env.status()
            elif method == "rewind":
                held = np.asarray(info["literals_hold"])
                steps = Primitives(world).arm.rewind(forward_actions)
                info = env.status()
                info["fence_violations"] = int((held & ~np.asarray(info["literals_hold"])).sum())
            else:
                steps = 0 if method == "prefix" else config.residual.episode_steps
                for _ in range(steps):
                    if method == "random":
                        action = rng.uniform(-1.0, 1.0, 4)
                    elif method == "scripted":
                        action = restoring_action(obs)
                    else:
                        assert model is not None
                        action, _ = model.predict(obs, deterministic=True)
                    obs, _, _, _, info = env.step(action)
            failing = [n for n, h in zip(env.literal_names, info["literals_hold"], strict=True) if not h]
            result = EpisodeResult(
                seed,
                info["distance_mm"],
                info["success"],
                info["fence_violations"],
                steps,
                time.monotonic() - started,
                failing,
            )
            results.append(result)
            if on_episode:
                on_episode(result)
    finally:
        world.close()
    return results


def replan(config: TaskConfig, world: World, planner: str, extraction: Any, target: Any) -> int:
    """Close the loop symbolically: name the object's current place as a pose, plan I(o) again, execute.

    Returns the simulator steps the second plan took. The residual step budget does not bind it.
    """
    import tempfile

    from grounding import ObjectState, SceneGraph
    from invman.pddl.emit import emit, inverse_task, load_bindings
    from invman.planners.registry import get_planner
    from invman.sim.executor import execute_plan

    scene = world.scene()
    cube = scene.get("cube")
    here = ObjectState("here", "pose", cube.position)
    state = SceneGraph(objects=(*scene.objects, here), robot=scene.robot, meta=scene.meta)
    task = inverse_task(config, extraction.operator, dict(extraction.binding), state, target, config.handoff.theta)
    primitives = Primitives(world)
    with tempfile.TemporaryDirectory(prefix="invman-replan-") as tmp:
        files = emit(task, state, tmp)
        plan = get_planner(planner).solve(files["domain"], files["problem"])
        execute_plan(list(plan.plan), load_bindings(files["bindings"]), primitives)
    primitives.upright()
    return primitives.arm.steps


def summarise(method: str, results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """The ``invman eval --json`` shape."""
    distances = np.array([r.distance_mm for r in results])
    return {
        "method": method,
        "n": len(results),
        "distance_mm_mean": round(float(distances.mean()), 3),
        "distance_mm_std": round(float(distances.std()), 3),
        "success_at_1cm": round(float(np.mean([r.success for r in results])), 4),
        "fence_violations": round(float(np.mean([r.fence_violations > 0 for r in results])), 4),
        "steps_mean": round(float(np.mean([r.steps for r in results])), 1),
        "wall_s": round(float(sum(r.wall_s for r in results)), 2),
    }


def write_evaluation(path: str | Path, method: str, results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """Write ``summarise`` plus every episode to ``path`` (the ``invman eval --out`` file); the summary."""
    from invman.atomic import write_json

    summary = summarise(method, results)
    write_json(path, {**summary, "episodes": [r.__dict__ for r in results]})
    return summary
