"""Does the reward variant reach the policy? Train each variant briefly with task.toml's [residual]
settings (shortened) and the same seed, and compare their learning curves point by point.

With ``demo_rl_actor_scale = 0``, ``demo_q_weight = 0`` and no Q filter the actor never reads the
critic, so the curves should be identical: the reward then changes only the critic, and the ablations
repeat ``ours``. With ``--q-weight 1`` the actor follows the critic and the curves part.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import shutil
import tempfile
from pathlib import Path

from invman.config import TaskConfig, load_task
from invman.residual.train import train


def shortened(config: TaskConfig, demo_episodes: int, pretrain_steps: int, q_weight: float | None) -> TaskConfig:
    """task.toml's [residual] with fewer demonstrations and cloning steps, no checkpoints, and
    ``demo_q_weight`` = ``q_weight`` (None: task.toml's)."""
    assert config.residual is not None
    residual = dataclasses.replace(
        config.residual,
        demo_episodes=demo_episodes,
        demo_pretrain_steps=pretrain_steps,
        checkpoint_every=10**9,
        demo_q_weight=config.residual.demo_q_weight if q_weight is None else q_weight,
    )
    return dataclasses.replace(config, residual=residual)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--rewards", default="ours,two_sided")
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--demo-episodes", type=int, default=20)
    parser.add_argument("--pretrain-steps", type=int, default=2000)
    parser.add_argument("--handoffs", help="a handoffs.pt to reuse (skips making them)")
    parser.add_argument("--q-weight", type=float, help="demo_q_weight (default: task.toml's)")
    args = parser.parse_args()
    config = shortened(load_task("pushcube"), args.demo_episodes, args.pretrain_steps, args.q_weight)
    residual = config.residual
    assert residual is not None
    print(
        f"demo_rl_actor_scale {residual.demo_rl_actor_scale}, demo_q_weight {residual.demo_q_weight}, "
        f"demo_bc_filter {residual.demo_bc_filter}; "
        f"{args.steps} steps, seed {args.seed}, {args.demo_episodes} demonstrations"
    )
    curves = {}
    with tempfile.TemporaryDirectory() as tmp:
        for reward in args.rewards.split(","):
            out = Path(tmp) / reward
            out.mkdir()
            if args.handoffs:
                shutil.copy(args.handoffs, out / "handoffs.pt")
            summary = train(config, args.steps, args.seed, out, reward=reward, progress=False)
            curves[reward] = [
                (c["steps"], c["success"], c["distance_mm"], c["train_distance_mm"])
                for c in json.loads((out / "curve.json").read_text())
            ]
            print(
                f"{reward:10s} {summary['wall_s']:7.1f} s  "
                + "  ".join(f"{s}: {p:.2f} {d:.3f} mm" for s, p, d, _ in curves[reward])
            )
    first, *others = curves.values()
    same = all(curve == first for curve in others)
    print("curves identical (success, distance, training-episode distance at every point):", same)


if __name__ == "__main__":
    main()
