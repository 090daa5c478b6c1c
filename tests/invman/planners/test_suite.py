"""The classic suite (tests/fixtures/ipc): every problem solved, every plan valid, bfs and pyperplan optimal."""

from __future__ import annotations

import pytest

from invman.planners.registry import get_planner
from invman.planners.result import PlanStatus
from tests.conftest import FIXTURES

IPC = FIXTURES / "ipc"
# the problems breadth-first search solves in a few seconds of CPU here (elevators, freecell/task02 and
# satellite/task02 take tens: bench/bench_planners.py runs them); the timeout is generous because a
# loaded machine stretches the wall clock (logistics/task01: 8 s of CPU, 80 s beside three jobs)
QUICK = [
    ("blocks", "task02", 10),
    ("depot", "task01", 10),
    ("gripper", "task01", 11),
    ("logistics", "task01", 20),
    ("miconic", "task02", 7),
    ("movie", "task01", 7),
    ("rovers", "task02", 8),
    ("satellite", "task01", 9),
    ("sokoban", "task02", 35),
    ("tpp", "task02", 8),
    ("transport", "task01", 5),
    ("zenotravel", "task02", 6),
]


@pytest.mark.parametrize(("domain", "task", "optimal"), QUICK, ids=[f"{d}/{t}" for d, t, _ in QUICK])
@pytest.mark.parametrize("planner", ["bfs", "pyperplan"])
def test_optimal_planners_find_shortest_valid_plans(planner, domain, task, optimal):
    result = get_planner(planner).solve(IPC / domain / "domain.pddl", IPC / domain / f"{task}.pddl", timeout_s=300)
    assert result.status is PlanStatus.SOLVED and len(result.plan) == optimal
    # a second check by code the planner does not share: pyperplan's replay of bfs's plans; invman's
    # own simulation is already independent of pyperplan
    assert result.validated_by == (("invman", "pyperplan:replay") if planner == "bfs" else ("invman",))


@pytest.mark.skipif(not get_planner("up:fast-downward").available()[0], reason="up-fast-downward not installed")
@pytest.mark.parametrize(("domain", "task", "optimal"), QUICK, ids=[f"{d}/{t}" for d, t, _ in QUICK])
def test_fast_downward_plans_are_valid(domain, task, optimal):
    result = get_planner("up:fast-downward").solve(IPC / domain / "domain.pddl", IPC / domain / f"{task}.pddl")
    assert result.status is PlanStatus.SOLVED and len(result.plan) >= optimal
    assert "up:sequential_plan_validator" in result.validated_by
