"""Regenerate every row of the report from scratch: train every learned method on each training seed,
evaluate every method on the held-out seeds, render the figures and write RUN/REPORT.md.

A trained method is a reward, a start (after the symbolic prefix, or after the forward skill alone for
RL only) and a settings overlay; ``ours_clone`` and ``rl_only_clone`` are the overlay
``demo_q_weight = 0`` (the actor only clones), never an edit of task.toml. Resumable: a training run
whose policy.zip exists and an evaluation whose JSON exists are kept; a run with a checkpoint resumes.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from invman.atomic import write_json
from invman.config import load_task
from invman.evaluation.figures import learning_curve_png
from invman.evaluation.methods import METHODS, evaluate, write_evaluation
from invman.evaluation.report import write_report
from invman.evaluation.screenshots import screenshots
from invman.options import parse_seeds
from invman.residual.checkpoint import has_checkpoint
from invman.residual.train import train

CLONING_ONLY = {"residual": {"demo_q_weight": 0.0}}
# label -> (reward, starts after the prefix, settings overlay)
TRAINED: dict[str, tuple[str, bool, dict[str, Any]]] = {
    "ours": ("ours", True, {}),
    "ours_clone": ("ours", True, CLONING_ONLY),
    "two_sided": ("two_sided", True, {}),
    "unbounded": ("unbounded", True, {}),
    "rl_only": ("ours", False, {}),
    "rl_only_clone": ("ours", False, CLONING_ONLY),
}
UNTRAINED = [name for name, method in METHODS.items() if not method.needs_policy]


def _set_flags(overlay: dict[str, Any]) -> str:
    return "".join(f" --set {key}={value}" for key, value in overlay.get("residual", {}).items())


def _train_all(args: argparse.Namespace, run: Path, labels: list[str], commands: list[str], started: float) -> None:
    for label in labels:
        reward, prefix, overlay = TRAINED[label]
        config = load_task(args.task, overlay=overlay)
        for seed in parse_seeds(args.train_seeds):
            out = run / "train" / f"{label}-seed{seed}"
            commands.append(
                f"invman train --task {args.task} --steps {args.steps} --seed {seed} --out {out} --reward {reward}"
                f"{'' if prefix else ' --no-prefix'}{_set_flags(overlay)}"
            )
            if (out / "policy.zip").is_file():
                print(f"[{time.monotonic() - started:7.0f} s] keep {out}")
                continue
            print(f"[{time.monotonic() - started:7.0f} s] train {label} seed {seed} ({args.steps} steps)", flush=True)
            resume = has_checkpoint(out / "checkpoint")
            summary = train(config, args.steps, seed, out, reward, resume, True, prefix, overlay)
            learning_curve_png({label: summary["curve"]}, out / "learning_curve.png")
            print(f"            -> {summary['final_eval']}", flush=True)


def _evaluate_all(args: argparse.Namespace, run: Path, labels: list[str], commands: list[str], started: float) -> None:
    config = load_task(args.task)
    seeds = parse_seeds(args.eval_seeds)
    for label in labels:
        if label in TRAINED:
            method = "ours" if TRAINED[label][1] else "rl_only"
            jobs = [
                (f"{label}-seed{s}", run / "train" / f"{label}-seed{s}" / "policy.zip")
                for s in parse_seeds(args.train_seeds)
            ]
        else:
            method, jobs = label, [(label, None)]
        for name, policy in jobs:
            path = run / "eval" / f"{name}.json"
            commands.append(
                f"invman eval --task {args.task} --method {method} --seeds {args.eval_seeds}"
                f"{f' --policy {policy}' if policy else ''} --out {path}"
            )
            if path.is_file():
                print(f"[{time.monotonic() - started:7.0f} s] keep {path}")
                continue
            print(f"[{time.monotonic() - started:7.0f} s] eval {name} on seeds {args.eval_seeds}", flush=True)
            summary = write_evaluation(path, method, evaluate(config, method, seeds, policy=policy))
            print(f"            -> {summary}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--run", default="results")
    parser.add_argument("--train-seeds", default="0:3")
    parser.add_argument("--eval-seeds", default="0:100")
    parser.add_argument("--steps", type=int, default=50_000)
    parser.add_argument("--methods", default=",".join([*UNTRAINED, *TRAINED]))
    args = parser.parse_args()
    labels = args.methods.split(",")
    unknown = sorted(set(labels) - set(UNTRAINED) - set(TRAINED))
    if unknown:
        parser.error(f"--methods {','.join(unknown)}: valid are {[*UNTRAINED, *TRAINED]}")
    run = Path(args.run)
    commands = [
        f"python bench/reproduce.py --task {args.task} --run {run} --train-seeds {args.train_seeds} "
        f"--eval-seeds {args.eval_seeds} --steps {args.steps} --methods {args.methods}"
    ]
    started = time.monotonic()
    _train_all(args, run, [label for label in labels if label in TRAINED], commands, started)
    _evaluate_all(args, run, labels, commands, started)
    shipped = load_task(args.task).directory / "policy.zip"
    screenshots(
        load_task(args.task),
        parse_seeds(args.eval_seeds)[0],
        run / "figures",
        policy=shipped if shipped.is_file() else None,
    )
    meta = {
        "machine": "2 CPU cores, no GPU; ManiSkill3 CPU sim, software Vulkan",
        "task": args.task,
        "eval_seeds": args.eval_seeds,
        "train_seeds": args.train_seeds,
        "steps": args.steps,
        "commands": commands,
        "wall_s": round(time.monotonic() - started, 1),
    }
    write_json(run / "meta.json", meta)
    print(json.dumps(meta, indent=1))
    print(write_report(run).read_text())


if __name__ == "__main__":
    main()
