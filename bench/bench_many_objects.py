"""``invman plan`` on a problem with many objects: reading, and whether ``--timeout`` holds end to end.

One action over one typed parameter, N objects, a goal two steps away: blind bfs must expand a state
of N successors of N facts each (and runs out of the timeout), pyperplan's greedy search finds it.
Prints each call's wall time against its ``--timeout`` (fresh processes, side by side in one run).

    python bench/bench_many_objects.py --objects 20000 --timeout 5
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from invman.pddl.reader import read_files


def write_problem(folder: Path, n: int) -> tuple[Path, Path]:
    domain, problem = folder / "domain.pddl", folder / "problem.pddl"
    domain.write_text(
        "(define (domain many) (:requirements :strips :typing) (:types obj)\n"
        " (:predicates (free ?x - obj) (held ?x - obj))\n"
        " (:action take :parameters (?x - obj) :precondition (free ?x) :effect (and (held ?x) (not (free ?x)))))\n"
    )
    objects = " ".join(f"o{i}" for i in range(n))
    init = " ".join(f"(free o{i})" for i in range(n))
    problem.write_text(
        f"(define (problem p) (:domain many) (:objects {objects} - obj) (:init {init}) (:goal (and (held o1) (held o2))))\n"
    )
    return domain, problem


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--objects", type=int, default=20_000)
    parser.add_argument("--timeout", type=float, default=5.0)
    args = parser.parse_args()
    invman = str(Path(sys.executable).with_name("invman"))
    with tempfile.TemporaryDirectory() as folder:
        domain, problem = write_problem(Path(folder), args.objects)
        started = time.monotonic()
        read_files(domain, problem)
        print(f"{args.objects} objects: reading {time.monotonic() - started:.2f} s")
        for planner in ("bfs", "pyperplan:gbf"):
            started = time.monotonic()
            done = subprocess.run(
                [invman, "plan", str(domain), str(problem), "--planner", planner, "--timeout", str(args.timeout)],
                capture_output=True,
                text=True,
                check=False,
            )
            wall = time.monotonic() - started
            outcome = done.stderr.strip().splitlines()[-1][:90] if done.returncode else "solved"
            print(f"  {planner:14s} --timeout {args.timeout:g}: {wall:6.2f} s, rc {done.returncode}, {outcome}")


if __name__ == "__main__":
    main()
