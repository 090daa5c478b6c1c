"""Does the reward variant reach the policy? Train each variant briefly with the same seed and a
shortened protocol, and compare their learning curves point by point.

With ``demo_q_weight = 0`` the actor never reads the critic, so the curves should be identical: the
reward then changes only the critic, and the ablations repeat ``ours``. With ``--q-weight 1`` the
actor follows the critic and the curves part.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path
from typing import Any

from invman.config import load_task
from invman.residual.train import train


def short_protocol(demo_episodes: int, pretrain_steps: int, q_weight: float | None) -> dict[str, Any]:
    """The overlay of the short protocol: fewer teacher episodes and cloning steps, no checkpoints, and
    ``demo_q_weight`` = ``q_weight`` (None: task.toml's)."""
    residual: dict[str, Any] = {
        "demo_episodes": demo_episodes,
        "demo_pretrain_steps": pretrain_steps,
        "checkpoint_every": 10**9,
    }
    if q_weight is not None:
        residual["demo_q_weight"] = q_weight
    return {"residual": residual}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--rewards", default="ours,two_sided")
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--demo-episodes", type=int, default=20)
    parser.add_argument("--pretrain-steps", type=int, default=2000)
    parser.add_argument("--handoffs", help="a handoffs.pt to reuse (skips making them)")
    parser.add_argument("--q-weight", type=float, help="demo_q_weight (default: task.toml's)")
    args = parser.parse_args()
    overlay = short_protocol(args.demo_episodes, args.pretrain_steps, args.q_weight)
    config = load_task(args.task, overlay=overlay)
    print(f"overlay {overlay}; {args.steps} steps, seed {args.seed}")
    curves = {}
    with tempfile.TemporaryDirectory() as tmp:
        for reward in args.rewards.split(","):
            out = Path(tmp) / reward
            out.mkdir()
            if args.handoffs:
                shutil.copy(args.handoffs, out / "handoffs.pt")
            summary = train(config, args.steps, args.seed, out, reward=reward, progress=False, overlay=overlay)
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
