"""Evaluation methods on held-out seeds: a registry of small functions, one a method.

Every method sees the same episodes: seed S runs the real forward skill and (for the methods that
start after the prefix) the real plan, then the object is displaced by an offset drawn from
``numpy.random.default_rng(S)`` (uniform +-r in x and y), and the method has the residual step
budget. Seeds at or above TRAIN_SEED_BASE are refused: training handoffs come from there.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from invman.errors import ConfigError
from invman.evaluation.method_names import method_name
from invman.pipeline import forward_operator, replan, run_prefix, target_for
from invman.planners.base import Planner
from invman.planners.builtin import BfsPlanner
from invman.planners.result import PlanStatus
from invman.residual.base_controller import base_controller, restoring_action
from invman.residual.env import ResidualEnv, episode_from_here
from invman.residual.handoffs import TRAIN_SEED_BASE
from invman.residual.policy import Act, acting, load_policy, rollout
from invman.runtime.atomic import check_folder, write_json
from invman.sim.forward import run_forward
from invman.sim.primitives import Primitives
from invman.sim.world import World
from invman.symbolic.extraction import Extraction
from invman.symbolic.inverse import episode_target, restored_placements
from invman.symbolic.structs import InverseTarget
from invman.tasks.config import TaskConfig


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
    yaw_error_deg: float | None = None  # a task with an orientation literal: the largest turn left (degrees)
    # several restored objects: each one's final distance (mm); ``distance_mm`` is the largest
    by_object: dict[str, float] | None = None


@dataclass
class Evaluation:
    """What every episode of one evaluation shares: the task, its world, I(o), the planner, the policy."""

    config: TaskConfig
    world: World
    extraction: Extraction
    target: InverseTarget
    planner: Planner
    act: Act | None = None

    def offset(self, seed: int) -> np.ndarray:
        """The held-out perturbation of episode ``seed``."""
        return episode_offset(seed, self.config.residual.perturbation, self.target)

    def after_prefix(self, seed: int) -> tuple[ResidualEnv, dict[str, np.ndarray], dict[str, Any]]:
        """Run the forward skill and the plan, settle the arm, perturb: the residual's starting point."""
        prefix = run_prefix(self.config, self.world, seed, self.planner, self.extraction, self.target)
        return episode_from_here(self.config, self.world, prefix.target, self.offset(seed))

    def after_forward(self, seed: int, log: list[np.ndarray] | None = None) -> tuple[Primitives, InverseTarget]:
        """Run the forward skill only (its actions recorded into ``log``); the episode's I(o) with it."""
        start = self.world.reset(seed)
        primitives = Primitives(self.world)
        if log is not None:
            primitives.arm.log = log
        run_forward(primitives, self.config)
        return primitives, episode_target(self.target, start, self.config.predicates)

    def policy(self) -> Act:
        """The loaded policy (``evaluate`` loads one for every method that needs it)."""
        if self.act is None:
            raise ConfigError("this method needs --policy")
        return self.act

    @property
    def budget(self) -> int:
        """The residual's step budget."""
        return self.config.residual.episode_steps


Outcome = tuple[ResidualEnv, dict[str, Any], int]  # the env, the last info, the steps taken


def _prefix(run: Evaluation, seed: int) -> Outcome:
    env, _, info = run.after_prefix(seed)
    return env, info, 0


def _random(run: Evaluation, seed: int) -> Outcome:
    env, obs, _ = run.after_prefix(seed)
    run.world.narrate("random actions in the whole box")
    rng = np.random.default_rng(seed)
    info, steps = rollout(env, obs, lambda _: rng.uniform(-1.0, 1.0, env.action_space.shape), run.budget)
    return env, info, steps


def _policy(run: Evaluation, seed: int) -> Outcome:
    env, obs, _ = run.after_prefix(seed)
    run.world.narrate("residual policy")
    info, steps = rollout(env, obs, run.policy(), run.budget)
    return env, info, steps


def _scripted(run: Evaluation, seed: int) -> Outcome:
    env, obs, _ = run.after_prefix(seed)
    run.world.narrate("the base controller alone")
    # the task's base (TurnCube's holds at the goal); a task trained with none is scored on restore's
    controller = base_controller(run.config.residual.base) or restoring_action
    info, steps = rollout(env, obs, controller, run.budget)
    return env, info, steps


