"""What the symbolic layer costs: per episode (emit, plan + validation) beside the physics, and the
fixed cost of one ``invman plan`` call beside pyperplan's own command line.

Per episode: ``--episodes`` prefix episodes of the task, each timed by stage (scene reset, forward
skill, emit, plan with both validations, plan execution). Fixed cost: ``--calls`` runs of each
command line, wall time, medians.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def per_episode(task: str, episodes: int) -> None:
    from invman.pddl.emit import emit, load_bindings
    from invman.pipeline import forward_operator, inverse_planning_task, target_for
    from invman.planners.registry import get_planner
    from invman.sim.executor import execute_plan
    from invman.sim.forward import run_forward
    from invman.sim.primitives import Primitives
    from invman.sim.world import World
    from invman.tasks.config import load_task

    config = load_task(task)
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    planner = get_planner("bfs")
    world = World(config)
    seconds: dict[str, list[float]] = defaultdict(list)
    try:
        for seed in range(episodes):
            clock = time.monotonic()

            def lap(stage: str) -> None:
                nonlocal clock
                now = time.monotonic()
                seconds[stage].append(now - clock)
                clock = now

            world.reset(seed)
            lap("physics: reset")
            primitives = Primitives(world)
            run_forward(primitives, config)
            after = world.scene()
            lap("physics: forward skill")
            with tempfile.TemporaryDirectory() as tmp:
                pddl = inverse_planning_task(config, extraction, target, after)
                files = emit(pddl, after, tmp)
                lap("symbolic: emit")
                plan = planner.solve(files["domain"], files["problem"])
                bindings = load_bindings(files["bindings"])
                lap("symbolic: plan + validate")
            execute_plan(list(plan.plan), bindings, primitives)
            primitives.upright()
            lap("physics: execute plan")
    finally:
        world.close()
    print(f"per episode, {task}, {episodes} episodes (the first, which imports, left out), median s:")
    symbolic = physics = 0.0
    for stage, values in seconds.items():
        median = statistics.median(values[1:] or values)
        symbolic += median if stage.startswith("symbolic") else 0.0
        physics += median if stage.startswith("physics") else 0.0
        print(f"  {stage:28s} {median:7.3f}")
    print(f"  {'symbolic total':28s} {symbolic:7.3f}\n  {'physics total':28s} {physics:7.3f}")


def fixed_cost(calls: int) -> None:
    gripper = ROOT / "tests/fixtures/ipc/gripper"
    domain, problem = str(gripper / "domain.pddl"), str(gripper / "task01.pddl")
    bin_dir = Path(sys.executable).parent
    commands = {
        "invman plan --planner bfs": [str(bin_dir / "invman"), "plan", domain, problem, "--planner", "bfs"],
        "invman plan --planner pyperplan": [str(bin_dir / "invman"), "plan", domain, problem, "--planner", "pyperplan"],
        "pyperplan (its own CLI)": [str(bin_dir / "pyperplan"), domain, problem],
    }
    print(f"fixed cost, gripper task01, {calls} calls each, median wall s:")
    medians = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, argv in commands.items():
            walls = []
            for _ in range(calls):
                started = time.monotonic()
                subprocess.run(argv, cwd=tmp, capture_output=True, check=True)
                walls.append(time.monotonic() - started)
            medians[label] = statistics.median(walls)
            print(f"  {label:34s} {medians[label]:6.2f}")
    walls = []
    for _ in range(calls):  # the second validator's price: unified-planning's engines import scipy.stats
        started = time.monotonic()
        subprocess.run([sys.executable, "-c", "import unified_planning.shortcuts"], check=True)
        walls.append(time.monotonic() - started)
    medians["import unified_planning"] = statistics.median(walls)
    print(f"  {'python -c import unified_planning':34s} {medians['import unified_planning']:6.2f}")
    base = medians["pyperplan (its own CLI)"]
    print(f"  ratio invman bfs / pyperplan CLI: {medians['invman plan --planner bfs'] / base:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--task", default="pushcube")
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--calls", type=int, default=5)
    args = parser.parse_args()
    fixed_cost(args.calls)
    per_episode(args.task, args.episodes)


if __name__ == "__main__":
    main()
