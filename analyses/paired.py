"""The base controller alone against learned policies, paired episode by episode, off the held-out seeds.

Episodes come from the training handoff pool with offsets drawn from ``invman select``'s validation
seed, so choosing a design by these figures never looks at the evaluation seeds. For each policy:
mean, p95 and share within 2 mm of the final distance, success and fence violations, and on how many
episodes it ended closer / farther than the base alone, with the mean paired difference.

    python analyses/paired.py --task pushcube --episodes 100 runs/a/policy.zip runs/b/policy.zip
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from invman.pipeline import forward_operator, target_for
from invman.residual.base_controller import restoring_action
from invman.residual.env import ResidualEnv
from invman.residual.handoffs import training_handoffs
from invman.residual.policy import Act, acting, final_infos, load_policy
from invman.residual.selection import VALIDATION_SEED
from invman.sim.world import World
from invman.tasks.config import load_task


def final_distances(env: ResidualEnv, act: Act, episodes: int) -> dict[str, np.ndarray]:
    """Final distance (mm), success and fence violation of ``act`` on each validation episode."""
    infos = final_infos(env, act, episodes, VALIDATION_SEED)
    return {
        "distance": np.array([i["distance_mm"] for i in infos]),
        "success": np.array([i["success"] for i in infos]),
        "fence": np.array([i["fence_violations"] > 0 for i in infos]),
    }


def line(name: str, result: dict[str, np.ndarray], base: np.ndarray | None) -> str:
    d = result["distance"]
    text = (
        f"| {name} | {d.mean():.3f} | {np.percentile(d, 95):.3f} | {100 * np.mean(d < 2):.0f} % | "
        f"{100 * result['success'].mean():.0f} % | {100 * result['fence'].mean():.0f} % |"
    )
    if base is None:
        return text + " — | — |"
    return text + f" {int(np.sum(d < base))} / {int(np.sum(d > base))} | {np.mean(d - base):+.3f} |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policies", nargs="*", type=Path)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--handoffs", type=Path, help="a training run's handoffs.pt (skips making the pool)")
    args = parser.parse_args()
    config = load_task(args.task)
    pool = training_handoffs(config, args.handoffs)
    world = World(config)
    try:
        target = target_for(config, forward_operator(config))
        env = ResidualEnv(config, world, pool, target)
        radius = config.residual.perturbation
        print(f"{args.task}: {args.episodes} validation episodes from {len(pool)} training handoffs, +-{radius} m")
        print(
            "| policy | mean (mm) | p95 (mm) | within 2 mm | success | fences | closer / farther | paired diff (mm) |"
        )
        print("|---|---|---|---|---|---|---|---|")
        base = final_distances(env, restoring_action, args.episodes)
        print(line("base controller alone", base, None), flush=True)
        for path in args.policies:
            result = final_distances(env, acting(load_policy(path, config, target)), args.episodes)
            print(line(str(path), result, base["distance"]), flush=True)
    finally:
        world.close()


if __name__ == "__main__":
    main()
