"""Fitted predicates against hand-set ones, side by side on the same seeds: the operator, I(o), the plan,
and the symbolic prefix episode by episode (handoff valid, active set, distance, success at 1 cm).

    python bench/bench_fit.py --task pushcube --overlay fitted.toml --seeds 0:20
"""

from __future__ import annotations

import argparse

import numpy as np
from tqdm import tqdm

from invman.pipeline import forward_operator, prefix_summary, run_prefix, target_for
from invman.planners.registry import get_planner
from invman.runtime.options import parse_seeds
from invman.sim.world import World
from invman.tasks.config import load_task
from invman.tasks.overrides import read_overlay


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="pushcube", help="a task name or folder")
    parser.add_argument("--overlay", required=True, help="invman fit's overlay")
    parser.add_argument("--seeds", default="0:20")
    parser.add_argument("--planner", default="bfs")
    args = parser.parse_args()
    planner = get_planner(args.planner)
    configs = {"hand-set": load_task(args.task), "fitted": load_task(args.task, overlay=read_overlay(args.overlay))}
    setups = {}
    for label, config in configs.items():
        extraction = forward_operator(config)
        target = target_for(config, extraction)
        setups[label] = (config, extraction, target)
    (_, a, ta), (_, b, tb) = setups.values()
    same_operator = (a.operator.pre, a.operator.add, a.operator.delete) == (
        b.operator.pre,
        b.operator.add,
        b.operator.delete,
    )
    print(
        f"{args.task}: same operator {same_operator}, same I(o) {[str(t.literal) for t in ta.literals] == [str(t.literal) for t in tb.literals]}"
    )
    rows: dict[str, list[dict]] = {label: [] for label in setups}
    for label, (config, extraction, target) in setups.items():
        world = World(config)
        for seed in tqdm(parse_seeds(args.seeds), desc=f"prefix {label}"):
            rows[label].append(
                prefix_summary(world, run_prefix(config, world, seed, planner, extraction, target), target)
            )
        world.close()
    hand, fitted = rows["hand-set"], rows["fitted"]
    for label, results in rows.items():
        distances = np.asarray([r["final_distance_mm"] for r in results])
        print(
            f"{label:9s} valid {np.mean([r['valid'] for r in results]) * 100:5.1f} %  success {np.mean([r['success'] for r in results]) * 100:5.1f} %  "
            f"distance {distances.mean():.2f} ± {distances.std():.2f} mm  plans {sorted({' '.join(r['plan']) for r in results})}"
        )
    differ = [
        (h, f)
        for h, f in zip(hand, fitted, strict=True)
        if (h["valid"], h["active"], h["success"], h["plan"]) != (f["valid"], f["active"], f["success"], f["plan"])
    ]
    gaps = np.asarray([f["final_distance_mm"] - h["final_distance_mm"] for h, f in zip(hand, fitted, strict=True)])
    print(
        f"paired by seed: {len(differ)} of {len(hand)} episodes differ in validity, active set, success or plan; distance fitted - hand-set {gaps.mean():+.2f} ± {gaps.std():.2f} mm"
    )
    for h, f in differ[:5]:
        for label, r in (("hand-set", h), ("fitted", f)):
            print(
                f"  seed {r['seed']} {label:9s} valid {r['valid']} active {r['active']} success {r['success']} {r['final_distance_mm']:.1f} mm failed {r['failed_checks']}"
            )


if __name__ == "__main__":
    main()
