"""Where a training's time goes: a short real run, its wall time and env steps per second per phase.

Runs ``invman train`` for ``--steps`` env steps in a temporary folder (the handoff pool made there, or
copied from ``--handoffs``) and prints the phases ``train.json`` records: the handoff pool, the
critic's warm-up (the actor still), SAC proper, and the periodic evaluation inside both (the
learner's time on it: with two or more cores its episodes run in a worker beside the learner, so
``OMP_NUM_THREADS=1`` benches a training that evaluates in its own process).

    python bench/bench_training.py --task pushcube --steps 4000
    python bench/bench_training.py --task pushcube --method sweeps/pushcube.toml:reward_alone

``--method SPEC:LABEL`` trains with the settings of a sweep spec's ``[trained.LABEL]`` (its ``set``
list), so the learner is benched as the sweep configures it. The env steps per second and the
gradient steps per second are printed for SAC proper, with what 20 000 and 200 000 steps would take,
and then ``--collect`` steps of the same learner with its gradient step left out (SB3's loop acting,
stepping and storing only): the rate no learner on this machine can beat, whatever its update costs.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
import time
import tomllib
from pathlib import Path

from invman.residual.train import train
from invman.tasks.config import TaskConfig, load_task
from invman.tasks.overrides import setting_overlay

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--steps", type=int, default=4000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--handoffs", help="a handoffs.pt to reuse (skips making the pool)")
    parser.add_argument("--method", help="SPEC.toml:LABEL, a sweep spec's [trained.LABEL] settings")
    parser.add_argument("--collect", type=int, default=2000, help="env steps collected with no gradient step (0: none)")
    args = parser.parse_args()
    assignments: list[str] = []
    if args.method:
        spec, _, label = args.method.rpartition(":")
        trained = tomllib.loads(Path(spec).read_text())["trained"]
        if label not in trained:
            parser.error(f"--method {args.method}: {spec} has no [trained.{label}]; it has {sorted(trained)}")
        assignments = list(trained[label].get("set", []))
    config = load_task(args.task, overlay=setting_overlay(assignments))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        out.mkdir()
        if args.handoffs:
            shutil.copy(args.handoffs, out / "handoffs.pt")
        summary = train(config, args.steps, args.seed, out, progress=False)
        collecting = _collecting_rate(config, out / "handoffs.pt", args.seed, args.collect) if args.collect else None
    phases = summary["phases"]
    warmup, sac = phases["critic_warmup"], phases["sac"]
    print(f"{args.task}: {summary['steps']} env steps in {summary['wall_s']} s (+ {phases['handoffs_s']} s handoffs)")
    print(f"  handoff pool            {phases['handoffs_s']:>8} s")
    rate = warmup["steps"] / warmup["wall_s"] if warmup["wall_s"] else float("nan")
    print(f"  critic warm-up          {warmup['wall_s']:>8} s  {warmup['steps']:>6} steps  {rate:6.1f} steps/s")
    print(
        f"  SAC (actor and critic)  {sac['wall_s']:>8} s  {sac['steps']:>6} steps  {sac['steps_per_s'] or float('nan'):6.1f} steps/s"
    )
    print(
        f"  periodic evaluation     {phases['periodic_evaluation_s']:>8} s  (the learner's time on it, inside the two above)"
    )
    settings = config.residual
    per_step = sac["wall_s"] / sac["steps"] if sac["steps"] else float("nan")
    updates = settings.sac.gradient_steps / settings.sac.train_freq  # gradient steps per env step, as configured
    print(
        f"  SAC: {1 / per_step:6.1f} env steps/s, {updates / per_step:6.1f} gradient steps/s ({' '.join(assignments) or 'the task as shipped'})"
    )
    for total in (20_000, 200_000):
        minutes = (warmup["wall_s"] + per_step * (total - warmup["steps"])) / 60
        print(
            f"  at this rate {total:,} steps take ~{minutes:.1f} min (critic_warmup {settings.critic_warmup} gradient steps)"
        )
    if collecting is not None:
        print(
            f"  collecting alone (acting, stepping, storing; no gradient step): {collecting:6.1f} env steps/s: "
            f"200,000 steps take >= {200_000 / collecting / 60:.1f} min before any learning"
        )
    if args.method:
        _first_98(args.task, args.method.rpartition(":")[2], warmup, per_step)


def _collecting_rate(config: TaskConfig, handoffs: Path, seed: int, steps: int) -> float:
    """Env steps per second of the learner with no gradient step, in the training's own pool."""
    import torch

    from invman.residual.handoffs import training_handoffs
    from invman.residual.make import residual_env
    from invman.residual.train import acting_threads, build_model, learner_threads

    torch.set_num_threads(acting_threads(learner_threads()))  # the threads the training's learner had
    env = residual_env(config, training_handoffs(config, handoffs, progress=False))
    try:
        model = build_model(config.residual, env, seed, None)
        model.gradient_steps = 0  # SB3's loop then never calls train: what is left is acting, stepping, storing
        started = time.monotonic()
        model.learn(steps)
        return steps / (time.monotonic() - started)
    finally:
        env.close()


def _first_98(task: str, label: str, warmup: dict, per_step: float) -> None:
    """The minutes to the first >= 98 % periodic evaluation: the committed runs of ``label`` on ``task``
    (their steps, and their wall time where they ran), and those steps at the rate just measured."""
    runs = sorted((ROOT / "results").glob(f"**/train/{label}-seed*/curve.json"))
    runs = [r for r in runs if (r.parent / "train.json").is_file() and _task_of(r.parent) == task]
    if not runs:
        print(f"  no committed {label} run of {task} under results/: no minutes to 98 % to compare")
    for curve_file in runs:
        curve = json.loads(curve_file.read_text())
        first = next((point for point in curve if point["success"] >= 0.98), None)
        if first is None:
            print(f"  {curve_file.parent.relative_to(ROOT)}: never >= 98 % in {curve[-1]['steps']:,} steps")
            continue
        here = (warmup["wall_s"] + per_step * max(0, first["steps"] - warmup["steps"])) / 60
        print(
            f"  {curve_file.parent.relative_to(ROOT)}: first >= 98 % periodic evaluation at {first['steps']:,} steps, "
            f"{first['wall_s'] / 60:.1f} min as it ran, ~{here:.1f} min at this rate"
        )


def _task_of(run: Path) -> str | None:
    return json.loads((run / "train.json").read_text()).get("task")


if __name__ == "__main__":
    main()
