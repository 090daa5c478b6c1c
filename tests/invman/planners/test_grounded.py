"""Grounding by relaxed reachability: the same reachable actions as instantiating everything, a fraction
of the work, and a deadline that holds."""

from __future__ import annotations

import itertools
import time

import pytest

from invman.errors import PlannerError
from invman.pddl.reader import read_task
from invman.planners.grounded import ground, unreachable_goals
from tests.conftest import FIXTURES, PDDL


def _naive_reachable_actions(task) -> set[str]:
    """Every typed instantiation, then relaxed reachability from the initial state: the definition."""
    candidates = []
    for op in task.operators:
        for args in itertools.product(*(task.objects_of(t) for _, t in op.parameters)):
            binding = dict(zip((v for v, _ in op.parameters), args, strict=True))
            equal = [a.substitute(binding) for a in op.pre if a.predicate == "="]
            unequal = [a.substitute(binding) for a in op.pre_negative if a.predicate == "="]
            if any(a.args[0] != a.args[1] for a in equal) or any(a.args[0] == a.args[1] for a in unequal):
                continue
            pre = {a.substitute(binding) for a in op.pre if a.predicate != "="}
            add = {a.substitute(binding) for a in op.add}
            candidates.append(("(" + " ".join((op.name, *args)) + ")", pre, add))
    reached, names, changed = set(task.init), set(), True
    while changed:
        changed = False
        for name, pre, add in candidates:
            if name not in names and pre <= reached:
                names.add(name)
                reached |= add
                changed = True
    return names


@pytest.mark.parametrize(
    ("domain", "problem"),
    [
        (FIXTURES / "ipc" / "gripper" / "domain.pddl", FIXTURES / "ipc" / "gripper" / "task01.pddl"),
        (FIXTURES / "ipc" / "logistics" / "domain.pddl", FIXTURES / "ipc" / "logistics" / "task01.pddl"),
        (FIXTURES / "features" / "equality-domain.pddl", FIXTURES / "features" / "equality-problem.pddl"),
        (PDDL / "blocksworld-domain.pddl", PDDL / "blocksworld-negative.pddl"),
    ],
    ids=["gripper", "logistics", "equality", "blocks-negative"],
)
def test_relaxed_reachability_finds_exactly_the_reachable_actions(domain, problem):
    task = read_task(domain, problem)
    grounded = ground(task)
    names = {a.name for a in grounded.actions}
    static = {n for n, _ in task.predicates} - {a.predicate for op in task.operators for a in op.add | op.delete}
    naive = _naive_reachable_actions(task)
    # static negative preconditions are decided while grounding; the naive fixpoint ignores them
    blocked = {
        name
        for name in naive
        for op in task.operators
        if name.startswith(f"({op.name} ") or name == f"({op.name})"
        if any(a.predicate in static for a in op.pre_negative)
    }
    assert names <= naive and naive - names <= blocked
    assert len(names) == len(set(names))


def test_unreachable_goals_are_found(tmp_path):
    task = read_task(PDDL / "grid-domain.pddl", PDDL / "grid-unreachable.pddl")
    assert unreachable_goals(task, ground(task))


def test_freecell_grounds_fast_and_the_deadline_holds():
    task = read_task(FIXTURES / "ipc" / "freecell" / "domain.pddl", FIXTURES / "ipc" / "freecell" / "task02.pddl")
    started = time.monotonic()
    grounded = ground(task)
    assert time.monotonic() - started < 20 and grounded.actions
    with pytest.raises(PlannerError, match="--timeout"):
        ground(task, deadline=time.monotonic() - 1)


def test_the_plan_of_a_task_with_equally_short_plans_does_not_change_with_the_hash_seed():
    import os
    import subprocess
    import sys

    # StackPyramid's cubeC can come off the pair as (cubeA, cubeB) or (cubeB, cubeA): two shortest plans
    script = (
        "from invman.tasks.config import load_task; from invman.planners.registry import get_planner; "
        "d = load_task('stackpyramid').directory / 'generated'; "
        "print(get_planner('bfs').solve(d / 'domain.pddl', d / 'problem.pddl').plan)"
    )
    plans = {
        subprocess.run(
            [sys.executable, "-c", script],
            env={**os.environ, "PYTHONHASHSEED": str(seed)},
            capture_output=True,
            text=True,
            check=True,
        ).stdout
        for seed in range(4)
    }
    assert len(plans) == 1, plans
