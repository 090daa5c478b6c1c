"""Class 4, planners and their processes: timeouts kill whole process groups, temporary folders go, exit codes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from bench.bench_many_objects import write_problem
from invman.cli import main
from tests.conftest import PDDL


def _plan_folders() -> set[str]:
    return {p.name for p in Path(tempfile.gettempdir()).glob("invman-plan-*")}


def test_a_timeout_leaves_no_planner_process_and_no_folder(refused, tmp_path):
    before = _plan_folders()
    marker = tmp_path / "child-survived"
    command = f"cmd:(sleep 3; touch {marker}) & wait; true {{domain}} {{problem}} {{plan}}"
    refused(
        ["plan", PDDL / "hanoi-domain.pddl", PDDL / "hanoi-3.pddl", "--planner", command, "--timeout", "1"],
        "did not finish within the --timeout",
    )
    time.sleep(3.5)
    assert not marker.exists()
    assert _plan_folders() == before


def test_sigterm_cleans_up_the_temporary_plan_folder(tmp_path):
    before = _plan_folders()
    code = (
        "import sys; from invman.cli import main; "
        f"sys.exit(main(['plan', {str(PDDL / 'hanoi-domain.pddl')!r}, {str(PDDL / 'hanoi-3.pddl')!r}, "
        "'--planner', 'cmd:sleep 30; true {domain} {problem} {plan}']))"
    )
    process = subprocess.Popen([sys.executable, "-c", code], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while _plan_folders() == before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _plan_folders() != before, "the planner never started"
    time.sleep(0.3)
    os.kill(process.pid, signal.SIGTERM)
    _, err = process.communicate(timeout=30)
    assert process.returncode == 130 and "interrupted" in err and "Traceback" not in err
    assert _plan_folders() == before
    assert subprocess.run(["pgrep", "-f", "sleep 30; true"], capture_output=True).returncode == 1


def test_unsolvable_is_exit_1_and_said_on_stderr(tmp_path, capsys):
    problem = tmp_path / "p.pddl"
    # one disc cannot lie on two pegs: each goal atom is reachable, both together are not
    problem.write_text(
        "(define (problem impossible) (:domain hanoi) (:objects p1 p2 p3 d1 - thing)\n"
        "  (:init (smaller p1 d1) (smaller p2 d1) (smaller p3 d1) (clear p2) (clear p3) (on d1 p1) (clear d1))\n"
        "  (:goal (and (on d1 p2) (on d1 p3))))\n"
    )
    code = main(["plan", str(PDDL / "hanoi-domain.pddl"), str(problem)])
    err = capsys.readouterr().err
    assert code == 1 and "unsolvable" in err


def test_help_documents_the_exit_codes(capsys):
    assert main(["plan", "--help"]) == 0
    assert "2 bad input" in capsys.readouterr().out


def test_many_objects_are_read_in_linear_time_and_a_wide_expansion_keeps_the_timeout(tmp_path):
    """20 000 objects: reading was quadratic (13 s), and one bfs expansion (20 000 successors of 20 000
    facts) ran minutes past --timeout, since the clock was read once a state."""
    import time

    from invman.errors import PlannerError
    from invman.planners.registry import get_planner

    domain, problem = write_problem(tmp_path, 20_000)  # the problem bench_many_objects.py times
    started = time.monotonic()
    # bfs, searching the relevant part only, solves it in a few seconds: the timeout is below that
    with pytest.raises(PlannerError, match="timed out|--timeout|gave up"):
        get_planner("bfs").solve(domain, problem, timeout_s=1.5)
    assert time.monotonic() - started < 30  # the bound is 1.5 s; the margin is for a loaded machine's teardown
    result = get_planner("pyperplan").solve(domain, problem, timeout_s=60)
    assert len(result.plan) == 2
