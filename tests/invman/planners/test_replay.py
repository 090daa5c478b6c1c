"""pyperplan's replay names the step that fails; ``invman plan`` imports only what the call needs: bfs and
pyperplan plans are checked a second time without unified-planning, and the planning front end loads
no numpy."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from invman.errors import PlannerError
from invman.pddl.reader import read_files
from invman.planners.registry import get_planner
from invman.planners.replay import replay

IPC = Path(__file__).parents[2] / "fixtures" / "ipc"


@pytest.mark.parametrize("planner", ["bfs", "pyperplan"])
def test_a_plan_call_loads_neither_unified_planning_nor_numpy(planner):
    code = (
        "import sys; from invman.cli import main; "
        f"rc = main(['plan', {str(IPC / 'gripper' / 'domain.pddl')!r}, {str(IPC / 'gripper' / 'task01.pddl')!r}, "
        f"'--planner', {planner!r}]); "
        "print(rc, 'unified_planning' in sys.modules, 'numpy' in sys.modules, file=sys.stderr)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stderr.split()[-3:] == ["0", "False", "False"], done.stderr
    assert "(move " in done.stdout or "(pick " in done.stdout


def test_pyperplans_replay_of_the_users_files_names_the_step_that_fails():
    domain, problem = IPC / "gripper" / "domain.pddl", IPC / "gripper" / "task01.pddl"
    task, _ = read_files(domain, problem)
    good = list(get_planner("bfs").solve(domain, problem).plan)
    for files in ((domain, problem), None):  # the user's files, and the task as invman writes it
        replay(task, good, files)
        with pytest.raises(PlannerError, match=r"step 2 \(drop ball1 roomb left\) needs"):
            replay(task, [good[0], "(drop ball1 roomb left)"], files)
        with pytest.raises(PlannerError, match="is not reached"):
            replay(task, good[:-1], files)


def test_files_pyperplans_parser_does_not_read_are_replayed_as_invman_writes_the_task(tmp_path):
    domain, problem = IPC / "gripper" / "domain.pddl", IPC / "gripper" / "task01.pddl"
    task, _ = read_files(domain, problem)
    unreadable = tmp_path / "problem.pddl"
    unreadable.write_text("(define (problem cut-short)")
    plan = list(get_planner("bfs").solve(domain, problem).plan)
    replay(task, plan, (domain, unreadable))
    with pytest.raises(PlannerError, match="is not reached"):
        replay(task, plan[:-1], (domain, unreadable))
