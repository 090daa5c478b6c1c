"""Scaling out on Ray: held-out episodes and short trainings with 1 and 2 workers, side by side.

Prints Ray's start-up separately, the wall time of the work with each worker count and their ratio,
and checks that the episode results are identical. The sweep part trains ``--trainings`` short runs
(the critic's warm-up shortened by an overlay) with 1 and then 2 workers, in fresh folders.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path


def _episodes(results):
    return [{k: v for k, v in r.__dict__.items() if k != "wall_s"} for r in results]


def episodes(task: str, count: int) -> None:
    import ray

    from invman.evaluation.distributed import evaluate_distributed, start_ray
    from invman.evaluation.methods import evaluate
    from invman.tasks.config import load_task

    config = load_task(task)
    seeds = range(count)
    started = time.monotonic()
    serial = evaluate(config, "prefix", seeds, progress=False)
    serial_wall = time.monotonic() - started
    started = time.monotonic()
    start_ray(2, None)
    startup = time.monotonic() - started
    started = time.monotonic()
    spread = evaluate_distributed(str(config.directory), "prefix", seeds, None, "bfs", 2, progress=False)
    spread_wall = time.monotonic() - started
    ray.shutdown()
    print(f"{count} held-out episodes (prefix), {task}:")
    print(f"  --workers 1             {serial_wall:7.1f} s")
    print(f"  Ray start-up            {startup:7.1f} s (once per process)")
    print(f"  --workers 2             {spread_wall:7.1f} s (workers start their simulators inside this)")
    print(
        f"  speed-up                {serial_wall / spread_wall:7.2f}x; with start-up {serial_wall / (spread_wall + startup):.2f}x"
    )
    print(f"  identical episodes      {_episodes(serial) == _episodes(spread)}")


def sweep(task: str, trainings: int, steps: int) -> None:
    import ray

    from invman.evaluation.sweep import read_spec, run_sweep

    small = '["critic_warmup=500", "eval_episodes=5", "eval_every=1000", "handoff_pool=8", "choice_episodes=5"]'
    walls = {}
    for workers in (1, 2):
        with tempfile.TemporaryDirectory() as tmp:
            spec_path = Path(tmp) / "spec.toml"
            spec_path.write_text(
                f'run = "{tmp}/run"\ntasks = ["{task}"]\nsteps = {steps}\ntrain_seeds = "0:{trainings}"\n'
                f'eval_seeds = "0:1"\nscreenshots = false\n[trained.ours]\nset = {small}\n'
            )
            spec = read_spec(spec_path)
            started = time.monotonic()
            run_sweep(spec, workers, None, log=lambda line: None)
            walls[workers] = time.monotonic() - started
            if ray.is_initialized():
                ray.shutdown()
    print(f"sweep: {trainings} trainings of {steps} steps (+ one 1-episode evaluation each), {task}:")
    print(f"  --workers 1             {walls[1]:7.1f} s")
    print(f"  --workers 2             {walls[2]:7.1f} s (Ray start-up included)")
    print(f"  speed-up                {walls[1] / walls[2]:7.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--trainings", type=int, default=4)
    parser.add_argument("--steps", type=int, default=1500)
    args = parser.parse_args()
    episodes(args.task, args.episodes)
    sweep(args.task, args.trainings, args.steps)


if __name__ == "__main__":
    main()
