"""Forward push, pick at the push's end, and pick-then-place back at src, over many seeds.

Prints: push success (ManiSkill's own flag), pick success (holding), place xy error (mm).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

from invman.runtime.options import parse_seeds
from invman.sim.primitives import Primitives
from invman.sim.world import World
from invman.tasks.config import load_task


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", default="0:100")
    args = parser.parse_args()
    config = load_task("pushcube")
    world = World(config)
    push_ok, pick_ok, errors, goal_x, seconds = [], [], [], [], []
    for seed in tqdm(parse_seeds(args.seeds), desc="primitives"):
        started = time.monotonic()
        world.reset(seed)
        primitives = Primitives(world)
        src = world.position("src")
        goal_x.append(float(world.position("goal")[0]))
        push_ok.append(primitives.push("cube", "src", "goal").success and world.success())
        picked = primitives.pick("cube", "goal")
        pick_ok.append(picked.success)
        if picked.success:
            primitives.place("cube", "src")
            errors.append(float(np.linalg.norm((world.position("cube") - src)[:2]) * 1000))
        seconds.append(time.monotonic() - started)
    world.close()
    errors_arr = np.asarray(errors)
    far = np.asarray(goal_x) > 0.18
    print(f"seeds {args.seeds}: {len(push_ok)} episodes, {np.median(seconds):.2f} s median each")
    print(f"push success (ManiSkill)       {np.mean(push_ok) * 100:6.1f} %")
    print(
        f"pick success (holding)         {np.mean(pick_ok) * 100:6.1f} %  (goal beyond top-down reach x>0.18: {far.sum()} seeds, picked {np.mean(np.asarray(pick_ok)[far]) * 100:.1f} %)"
    )
    print(
        f"pick+place xy error at src     {errors_arr.mean():6.2f} ± {errors_arr.std():.2f} mm (median {np.median(errors_arr):.2f}, max {errors_arr.max():.2f})"
    )


if __name__ == "__main__":
    main()
