import sys
import time
from pathlib import Path

import pytest

from invman.errors import PlannerError
from invman.pddl.reader import read_task
from invman.planners.base import validate_with_up
from invman.planners.registry import get_planner, list_planners
from invman.planners.result import PlanStatus
from tests.conftest import PDDL, process_gone

BENCHMARKS = [
    ("blocksworld-domain.pddl", "blocksworld-sussman.pddl", 6),
    ("blocksworld-domain.pddl", "blocksworld-negative.pddl", 6),
    ("gripper-domain.pddl", "gripper-3balls.pddl", 9),
    ("hanoi-domain.pddl", "hanoi-3.pddl", 7),
    ("grid-domain.pddl", "grid-visit.pddl", 4),
]


@pytest.mark.parametrize("planner", ["bfs", "pyperplan"])
@pytest.mark.parametrize(("domain", "problem", "length"), BENCHMARKS)
def test_classic_benchmarks(planner, domain, problem, length):
    result = get_planner(planner).solve(PDDL / domain, PDDL / problem)
    assert result.status is PlanStatus.SOLVED
    assert len(result.plan) == length  # both searches are breadth-first: optimal length
    validate_with_up(read_task(PDDL / domain, PDDL / problem), list(result.plan))


def test_unreachable_goals_are_reported_and_the_rest_planned():
    result = get_planner("bfs").solve(PDDL / "grid-domain.pddl", PDDL / "grid-unreachable.pddl")
    assert result.status is PlanStatus.SOLVED
    assert [str(u) for u in result.unreachable] == ["visited(c12)"]
    assert result.plan == ("(move c11 c21)",)


def test_every_available_planner_solves_pushcube_alike(pushcube):
    directory = pushcube.directory / "generated"
    lengths = {}
    for row in list_planners():
        name = str(row["name"])
        if not row["available"] or name.startswith("cmd:"):
            continue
        lengths[name] = get_planner(name).solve(directory / "domain.pddl", directory / "problem.pddl").plan
    assert len(lengths) >= 4
    assert {len(p) for p in lengths.values()} == {2}
    assert lengths["bfs"] == ("(pick cube goal_)", "(place cube src)")


def test_command_planner_reads_plan_file(pushcube):
    pyperplan = Path(sys.executable).with_name("pyperplan")
    planner = get_planner(f"cmd:{pyperplan} {{domain}} {{problem}} >/dev/null && mv {{problem}}.soln {{plan}}")
    directory = pushcube.directory / "generated"
    assert planner.solve(directory / "domain.pddl", directory / "problem.pddl").plan == (
        "(pick cube goal_)",
        "(place cube src)",
    )


def test_command_planner_errors(pushcube):
    directory = pushcube.directory / "generated"
    with pytest.raises(PlannerError, match="lacks placeholder"):
        get_planner("cmd:echo {domain}")
    with pytest.raises(PlannerError, match="did not finish within the --timeout"):
        get_planner("cmd:sleep 5; echo {domain} {problem} {plan}").solve(
            directory / "domain.pddl", directory / "problem.pddl", timeout_s=0.5
        )
    with pytest.raises(PlannerError, match="not an action"):
        get_planner("cmd:echo '(fly cube)' > {plan}; true {domain} {problem}").solve(
            directory / "domain.pddl", directory / "problem.pddl"
        )


def test_unknown_and_unavailable_planners():
    with pytest.raises(PlannerError, match="valid names"):
        get_planner("dijkstra")
    with pytest.raises(PlannerError, match="valid are"):
        get_planner("pyperplan:magic")
    with pytest.raises(PlannerError, match="not available"):
        get_planner("up:no-such-engine").solve(PDDL / "hanoi-domain.pddl", PDDL / "hanoi-3.pddl")


def test_unsolvable_problem(tmp_path):
    problem = tmp_path / "p.pddl"
    problem.write_text(
        "(define (problem stuck) (:domain grid) (:objects a b - cell)"
        " (:init (at a) (adj a b) (blocked b)) (:goal (and (not (at a)))))"
    )
    result = get_planner("bfs").solve(PDDL / "grid-domain.pddl", problem)
    assert result.status is PlanStatus.UNSOLVABLE or [str(u) for u in result.unreachable] == ["not at(a)"]


def test_a_timeout_kills_the_planners_whole_process_group(tmp_path):
    import subprocess
    import time

    marker = tmp_path / "still-running"
    # the shell starts a child that would write the marker after 2 s; killing only the shell would leave it
    command = f"cmd:(sleep 2; touch {marker}) & wait; true {{domain}} {{problem}} {{plan}}"
    with pytest.raises(PlannerError, match="process group was killed"):
        get_planner(command).solve(PDDL / "hanoi-domain.pddl", PDDL / "hanoi-3.pddl", timeout_s=0.5)
    time.sleep(2.5)
    assert not marker.exists()
    assert subprocess.run(["pgrep", "-f", str(marker)], capture_output=True).returncode == 1


def test_pyperplan_honours_the_timeout(tmp_path):
    balls = [f"b{i}" for i in range(14)]  # breadth-first search on 14 balls runs for minutes
    problem = tmp_path / "gripper-14.pddl"
    problem.write_text(
        f"(define (problem gripper-14) (:domain gripper)\n"
        f"  (:objects rooma roomb - room {' '.join(balls)} - ball left right - gripper)\n"
        f"  (:init (at-robby rooma) (free left) (free right) {' '.join(f'(at {b} rooma)' for b in balls)})\n"
        f"  (:goal (and {' '.join(f'(at {b} roomb)' for b in balls)})))\n"
    )
    started = time.monotonic()
    with pytest.raises(PlannerError, match="did not finish within the --timeout"):
        get_planner("pyperplan").solve(PDDL / "gripper-domain.pddl", problem, timeout_s=4.0)
    assert time.monotonic() - started < 8.0


