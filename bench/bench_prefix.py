"""``invman run`` with no residual over many seeds: fence/active split, distance, success at 1 cm."""

from __future__ import annotations

import argparse
import collections
import time

import numpy as np
from tqdm import tqdm

from invman.pipeline import forward_operator, prefix_summary, run_prefix, target_for
from invman.planners.registry import get_planner
from invman.runtime.options import parse_seeds
from invman.sim.world import World
from invman.symbolic.inverse import restored_placements
from invman.tasks.config import load_task


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="pushcube", help="a task name or folder")
    parser.add_argument("--seeds", default="0:100")
    parser.add_argument("--planner", default="bfs")
    args = parser.parse_args()
    config = load_task(args.task)
    planner = get_planner(args.planner)
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    world = World(config)
    rows, seconds = [], []
    for seed in tqdm(parse_seeds(args.seeds), desc=f"prefix ({args.planner})"):
        started = time.monotonic()
        rows.append(prefix_summary(world, run_prefix(config, world, seed, planner, extraction, target), target))
        seconds.append(time.monotonic() - started)
    world.close()
    distances = np.asarray([r["final_distance_mm"] for r in rows])
    splits = collections.Counter(tuple(r["active"]) for r in rows)
    missed = [r for r in rows if r["final_distance_mm"] >= 10.0]
    print(f"seeds {args.seeds}, planner {args.planner}: {len(rows)} episodes, {np.median(seconds):.2f} s median each")
    print(
        f"final distance to src          {distances.mean():.2f} ± {distances.std():.2f} mm (median {np.median(distances):.2f})"
    )
    print(f"success @ 1 cm (all of I(o))   {np.mean([r['success'] for r in rows]) * 100:.1f} %")
    print(
        f"valid handoffs                 {np.mean([r['valid'] for r in rows]) * 100:.1f} %, retries {sum(r['retries'] for r in rows)}"
    )
    print("active sets:")
    for active, count in splits.most_common():
        print(f"  {count:4d} x A = {list(active)}")
    placements = [f"at_pose({obj},{pose})" for obj, pose in restored_placements(target)]
    ok = all(set(r["active"]) & set(placements) for r in missed)
    print(f"an at_pose literal of {placements} active wherever a placement missed 1 cm: {ok} ({len(missed)} misses)")


if __name__ == "__main__":
    main()
