"""The reward ablations where the reward reaches the policy: each variant trained on each training
seed with the actor following the critic (``demo_q_weight``), then evaluated on the held-out seeds.

With the Q term off (``demo_q_weight = 0``) the reward variants give the same policy
(``bench_reward_reach.py``); with it on they part. This protocol keeps it on and shortens the run
(fewer demonstrations and cloning steps, ``--steps`` env steps instead of the headline's 50 000) so
that three training seeds of every variant fit a session on two cores. ``ours_clone`` is the same
protocol with the Q term off: the reference the variants are compared with. Resumable: a run folder with a
policy.zip and an evaluation JSON that exists are kept. Writes RUN/train, RUN/eval, RUN/meta.json and
RUN/REPORT.md (``invman report RUN``).
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import time
from pathlib import Path

from bench_reward_reach import short_protocol

from invman.atomic import write_json
from invman.config import load_task
from invman.evaluation.methods import evaluate, write_evaluation
from invman.evaluation.report import write_report
from invman.options import parse_seeds
from invman.residual.train import train

VARIANTS = {
    "ours": ("ours", None),
    "two_sided": ("two_sided", None),
    "unbounded": ("unbounded", None),
    "ours_clone": ("ours", 0.0),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--run", default="results/ablation")
    parser.add_argument("--variants", default="ours,two_sided,unbounded,ours_clone")
    parser.add_argument("--train-seeds", default="0:3")
    parser.add_argument("--eval-seeds", default="0:100")
    parser.add_argument("--steps", type=int, default=6000)
    parser.add_argument("--demo-episodes", type=int, default=20)
    parser.add_argument("--pretrain-steps", type=int, default=2000)
    parser.add_argument("--q-weight", type=float, default=1.0, help="demo_q_weight of the variants")
    parser.add_argument("--handoffs", help="a handoffs.pt to reuse (skips making them)")
    parser.add_argument("--no-eval", action="store_true", help="train only")
    args = parser.parse_args()
    base = load_task(args.task)
    run = Path(args.run)
    variants = args.variants.split(",")
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        parser.error(f"--variants {','.join(unknown)}: valid are {sorted(VARIANTS)}")
    train_seeds, eval_seeds = parse_seeds(args.train_seeds), parse_seeds(args.eval_seeds)
    started = time.monotonic()
    for label in variants:
        reward, weight = VARIANTS[label]
        overlay = short_protocol(args.demo_episodes, args.pretrain_steps, args.q_weight if weight is None else weight)
        config = load_task(args.task, overlay=overlay)
        for seed in train_seeds:
            out = run / "train" / f"{label}-seed{seed}"
            if not (out / "policy.zip").is_file():
                print(f"[{time.monotonic() - started:6.0f} s] train {label} seed {seed}", flush=True)
                out.mkdir(parents=True, exist_ok=True)
                if args.handoffs and not (out / "handoffs.pt").is_file():
                    shutil.copy(args.handoffs, out / "handoffs.pt")
                summary = train(config, args.steps, seed, out, reward=reward, progress=False, overlay=overlay)
                print(f"         -> {summary['final_eval']}", flush=True)
            path = run / "eval" / f"{label}-seed{seed}.json"
            if args.no_eval or path.is_file():
                continue
            print(f"[{time.monotonic() - started:6.0f} s] eval {label} seed {seed} on {args.eval_seeds}", flush=True)
            results = evaluate(base, "ours", eval_seeds, policy=str(out / "policy.zip"), progress=False)
            summary = write_evaluation(path, "ours", results)
            print(
                f"         -> {summary['distance_mm_mean']:.2f} mm, {100 * summary['success_at_1cm']:.0f} %, "
                f"fences {100 * summary['fence_violations']:.0f} %",
                flush=True,
            )
    meta = {
        "machine": f"{platform.processor() or platform.machine()}, 2 cores, CPU only",
        "eval_seeds": args.eval_seeds,
        "train_seeds": args.train_seeds,
        "protocol": (
            f"{args.steps} env steps, {args.demo_episodes} demonstrations, {args.pretrain_steps} cloning steps, "
            f"demo_q_weight {args.q_weight} (ours_clone: 0), the rest as task.toml"
        ),
        "commands": [
            f"python bench/bench_ablation.py --task {args.task} --run {run} --train-seeds {args.train_seeds} --eval-seeds {args.eval_seeds} "
            f"--steps {args.steps} --demo-episodes {args.demo_episodes} --pretrain-steps {args.pretrain_steps} "
            f"--q-weight {args.q_weight}"
        ],
    }
    if not args.no_eval:
        write_json(run / "meta.json", meta)
        print(json.dumps(meta, indent=1))
        print(write_report(run).read_text())


if __name__ == "__main__":
    main()