FEATURES = PDDL.parent / "features"
IPC = PDDL.parent / "ipc"


def test_a_missing_feature_names_itself_the_planner_and_who_has_it():
    with pytest.raises(
        PlannerError, match=r"equality is not supported by planner 'pyperplan'; planners here that support it: bfs"
    ):
        get_planner("pyperplan").solve(FEATURES / "equality-domain.pddl", FEATURES / "equality-problem.pddl")
    with pytest.raises(
        PlannerError,
        match=r"conditional-effects, universal-effects are not supported by planner 'bfs'.*up:fast-downward",
    ):
        get_planner("bfs").solve(FEATURES / "conditional-domain.pddl", FEATURES / "conditional-problem.pddl")
    rows = {r["name"]: r for r in list_planners()}
    assert "conditional-effects" in rows["up:fast-downward"]["features"]
    assert "conditional-effects" not in rows["bfs"]["features"] and "equality" in rows["bfs"]["features"]


@pytest.mark.skipif(not get_planner("up:fast-downward").available()[0], reason="up-fast-downward not installed")
def test_fast_downward_takes_its_full_pddl():
    solve = get_planner("up:fast-downward").solve
    briefcase = solve(FEATURES / "conditional-domain.pddl", FEATURES / "conditional-problem.pddl")
    assert briefcase.plan == ("(put-in paper home)", "(move home office)", "(take-out paper)")
    assert briefcase.validated_by == ("up:sequential_plan_validator",)
    assert solve(FEATURES / "costs-domain.pddl", FEATURES / "costs-problem.pddl").plan == ("(drive x z)",)
    zeno = solve(IPC / "zenotravel" / "domain.pddl", IPC / "zenotravel" / "task02.pddl")  # either types, compiled
    assert zeno.status is PlanStatus.SOLVED and "up:sequential_plan_validator" in zeno.validated_by


def test_files_go_to_a_planner_unchanged_when_it_can_read_them(tmp_path):
    seen = tmp_path / "seen.pddl"
    command = f"cmd:cp {{domain}} {seen}; true {{problem}} {{plan}}"
    domain, problem = IPC / "movie" / "domain.pddl", IPC / "movie" / "task01.pddl"
    get_planner(command).solve(domain, problem)  # no plan file: unsolvable, but the file was handed over
    assert seen.read_bytes() == domain.read_bytes()  # the empty (:precondition (and)) intact
    result = get_planner("pyperplan").solve(domain, problem)
    assert result.status is PlanStatus.SOLVED and len(result.plan) == 7


@pytest.mark.parametrize("probe", ["equality", "sametype"])
def test_bfs_takes_equality_constants_and_names_shared_with_types(probe):
    result = get_planner("bfs").solve(FEATURES / f"{probe}-domain.pddl", FEATURES / f"{probe}-problem.pddl")
    assert result.status is PlanStatus.SOLVED
    # pyperplan reads no equality: unified-planning's validator is the second check there
    second = "up:sequential_plan_validator" if probe == "equality" else "pyperplan:replay"
    assert result.validated_by == ("invman", second)


def test_the_timeout_covers_grounding():
    with pytest.raises(PlannerError, match="--timeout"):
        get_planner("bfs").solve(IPC / "freecell" / "domain.pddl", IPC / "freecell" / "task02.pddl", timeout_s=0.01)


@pytest.fixture
def forked_calls(monkeypatch):
    """Every pyperplan child a solve starts: (the call, whether it was cancelled)."""
    from invman.planners import pyperplan_planner
    from invman.planners.process import ForkedCall

    calls = []

    class Recorded(ForkedCall):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.started_pid, self.cancelled = self.pid, False
            calls.append(self)

        def cancel(self):
            self.cancelled = self.cancelled or self.pid is not None
            super().cancel()

    monkeypatch.setattr(pyperplan_planner, "ForkedCall", Recorded)
    return calls


def test_pyperplan_keeps_the_search_it_started_on_the_users_files(forked_calls):
    result = get_planner("pyperplan").solve(PDDL / "gripper-domain.pddl", PDDL / "gripper-3balls.pddl")
    assert len(result.plan) == 9
    assert [call.cancelled for call in forked_calls] == [False]  # one child, its plan taken
    assert process_gone(forked_calls[0].started_pid)


@pytest.mark.parametrize(
    ("problem", "plan"),
    [("grid-unreachable.pddl", ("(move c11 c21)",)), ("blocksworld-negative.pddl", None)],
)
def test_pyperplan_searches_again_where_the_files_are_not_the_task_planned_on(forked_calls, problem, plan):
    # goals split off, or negations compiled: the child started on the user's files is killed and a
    # second searches the task invman writes
    domain = "grid-domain.pddl" if problem.startswith("grid") else "blocksworld-domain.pddl"
    result = get_planner("pyperplan").solve(PDDL / domain, PDDL / problem)
    assert result.status is PlanStatus.SOLVED
    assert plan is None or result.plan == plan
    assert [call.cancelled for call in forked_calls] == [True, False]
    assert all(process_gone(call.started_pid) for call in forked_calls)


def test_a_refused_file_kills_the_search_started_on_it(forked_calls):
    with pytest.raises(PlannerError, match="equality is not supported"):
        get_planner("pyperplan").solve(FEATURES / "equality-domain.pddl", FEATURES / "equality-problem.pddl")
    assert [call.cancelled for call in forked_calls] == [True]
    assert process_gone(forked_calls[0].started_pid)
