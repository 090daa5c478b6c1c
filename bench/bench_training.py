"""Where a training's time goes: a short real run, its wall time and env steps per second per phase.

Runs ``invman train`` for ``--steps`` env steps in a temporary folder (the handoff pool made there, or
copied from ``--handoffs``) and prints the phases ``train.json`` records: the handoff pool, the
critic's warm-up (the actor still), SAC proper, and the periodic evaluation inside both.

    python bench/bench_training.py --task pushcube --steps 4000
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

from invman.config import load_task
from invman.residual.train import train


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--handoffs", help="a handoffs.pt to reuse (skips making the pool)")
    args = parser.parse_args()
    config = load_task(args.task)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        out.mkdir()
        if args.handoffs:
            shutil.copy(args.handoffs, out / "handoffs.pt")
        summary = train(config, args.steps, args.seed, out, progress=False)
    phases = summary["phases"]
    warmup, sac = phases["critic_warmup"], phases["sac"]
    print(f"{args.task}: {summary['steps']} env steps in {summary['wall_s']} s (+ {phases['handoffs_s']} s handoffs)")
    print(f"  handoff pool            {phases['handoffs_s']:>8} s")
    rate = warmup["steps"] / warmup["wall_s"] if warmup["wall_s"] else float("nan")
    print(f"  critic warm-up          {warmup['wall_s']:>8} s  {warmup['steps']:>6} steps  {rate:6.1f} steps/s")
    print(
        f"  SAC (actor and critic)  {sac['wall_s']:>8} s  {sac['steps']:>6} steps  {sac['steps_per_s'] or float('nan'):6.1f} steps/s"
    )
    print(f"  periodic evaluation     {phases['periodic_evaluation_s']:>8} s  (inside the two above)")
    total = config.residual
    per_step = sac["wall_s"] / sac["steps"] if sac["steps"] else float("nan")
    print(
        f"  at this rate 20 000 steps take ~{(warmup['wall_s'] + per_step * (20000 - warmup['steps'])) / 60:.1f} min "
        f"(critic_warmup {total.critic_warmup} gradient steps)"
    )


if __name__ == "__main__":
    main()
