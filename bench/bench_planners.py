"""Every available planner on the generated PushCube problem and the classic benchmarks: plan, time."""

from __future__ import annotations

import statistics
import time
from pathlib import Path

from invman.planners.registry import get_planner, list_planners

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = [
    ("pushcube", ROOT / "domains/pushcube/generated/domain.pddl", ROOT / "domains/pushcube/generated/problem.pddl"),
    (
        "blocksworld-negative",
        ROOT / "tests/fixtures/pddl/blocksworld-domain.pddl",
        ROOT / "tests/fixtures/pddl/blocksworld-negative.pddl",
    ),
    ("gripper-3", ROOT / "tests/fixtures/pddl/gripper-domain.pddl", ROOT / "tests/fixtures/pddl/gripper-3balls.pddl"),
    ("hanoi-3", ROOT / "tests/fixtures/pddl/hanoi-domain.pddl", ROOT / "tests/fixtures/pddl/hanoi-3.pddl"),
]


def main() -> None:
    names = [str(r["name"]) for r in list_planners() if r["available"] and not str(r["name"]).startswith("cmd:")]
    print(f"{'problem':22s} {'planner':22s} {'len':>4s} {'median s':>9s}  plan")
    for label, domain, problem in PROBLEMS:
        for name in names:
            times, result = [], None
            try:
                for _ in range(3):
                    started = time.monotonic()
                    result = get_planner(name).solve(domain, problem, timeout_s=30)
                    times.append(time.monotonic() - started)
            except Exception as exc:  # report and go on: one planner's failure is a result
                print(f"{label:22s} {name:22s}  failed: {exc}")
                continue
            assert result is not None
            shown = " ".join(result.plan) if label == "pushcube" else f"{len(result.plan)} steps"
            print(f"{label:22s} {name:22s} {len(result.plan):4d} {statistics.median(times):9.3f}  {shown}")


if __name__ == "__main__":
    main()
