"""Every planner on a suite of domain/problem pairs: solved, valid, plan length, optimal length, wall time.

``--suite DIR`` takes a folder of domain folders, each with ``domain.pddl`` and ``task*.pddl`` (as
``tests/fixtures/ipc``); ``--task T`` takes the task's generated inverse problem
(``domains/T/generated``, e.g. StackPyramid's four-step unstacking). Each planner runs as ``invman plan`` does (in-process, ``--timeout``), and,
for comparison, pyperplan's own command line runs on the same files. The optimal length is breadth-first
search's (``bfs``, shortest plans). First it prints the front end's fixed cost: ``invman plan`` as a
fresh process, end to end, with bfs and with pyperplan, beside pyperplan's own command line on the same
small problem (gripper task01; medians of ``--repeat-fixed`` calls, side by side in one run).

Then the parity table (``--parity``, on by default with the suite): per problem, pyperplan's own
breadth-first search as a process (``pyperplan -s bfs``: its expansions and wall time) beside
``invman plan --planner bfs`` as a process (wall time, start-up included; its expansions counted
in-process on the same relevant task), the plan lengths, and ``invman plan --planner pyperplan``'s
wall time; at the end the median ratios of invman's wall time to the command line's and whether bfs
met parity (every problem pyperplan's bfs solves in 60 s solved, same length, at most 2x the
expansions and 2x the wall time). A wall time is the median of ``--repeat-parity`` rounds where
pyperplan takes under a second.
"""

from __future__ import annotations

import argparse
import compileall
import json
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from invman.errors import InvmanError
from invman.pddl.reader import read_files
from invman.planners.bfs import breadth_first_search
from invman.planners.grounded import ground, unreachable_goals
from invman.planners.registry import get_planner, list_planners
from invman.planners.relevance import relevant_part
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


def _timed(command: list[str], cwd: Path, timeout: float) -> tuple[float, str | None]:
    """Wall time and output of one fresh process (None: it ran past ``timeout`` or failed)."""
    started = time.monotonic()
    try:
        done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return timeout, None
    return time.monotonic() - started, (done.stdout + done.stderr) if done.returncode == 0 else None


def _bfs_expansions(domain: Path, problem: Path, timeout: float) -> int | None:
    """The states invman's bfs expands on the task ``invman plan`` gives it (its relevant part)."""
    task, _ = read_files(domain, problem)
    grounded = ground(task)
    unreachable = unreachable_goals(task, grounded)
    reachable = grounded.with_goal(tuple(g for g in task.goal if g not in unreachable))
    stats: dict[str, int] = {}
    try:
        breadth_first_search(relevant_part(reachable), timeout_s=timeout, stats=stats)
    except InvmanError:
        return None
    return stats.get("expanded", 0)


