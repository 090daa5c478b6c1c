"""Where the first SAC-alone policy's episodes go: for each object, how far the hand starts from it, how
often the untrained policy moves it, and how often it brings a restored object nearer its pose.

A learner with no base sees only what its episodes show, and Eq. 4 pays nothing for nearing an object:
a restored object the first policy never moves gives no transition where its term changes, and no
hindsight goal either (results/NOTES.md, StackPyramid). Run it on a task of your own before a long
training of SAC alone.

    python analyses/first_policy_reach.py --task stackpyramid --episodes 60 \\
        --set residual_scale=0.25 --set initial_std=1.0

The first policy is a fresh learner as ``invman train`` builds it (``train.build_model``) with no base,
sampled as it samples while it collects: the hold-still mean with the fingers open, spread
``initial_std``. Episodes start after the prefix on held-out seeds 0 .. N-1, perturbed as ``invman
eval`` perturbs them.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from invman.evaluation.methods import Evaluation, check_seeds
from invman.pipeline import forward_operator, target_for
from invman.planners.builtin import BfsPlanner
from invman.residual.base_controller import ResidualActions, composed_action_for
from invman.residual.observation import ObservationLayout
from invman.residual.train import build_model
from invman.sim.world import World
from invman.tasks.config import TaskConfig, load_task
from invman.tasks.overrides import setting_overlay

NEARER_MM = 3.0  # a restored object counts as brought nearer its pose from this much
MOVED_MM = 5.0  # an object counts as moved from this much, in xy, from where the episode found it


def first_policy_reach(run: Evaluation, config: TaskConfig, episodes: int, seed: int = 0) -> dict[str, dict[str, Any]]:
    """Per object of the task: ``moved`` (share of episodes it moved ``MOVED_MM`` in xy); per restored one
    also ``start_mm`` (median, least, most distance of the hand at the handoff) and ``nearer`` (share of
    episodes where it came ``NEARER_MM`` nearer its pose at some step). ``seed`` seeds the learner."""
    settings = config.residual
    model = None
    names = [o.name for o in config.objects]
    moved: dict[str, list[float]] = {name: [] for name in names}
    start: dict[str, list[float]] = {}
    nearer: dict[str, list[float]] = {}
    for episode in range(episodes):
        env, obs, _ = run.after_prefix(episode)
        if model is None:  # the spaces come from an env; the learner is the same for every episode
            model = build_model(
                settings, ResidualActions(env, "none", settings.residual_scale, settings.gripper), seed, None
            )
        found = {name: run.world.position(name)[:2].copy() for name in names}
        first = {obj: values["distance_mm"] for obj, values in env.by_object().items()}
        hand = np.linalg.norm(ObservationLayout.tool_relative(obs), axis=1) * 1000.0
        for obj, distance in zip(env.objects, hand, strict=True):
            start.setdefault(obj, []).append(float(distance))
        farthest = dict.fromkeys(names, 0.0)
        closest = dict(first)
        for _ in range(run.budget):
            residual = model.predict(obs, deterministic=False)[0]
            obs, _, _, _, _ = env.step(
                composed_action_for(None, settings.residual_scale, obs, residual, settings.gripper)
            )
            for name in names:
                shift = 1000.0 * float(np.linalg.norm(run.world.position(name)[:2] - found[name]))
                farthest[name] = max(farthest[name], shift)
            for obj, values in env.by_object().items():
                closest[obj] = min(closest[obj], values["distance_mm"])
        for name in names:
            moved[name].append(float(farthest[name] >= MOVED_MM))
        for obj in env.objects:
            nearer.setdefault(obj, []).append(float(first[obj] - closest[obj] >= NEARER_MM))
    report: dict[str, dict[str, Any]] = {name: {"moved": float(np.mean(moved[name]))} for name in names}
    for obj, distances in start.items():
        report[obj]["start_mm"] = (float(np.median(distances)), float(np.min(distances)), float(np.max(distances)))
        report[obj]["nearer"] = float(np.mean(nearer[obj]))
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--episodes", type=int, default=60, help="held-out seeds 0 .. N-1")
    parser.add_argument("--seed", type=int, default=0, help="seeds the first policy")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="a [residual] setting (the base is always none)"
    )
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    check_seeds(list(range(args.episodes)))
    config = load_task(args.task, overlay=setting_overlay([*args.set, "base=none"]))  # SAC alone has no base
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    world = World(config)
    try:
        run = Evaluation(config, world, extraction, target, BfsPlanner())
        report = first_policy_reach(run, config, args.episodes, args.seed)
    finally:
        world.close()
    settings = config.residual
    print(
        f"{args.task}: {args.episodes} episodes of {settings.episode_steps} steps, the first policy of SAC alone "
        f"(reach {settings.residual_scale}, spread {settings.initial_std})"
    )
    for name, row in report.items():
        line = f"  {name}: moved >= {MOVED_MM:g} mm in {row['moved']:.0%}"
        if "start_mm" in row:
            median, least, most = row["start_mm"]
            line += (
                f"; the hand starts {median:.0f} mm from it ({least:.0f}-{most:.0f}); "
                f"{NEARER_MM:g} mm nearer its pose in {row['nearer']:.0%}"
            )
        print(line)


if __name__ == "__main__":
    main()
