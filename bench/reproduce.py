"""Regenerate the paper's tables from scratch: train every learned method on each training seed,
evaluate every method on the held-out seeds, render the figures and write RUN/REPORT.md.

Resumable: a training run whose policy.zip exists and an evaluation whose JSON exists are kept.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from invman.atomic import write_json
from invman.config import load_task
from invman.evaluation.methods import evaluate, write_evaluation
from invman.evaluation.report import write_report
from invman.evaluation.screenshots import screenshots
from invman.residual.train import train
from invman.seeds import parse_seeds

TRAINED = {
    "ours": ("ours", True),
    "rl_only": ("ours", False),
    "two_sided": ("two_sided", True),
    "unbounded": ("unbounded", True),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--run", default="results")
    parser.add_argument("--train-seeds", default="0:3")
    parser.add_argument("--eval-seeds", default="0:100")
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--methods", default="prefix,random,rewind,replan,scripted,ours,rl_only,two_sided,unbounded")
    args = parser.parse_args()
    config = load_task("pushcube")
    run = Path(args.run)
    methods = args.methods.split(",")
    train_seeds, eval_seeds = parse_seeds(args.train_seeds), parse_seeds(args.eval_seeds)
    commands = [
        f"python bench/reproduce.py --run {run} --train-seeds {args.train_seeds} --eval-seeds {args.eval_seeds} --steps {args.steps}"
    ]
    started = time.monotonic()
    for label in methods:
        if label not in TRAINED:
            continue
        reward, prefix = TRAINED[label]
        for seed in train_seeds:
            out = run / "train" / f"{label}-seed{seed}"
            commands.append(
                f"invman train --task pushcube --steps {args.steps} --seed {seed} --out {out} --reward {reward}{'' if prefix else ' --no-prefix'}"
            )
            if (out / "policy.zip").is_file():
                print(f"[{time.monotonic() - started:7.0f} s] keep {out}")
                continue
            print(f"[{time.monotonic() - started:7.0f} s] train {label} seed {seed} ({args.steps} steps)", flush=True)
            summary = train(
                config,
                args.steps,
                seed,
                out,
                reward=reward,
                prefix=prefix,
                progress=True,
                resume=(out / "checkpoint" / "model.zip").is_file(),
            )
            print(f"            -> {summary['final_eval']}", flush=True)
    for label in methods:
        policies = (
            [run / "train" / f"{label}-seed{s}" / "policy.zip" for s in train_seeds] if label in TRAINED else [None]
        )
        for index, policy in enumerate(policies):
            name = f"{label}-seed{train_seeds[index]}" if policy else label
            path = run / "eval" / f"{name}.json"
            method = "ours" if label in ("ours", "two_sided", "unbounded") else label
            commands.append(
                f"invman eval --task pushcube --method {method} --seeds {args.eval_seeds}{f' --policy {policy}' if policy else ''} --out {path}"
            )
            if path.is_file():
                print(f"[{time.monotonic() - started:7.0f} s] keep {path}")
                continue
            print(f"[{time.monotonic() - started:7.0f} s] eval {name} on seeds {args.eval_seeds}", flush=True)
            results = evaluate(config, method, eval_seeds, policy=policy)
            summary = write_evaluation(path, label, results)
            print(f"            -> {summary}", flush=True)
    best = run / "train" / f"ours-seed{train_seeds[0]}" / "policy.zip"
    screenshots(config, eval_seeds[0], run / "figures", policy=best if best.is_file() else None)
    write_json(
        run / "meta.json",
        {
            "machine": "2 CPU cores, 24 GiB, no GPU; ManiSkill3 CPU sim, software Vulkan",
            "eval_seeds": args.eval_seeds,
            "train_seeds": args.train_seeds,
            "steps": args.steps,
            "commands": commands,
            "wall_s": round(time.monotonic() - started, 1),
        },
    )
    report = write_report(run)
    print(report.read_text())


if __name__ == "__main__":
    main()