def parity(pairs: list[tuple[str, Path, Path]], timeout: float, repeat: int = 1) -> int:
    """The parity table of invman's bfs with pyperplan's own; returns the problems that miss parity.
    Each wall time is the median of ``repeat`` rounds (the three commands in turn) where pyperplan's
    first takes under a second: there start-up is all there is, and one call is noise."""
    bin_dir = Path(sys.executable).parent
    header = f"{'problem':22s} {'pp exp':>8s} {'bfs exp':>8s} {'x':>5s} {'pp len':>6s} {'bfs len':>7s}"
    print(f"{header} {'pp wall':>8s} {'bfs wall':>8s} {'x':>5s} {'pyperplan':>9s} {'x':>5s}")
    bfs_ratios, pyperplan_ratios, misses = [], [], 0
    for label, domain, problem in pairs:
        with tempfile.TemporaryDirectory() as tmp:
            shutil.copy(domain, Path(tmp) / "domain.pddl")
            shutil.copy(problem, Path(tmp) / "problem.pddl")
            files = ["domain.pddl", "problem.pddl"]
            command = [str(bin_dir / "invman"), "plan", *files, "--json", "--timeout", str(timeout)]
            pp_walls, bfs_walls, pyp_walls = [], [], []
            for round_ in range(repeat):
                pp_wall, pp_out = _timed([str(bin_dir / "pyperplan"), "-s", "bfs", *files], Path(tmp), timeout)
                bfs_wall, bfs_out = _timed([*command, "--planner", "bfs"], Path(tmp), timeout + 5)
                pyp_wall, pyp_out = _timed([*command, "--planner", "pyperplan"], Path(tmp), timeout + 5)
                pp_walls.append(pp_wall)
                bfs_walls.append(bfs_wall)
                pyp_walls.append(pyp_wall)
                if round_ == 0 and pp_wall >= 1.0:
                    break
            pp_wall, bfs_wall, pyp_wall = (statistics.median(w) for w in (pp_walls, bfs_walls, pyp_walls))
            solved = pp_out is not None and "Plan length:" in pp_out
            pp_exp = int(m.group(1)) if pp_out and (m := re.search(r"(\d+) Nodes expanded", pp_out)) else None
            pp_len = int(m.group(1)) if pp_out and (m := re.search(r"Plan length: (\d+)", pp_out)) else None
        bfs_len = len(json.loads(bfs_out)["plan"]) if bfs_out else None
        bfs_exp = _bfs_expansions(domain, problem, timeout) if bfs_out else None
        if solved:
            bfs_ratios.append(bfs_wall / pp_wall)
            if pyp_out:
                pyperplan_ratios.append(pyp_wall / pp_wall)
        exp_ratio = bfs_exp / pp_exp if bfs_exp is not None and pp_exp else float("nan")
        missed = solved and (
            bfs_len != pp_len or bfs_exp is None or bfs_exp > 2 * (pp_exp or 0) or bfs_wall > 2 * pp_wall
        )
        misses += bool(missed)
        print(
            f"{label:22s} {pp_exp if pp_exp is not None else '-':>8} {bfs_exp if bfs_exp is not None else '-':>8} "
            f"{exp_ratio:5.2f} {pp_len if pp_len is not None else '-':>6} {bfs_len if bfs_len is not None else '-':>7} "
            f"{pp_wall:8.2f} {bfs_wall:8.2f} {bfs_wall / pp_wall:5.2f} {pyp_wall:9.2f} {pyp_wall / pp_wall:5.2f}"
            f"{'  MISSES PARITY' if missed else ''}"
        )
    for name, ratios in (("bfs", bfs_ratios), ("pyperplan", pyperplan_ratios)):
        if ratios:
            print(
                f"invman plan --planner {name}: median {statistics.median(ratios):.2f} x pyperplan's command line "
                f"(worst {max(ratios):.2f} x, {len(ratios)} problems it solves)"
            )
    print(f"problems where bfs misses parity with pyperplan -s bfs: {misses}")
    return misses


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--suite", default=str(ROOT / "tests/fixtures/ipc"))
    parser.add_argument("--task", help="a task name or folder: its generated/domain.pddl and problem.pddl instead")
    parser.add_argument("--planners", help="comma-separated (default: every available one but cmd:)")
    parser.add_argument("--timeout", type=float, default=60.0)
    parser.add_argument("--repeat", type=int, default=1, help="median over this many calls")
    parser.add_argument("--repeat-fixed", type=int, default=5, help="fresh processes timed for the fixed cost")
    parser.add_argument("--repeat-parity", type=int, default=5, help="rounds per parity problem under 1 s")
    parser.add_argument("--fixed-only", action="store_true", help="print the fixed cost and stop")
    parser.add_argument("--parity-only", action="store_true", help="print the fixed cost and the parity table")
    args = parser.parse_args()
    # an installed invman's modules are byte-compiled, as pip compiles pyperplan's: so are these
    # (where PYTHONDONTWRITEBYTECODE is set, each fresh process would compile them again)
    compileall.compile_dir(ROOT / "invman", quiet=1)
    compileall.compile_dir(ROOT / "grounding", quiet=1)
    gripper = ROOT / "tests/fixtures/ipc/gripper"
    fixed_cost(gripper / "domain.pddl", gripper / "task01.pddl", args.repeat_fixed)
    if args.fixed_only:
        return
    if not args.task:
        parity(_pairs(Path(args.suite)), args.timeout, args.repeat_parity)
        if args.parity_only:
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
