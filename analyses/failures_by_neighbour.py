"""Where held-out episodes fail, by how near another object stood to a restored pose at reset.

    python analyses/failures_by_neighbour.py --task stackcube --near 0.10 results/stackcube/eval/reward_alone-seed*.json

The episodes of each evaluation file (``invman eval``'s JSON) are split by their scene's neighbour
distance: the xy distance, at the episode's reset, from each restored object's pose to the nearest
other object, the smallest over the restored objects. A split's failure rate counts a miss or a
violated fence. ``--handoffs`` adds the share of a training pool's scenes (a run's handoffs.pt) in the
near split: a split the pool lacks is told from one it holds and still fails on.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from invman.errors import ConfigError
from invman.evaluation.run_files import read_json
from invman.pipeline import forward_operator, target_for
from invman.residual.handoffs import training_handoffs
from invman.sim.world import World
from invman.symbolic.inverse import restored_placements
from invman.tasks.config import TaskConfig, load_task


def neighbour_distance(world: World, config: TaskConfig, placements: list[tuple[str, str]], seed: int) -> float:
    """Seed ``seed``'s smallest xy distance (m) from a restored pose to another object, at reset; inf
    where the task has no other object. ``placements``: the (object, pose) pairs the residual restores."""
    world.reset(seed)
    nearest = np.inf
    for obj, pose in placements:
        at = np.asarray(world.pose_positions[pose], dtype=np.float64)[:2]
        for other in config.objects:
            if other.name != obj:
                nearest = min(nearest, float(np.linalg.norm(world.position(other.name)[:2] - at)))
    return nearest


def failed(episode: dict) -> bool:
    return not episode["success"] or episode["fence_violations"] > 0


def split(episodes: list[dict], distances: dict[int, float], near: float) -> dict[str, tuple[int, int]]:
    """(episodes, failures) of the near and the far split."""
    counts = {"near": [0, 0], "far": [0, 0]}
    for episode in episodes:
        side = counts["near" if distances[episode["seed"]] <= near else "far"]
        side[0] += 1
        side[1] += failed(episode)
    return {name: (n, f) for name, (n, f) in counts.items()}


def _episodes(path: Path) -> list[dict]:
    """The episodes of an evaluation file; a file of another kind stops the script, naming it."""
    try:
        episodes = read_json(path, dict, "an evaluation (invman eval --out)").get("episodes")
    except (OSError, ConfigError):
        episodes = None
    if isinstance(episodes, list) and all(
        isinstance(e, dict) and {"seed", "success", "fence_violations"} <= set(e) for e in episodes
    ):
        return episodes
    raise SystemExit(f"{path}: not an evaluation file (invman eval --out writes one, with its episodes)")


def _rate(n: int, f: int) -> str:
    return f"{f}/{n} ({100.0 * f / n:.1f} %)" if n else "0/0"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", required=True)
    parser.add_argument("--near", type=float, default=0.10, help="the near split's bound (m); default 0.10")
    parser.add_argument("--handoffs", type=Path, help="a training run's handoffs.pt: its scenes' share near")
    parser.add_argument("evaluations", nargs="+", type=Path, help="invman eval's JSON files")
    args = parser.parse_args()
    if not args.near > 0:
        parser.error(f"--near must be a distance > 0 (m), got {args.near}")
    config = load_task(args.task)
    files = {path: _episodes(path) for path in args.evaluations}
    placements = restored_placements(target_for(config, forward_operator(config)))
    world = World(config)
    try:
        seeds = sorted({e["seed"] for episodes in files.values() for e in episodes})
        distances = {seed: neighbour_distance(world, config, placements, seed) for seed in seeds}
        pool = [s.seed for s in training_handoffs(config, args.handoffs, progress=False)] if args.handoffs else []
        pool_distances = [neighbour_distance(world, config, placements, seed) for seed in pool]
    finally:
        world.close()
    near_seeds = sum(d <= args.near for d in distances.values())
    print(
        f"{args.task}: {near_seeds} of {len(seeds)} held-out scenes have an object within {args.near} m of a restored pose"
    )
    if pool:
        print(f"  training pool {args.handoffs}: {sum(d <= args.near for d in pool_distances)} of {len(pool)} scenes")
    every = [e for episodes in files.values() for e in episodes]
    for name, episodes in [*files.items(), ("all files", every)]:
        counts = split(episodes, distances, args.near)
        print(f"  {name}: failed near {_rate(*counts['near'])}, far {_rate(*counts['far'])}")


if __name__ == "__main__":
    main()
