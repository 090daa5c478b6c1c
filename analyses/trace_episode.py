"""One held-out episode step by step: the base controller alone, then a policy over it, from the same
handoff. Where a policy ends an episode farther than its base, this shows the step where they part.

    python analyses/trace_episode.py --task pickcube --seed 897 domains/pickcube/policy.zip

Each line: the step, the object's xy distance to its goal, the TCP relative to the object (mm), the
object's height (mm), the gripper width, the base's action, the policy's residual (0 for the base
alone) and the distance after the step.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from invman.evaluation.methods import Evaluation, check_seeds
from invman.pipeline import forward_operator, target_for
from invman.planners.builtin import BfsPlanner
from invman.residual.base_controller import base_controller, composed_action_for
from invman.residual.observation import ObservationLayout
from invman.residual.policy import gripper_of, load_policy
from invman.sim.world import World
from invman.tasks.config import load_task


def trace(run: Evaluation, seed: int, model: Any, alone: bool) -> float:
    """Print ``seed``'s episode, ``model``'s base alone or its base plus its residual (with no base the
    residual is the whole action, ``composed_action_for``); its final distance (mm)."""
    env, obs, info = run.after_prefix(seed)
    base = base_controller(model.base)
    residual, scale = (None, 0.0) if alone else (model, float(model.residual_scale))
    who = f"base {model.base} alone" if alone else f"the policy over base {model.base}"
    print(f"== {who}, seed {seed}: starts {info['distance_mm']:.2f} mm")
    for step in range(run.budget):
        obj = ObservationLayout.object_positions(obs)[0]
        goal = ObservationLayout.goal_positions(obs)[0]
        relative = ObservationLayout.tool_relative(obs)[0]
        width = ObservationLayout.gripper_width(obs)
        base_action = base(obs) if base is not None else np.zeros(4)
        res = np.zeros(4) if residual is None else residual.predict(obs, deterministic=True)[0]
        obs, _, _, _, info = env.step(composed_action_for(base, scale, obs, res, gripper_of(model)))
        print(
            f"{step:3d} off {1000 * np.linalg.norm((goal - obj)[:2]):6.2f} tcp-obj {np.round(1000 * relative, 1)} "
            f"z {1000 * obj[2]:5.1f} width {width:.3f} base {np.round(base_action, 2)} "
            f"residual {np.round(res, 2)} -> {info['distance_mm']:.2f} mm"
        )
    return float(info["distance_mm"])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("policy", type=Path)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--seed", type=int, required=True, help="a held-out seed (below the training range)")
    args = parser.parse_args()
    check_seeds([args.seed])
    config = load_task(args.task)
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    model = load_policy(args.policy, config, target)
    world = World(config)
    try:
        run = Evaluation(config, world, extraction, target, BfsPlanner())
        if model.base != "none":  # a policy with no base has no base to compare with
            trace(run, args.seed, model, alone=True)
        trace(run, args.seed, model, alone=False)
    finally:
        world.close()


if __name__ == "__main__":
    main()