def _replan(run: Evaluation, seed: int) -> Outcome:
    env, _, _ = run.after_prefix(seed)
    steps, plan = replan(run.config, run.world, run.planner, run.extraction, env.episode_target())
    if plan.status is not PlanStatus.SOLVED:  # the episode ends where the prefix left it: say so, once per seed
        print(f"invman eval: replan from seed {seed}'s displaced state: {plan.planner} found no plan", file=sys.stderr)
    return env, env.status(), steps


def _rewind(run: Evaluation, seed: int) -> Outcome:
    forward_actions: list[np.ndarray] = []
    _, target = run.after_forward(seed, forward_actions)
    # nothing was handed off: rewind starts where the push ended, unperturbed
    env, _, info = episode_from_here(run.config, run.world, target, np.zeros(2), settle=False, turn=np.zeros(1))
    held = np.asarray(info["literals_hold"]) & np.asarray(info["counted"])
    steps = Primitives(run.world).arm.rewind(forward_actions)
    info = env.status()
    info["fence_violations"] = int((held & ~np.asarray(info["literals_hold"])).sum())
    return env, info, steps


def _rl_only(run: Evaluation, seed: int) -> Outcome:
    primitives, target = run.after_forward(seed)
    primitives.upright()
    env, obs, _ = episode_from_here(run.config, run.world, target, run.offset(seed), settle=False)
    info, steps = rollout(env, obs, run.policy(), run.budget)
    return env, info, steps


@dataclass(frozen=True)
class Method:
    """An evaluation method: how one episode runs, whether it needs ``--policy``, what it is."""

    run: Callable[[Evaluation, int], Outcome]
    needs_policy: bool
    description: str


METHODS: dict[str, Method] = {
    "prefix": Method(_prefix, False, "the symbolic prefix alone"),
    "random": Method(_random, False, "prefix, then uniform random actions in the full action box for the budget"),
    "policy": Method(_policy, True, "prefix, then the trained policy (a residual over its base, or alone)"),
    "scripted": Method(_scripted, False, "prefix, then the base controller of ours alone, for the same budget"),
    "replan": Method(_replan, False, "prefix, then I(o) planned again from the object's current place"),
    "rewind": Method(_rewind, False, "the forward skill's recorded actions replayed reversed and negated"),
    "rl_only": Method(_rl_only, True, "RL only: a policy trained with --rl-only, from the post-forward state, no plan"),
}


def get_method(name: str) -> Method:
    """The method called ``name`` (an old name read with a notice); unknown names list the valid ones."""
    name = method_name(name)
    if name not in METHODS:
        raise ConfigError(f"unknown method {name!r}; valid are {list(METHODS)}")
    return METHODS[name]


def check_seeds(seeds: Sequence[int]) -> None:
    """Refuse empty ranges and seeds from the training range."""
    if not seeds:
        raise ConfigError("no evaluation seeds: give A:B with A < B")
    highest = seeds[-1] if isinstance(seeds, range) and seeds.step > 0 else max(seeds)
    if highest >= TRAIN_SEED_BASE:
        raise ConfigError(f"seed {highest} is a training seed (>= {TRAIN_SEED_BASE}); evaluate on seeds below it")


def episode_offset(seed: int, radius: float, target: InverseTarget) -> np.ndarray:
    """The held-out perturbation of episode ``seed``: an xy offset for each object ``target`` restores."""
    objects = len(restored_placements(target))
    return np.random.default_rng(seed).uniform(-radius, radius, 2 * objects).reshape(objects, 2)


def run_episode(spec: Method, run: Evaluation, seed: int) -> EpisodeResult:
    """One held-out episode of ``spec`` and its end state."""
    started = time.monotonic()
    env, info, steps = spec.run(run, seed)
    holds = zip(env.literal_names, info["literals_hold"], info["counted"], strict=True)
    failing = [name for name, held, counted in holds if counted and not held]
    return EpisodeResult(
        seed,
        info["distance_mm"],
        info["success"],
        info["fence_violations"],
        steps,
        time.monotonic() - started,
        failing,
        info.get("yaw_error_deg"),
        {obj: o["distance_mm"] for obj, o in env.by_object().items()} if len(env.objects) > 1 else None,
    )


