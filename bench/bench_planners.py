"""Every planner on a suite of domain/problem pairs: solved, valid, plan length, optimal length, wall time.

``--suite DIR`` takes a folder of domain folders, each with ``domain.pddl`` and ``task*.pddl`` (as
``tests/fixtures/ipc``); ``--task T`` takes the task's generated inverse problem
(``domains/T/generated``, e.g. StackPyramid's four-step unstacking). Each planner runs as ``invman plan`` does (in-process, ``--timeout``), and,
for comparison, pyperplan's own command line runs on the same files. The optimal length is breadth-first
search's (``bfs``, shortest plans). First it prints the front end's fixed cost: ``invman plan`` as a
fresh process, end to end, with bfs and with pyperplan, beside pyperplan's own command line on the same
small problem (gripper task01; medians of ``--repeat-fixed`` calls, side by side in one run).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from invman.errors import InvmanError
from invman.planners.registry import get_planner, list_planners
from invman.tasks.config import load_task

ROOT = Path(__file__).resolve().parent.parent
OPTIMAL = {"bfs", "pyperplan", "up:fast-downward-opt"}  # planners whose plans must be shortest


def _pairs(suite: Path) -> list[tuple[str, Path, Path]]:
    pairs = []
    for folder in sorted(p for p in suite.iterdir() if (p / "domain.pddl").is_file()):
        for problem in sorted(folder.glob("task*.pddl")):
            pairs.append((f"{folder.name}/{problem.stem}", folder / "domain.pddl", problem))
    return pairs


def _pyperplan_cli(domain: Path, problem: Path, timeout: float) -> tuple[float, int | None]:
    """Wall time and plan length of pyperplan's own command line (breadth-first search)."""
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copy(domain, Path(tmp) / "domain.pddl")
        shutil.copy(problem, Path(tmp) / "problem.pddl")
        started = time.monotonic()
        try:
            subprocess.run(
                [Path(sys.executable).parent / "pyperplan", "domain.pddl", "problem.pddl"],
                cwd=tmp,
                capture_output=True,
                timeout=timeout,
            )
        except subprocess.TimeoutExpired:
            return timeout, None
        wall = time.monotonic() - started
        solution = Path(tmp) / "problem.pddl.soln"
        return wall, (len(solution.read_text().split("\n")) - 1 if solution.is_file() else None)


def _median_wall(command: list[str], cwd: Path, repeat: int) -> float:
    walls = []
    for _ in range(repeat):
        started = time.monotonic()
        subprocess.run(command, cwd=cwd, capture_output=True, check=False)
        walls.append(time.monotonic() - started)
    return statistics.median(walls)


def fixed_cost(domain: Path, problem: Path, repeat: int) -> None:
    """``invman plan`` end to end (a fresh process each call) against pyperplan's command line."""
    bin_dir = Path(sys.executable).parent
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copy(domain, Path(tmp) / "domain.pddl")
        shutil.copy(problem, Path(tmp) / "problem.pddl")
        files = ["domain.pddl", "problem.pddl"]
        cli = _median_wall([str(bin_dir / "pyperplan"), *files], Path(tmp), repeat)
        print(f"fixed cost on {problem.parent.name}/{problem.stem}, median of {repeat} fresh processes:")
        print(f"  pyperplan's command line      {cli:6.3f} s")
        for planner in ("bfs", "pyperplan"):
            wall = _median_wall([str(bin_dir / "invman"), "plan", *files, "--planner", planner], Path(tmp), repeat)
            print(f"  invman plan --planner {planner:9s} {wall:6.3f} s  ({wall / cli:4.1f} x the command line)")
        for listing in ("planners", "tasks"):
            wall = _median_wall([str(bin_dir / "invman"), listing], Path(tmp), repeat)
            print(f"  invman {listing:26s} {wall:6.3f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--suite", default=str(ROOT / "tests/fixtures/ipc"))
    parser.add_argument("--task", help="a task name or folder: its generated/domain.pddl and problem.pddl instead")
    parser.add_argument("--planners", help="comma-separated (default: every available one but cmd:)")
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=1, help="median over this many calls")
    parser.add_argument("--repeat-fixed", type=int, default=5, help="fresh processes timed for the fixed cost")
    parser.add_argument("--fixed-only", action="store_true", help="print the fixed cost and stop")
    args = parser.parse_args()
    gripper = ROOT / "tests/fixtures/ipc/gripper"
    fixed_cost(gripper / "domain.pddl", gripper / "task01.pddl", args.repeat_fixed)
    if args.fixed_only:
        return
    names = (
        args.planners.split(",")
        if args.planners
        else [str(r["name"]) for r in list_planners() if r["available"] and not str(r["name"]).startswith("cmd:")]
    )
    print(f"{'problem':24s} {'planner':22s} {'status':10s} {'valid':5s} {'len':>4s} {'opt':>4s} {'wall s':>8s}")
    failures = 0
    if args.task:
        generated = load_task(args.task).directory / "generated"
        pairs = [(args.task, generated / "domain.pddl", generated / "problem.pddl")]
    else:
        pairs = _pairs(Path(args.suite))
    for label, domain, problem in pairs:
        cli_wall, cli_length = _pyperplan_cli(domain, problem, args.timeout)
        print(
            f"{label:24s} {'pyperplan CLI':22s} {'solved' if cli_length is not None else 'no plan':10s} "
            f"{'':5s} {cli_length if cli_length is not None else '-':>4} {'':>4s} {cli_wall:8.2f}"
        )
        optimal = None
        for name in names:
            times, result, error = [], None, ""
            for _ in range(args.repeat):
                started = time.monotonic()
                try:
                    result = get_planner(name).solve(domain, problem, timeout_s=args.timeout)
                except InvmanError as exc:
                    error = str(exc)
                times.append(time.monotonic() - started)
            wall = statistics.median(times)
            if result is None:
                print(f"{label:24s} {name:22s} {'failed':10s} {'':5s} {'-':>4s} {'':>4s} {wall:8.2f}  {error[:90]}")
                failures += 1
                continue
            length = len(result.plan)
            if name == "bfs" and result.status.value == "solved":
                optimal = length
            valid = "yes" if result.validated_by else "-"
            opt_cell = str(optimal) if optimal is not None else "-"
            flag = ""
            if name in OPTIMAL and optimal is not None and length != optimal:
                flag = "  NOT OPTIMAL"
                failures += 1
            print(
                f"{label:24s} {name:22s} {result.status.value:10s} {valid:5s} {length:4d} {opt_cell:>4s} {wall:8.2f}{flag}"
            )
    print(f"failures (errors or non-optimal plans from optimal planners): {failures}")


if __name__ == "__main__":
    main()
