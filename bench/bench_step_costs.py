"""What one training step costs, side by side in one process: the simulator's step and the learner's threads.

1. ManiSkill's ``env.step``, its controller and physics alone (``_step_action``), and
   ``sim.world.control_step`` (the arm's arithmetic in numpy, ``sim.ee_control``): the same random
   actions from the same reset, alternating blocks; it checks that all three leave the same state.
2. A training step (an env step of the residual over the base, then one SAC gradient step) on one
   thread and on the threads a training alone takes (``residual.train.learner_threads``), alternating
   blocks after ``--fill`` stored transitions.
Each prints the median ms per step over ``--blocks`` blocks of each kind and the ratio.

    python bench/bench_step_costs.py --task stackcube
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np


def _alternating(kinds: dict[str, Callable[[], None]], blocks: int, steps: int) -> dict[str, float]:
    """Median ms per step of each kind, blocks interleaved (ABBA order) so drifts of the machine cancel."""
    times: dict[str, list[float]] = {name: [] for name in kinds}
    names = list(kinds)
    for block in range(blocks):
        for name in names if block % 2 == 0 else reversed(names):
            started = time.perf_counter()
            for _ in range(steps):
                kinds[name]()
            times[name].append((time.perf_counter() - started) / steps * 1000)
    return {name: statistics.median(values) for name, values in times.items()}


def simulator_step(task: str, blocks: int, steps: int) -> None:
    import torch

    from invman.sim.world import World
    from invman.tasks.config import load_task

    world = World(load_task(task))

    def maniskill_controller(action: np.ndarray) -> None:
        """ManiSkill's own controller and physics, the part of a step ``control_step`` hands to ``sim.ee_control``."""
        with torch.no_grad():
            world.unwrapped._step_action(action)

    steppers = {"env.step": world.env.step, "ManiSkill ctrl": maniskill_controller, "control_step": world.step}
    rng = np.random.default_rng(0)
    world.reset(5)
    kinds = {name: (lambda f=f: f(rng.uniform(-0.3, 0.3, 4).astype(np.float32))) for name, f in steppers.items()}
    medians = _alternating(kinds, blocks, steps)
    states = []
    for step in steppers.values():  # the same actions from the same reset
        world.reset(5)
        same = np.random.default_rng(1)
        for _ in range(steps):
            step(same.uniform(-0.3, 0.3, 4).astype(np.float32))
        states.append(world.state())
    world.close()
    equal = all(
        torch.equal(states[0][kind][name], other[kind][name])
        for other in states[1:]
        for kind in states[0]
        for name in states[0][kind]
    )
    print(f"{task}: simulator step, median of {blocks} blocks of {steps} steps each")
    for name, ms in medians.items():
        print(f"  {name:14s} {ms:7.2f} ms   {medians[name] / medians['env.step']:5.2f} of env.step")
    print(f"  the same state after {steps} steps of each: {equal}")


def thread_comparison(task: str, blocks: int, steps: int, fill: int) -> None:
    import torch

    from invman.residual.handoffs import training_pool
    from invman.residual.make import residual_env
    from invman.residual.train import build_model, learner_threads
    from invman.tasks.config import load_task

    config = load_task(task)
    threads = learner_threads()
    handoffs = training_pool(config, "handoff", None, progress=False, workers=threads)
    env = residual_env(config, handoffs)  # the env a training acts in: the residual over the task's base
    with tempfile.TemporaryDirectory() as tmp:
        model = build_model(config.residual, env, 0, Path(tmp) / "tb")
        model._setup_learn(fill + 2 * blocks * steps, None)
        venv = model.env
        obs = venv.reset()

        def env_step() -> None:
            nonlocal obs
            action, _ = model.predict(obs, deterministic=False)
            new_obs, reward, done, infos = venv.step(action)
            model.replay_buffer.add(obs, new_obs, action, reward, done, infos)
            obs = new_obs

        for _ in range(fill):
            env_step()
        model._n_updates = config.residual.critic_warmup  # past the warm-up: the actor's step too

        def training_step(count: int) -> Callable[[], None]:
            def run() -> None:
                torch.set_num_threads(count)
                env_step()
                model.train(1, config.residual.sac.batch_size)

            return run

        shipped = f"{threads} threads"
        medians = _alternating({"1 thread": training_step(1), shipped: training_step(threads)}, blocks, steps)
    env.close()
    print(f"{task}: env step + SAC gradient step, {fill} transitions stored, median of {blocks} blocks of {steps}")
    for name, ms in medians.items():
        print(f"  {name:14s} {ms:7.2f} ms")
    print(f"  ratio          {medians[shipped] / medians['1 thread']:7.2f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--blocks", type=int, default=6)
    parser.add_argument("--steps", type=int, default=200, help="steps per block")
    parser.add_argument("--fill", type=int, default=3000, help="transitions stored before the threads are compared")
    args = parser.parse_args()
    simulator_step(args.task, args.blocks, args.steps)
    thread_comparison(args.task, args.blocks, args.steps, args.fill)


if __name__ == "__main__":
    main()