def check_evaluation(
    config: TaskConfig,
    method: str,
    seeds: Sequence[int],
    policy: str | Path | None,
    target: InverseTarget | None = None,
) -> Act | None:
    """Everything that can be checked before any simulation: method, policy, seeds; the policy.

    ``target`` (I(o)) is derived from the task's demos when not given.
    """
    spec = get_method(method)
    if spec.needs_policy and policy is None:
        raise ConfigError(f"method {method!r} needs --policy (e.g. domains/{config.name}/policy.zip)")
    check_seeds(seeds)
    base_controller(config.residual.base)  # an unknown base is named even where a policy brings its own
    if not (spec.needs_policy and policy):
        return None
    target = target or target_for(config, forward_operator(config))
    return acting(load_policy(policy, config, target))


def evaluate(
    config: TaskConfig,
    method: str,
    seeds: Sequence[int],
    policy: str | Path | None = None,
    planner: Planner | None = None,
    progress: bool = True,
    on_episode: Callable[[EpisodeResult], None] | None = None,
    videos: str | Path | None = None,
    video_episodes: int = 1,
) -> list[EpisodeResult]:
    """Run ``method`` on every seed, one after another in this process; one result per episode.
    ``planner``: the prefix's (and replan's), bfs when None. ``videos``: a folder where the first
    ``video_episodes`` episodes are recorded, ``METHOD-seedS.mp4`` each (``video.EpisodeVideo``)."""
    from invman.evaluation.video import EpisodeVideo

    extraction = forward_operator(config)
    target = target_for(config, extraction)
    method = method_name(method)
    act = check_evaluation(config, method, seeds, policy, target)
    spec = get_method(method)
    if videos is not None:
        check_folder(videos)
    world = World(config, render=videos is not None)
    run = Evaluation(config, world, extraction, target, planner or BfsPlanner(), act)
    results = []
    try:
        for index, seed in enumerate(tqdm(seeds, desc=f"eval {method}", disable=not progress)):
            if videos is not None and index < video_episodes:
                with EpisodeVideo(world, Path(videos) / f"{method}-seed{seed}.mp4"):
                    result = run_episode(spec, run, seed)
            else:
                result = run_episode(spec, run, seed)
            results.append(result)
            if on_episode:
                on_episode(result)
    finally:
        world.close()
    return results


def summarise(method: str, results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """The ``invman eval --json`` shape."""
    distances = np.array([r.distance_mm for r in results])
    return {
        "method": method_name(method),
        "n": len(results),
        "distance_mm_mean": round(float(distances.mean()), 3),
        "distance_mm_std": round(float(distances.std()), 3),
        "success_at_1cm": round(float(np.mean([r.success for r in results])), 4),
        "fence_violations": round(float(np.mean([r.fence_violations > 0 for r in results])), 4),
        "steps_mean": round(float(np.mean([r.steps for r in results])), 1),
        "wall_s": round(float(sum(r.wall_s for r in results)), 2),
        **_turns(results),
        **_each_object(results),
    }


def _each_object(results: Sequence[EpisodeResult]) -> dict[str, dict[str, float]]:
    """Each restored object's mean final distance (mm), where there are several."""
    measured = [r.by_object for r in results if r.by_object]
    if not measured:
        return {}
    return {"distance_mm_by_object": {obj: round(float(np.mean([m[obj] for m in measured])), 3) for obj in measured[0]}}


def _turns(results: Sequence[EpisodeResult]) -> dict[str, float]:
    """The orientation error left, where the task has one: mean and spread (degrees)."""
    turns = np.array([r.yaw_error_deg for r in results if r.yaw_error_deg is not None])
    if not len(turns):
        return {}
    return {"yaw_error_deg_mean": round(float(turns.mean()), 3), "yaw_error_deg_std": round(float(turns.std()), 3)}


def write_evaluation(path: str | Path, method: str, results: Sequence[EpisodeResult]) -> dict[str, Any]:
    """Write ``summarise`` plus every episode to ``path`` (the ``invman eval --out`` file); the summary."""
    summary = summarise(method, results)
    write_json(path, {**summary, "episodes": [r.__dict__ for r in results]})
    return summary
