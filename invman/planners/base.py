"""The planner template: read the files, split off unreachable goals, search, validate, report.

The reader, the grounder and the checks are imported inside ``solve``, not here: a planner that runs
as a process of its own starts on the user's files first (``Planner.start``) and runs beside their
import, and on a small problem that import is most of invman's own time.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from invman.errors import PddlError, PlannerError
from invman.pddl.features import FRAGMENT

if TYPE_CHECKING:
    from invman.pddl.task import PlanningTask
    from invman.planners.grounded import GroundTask
    from invman.planners.result import PlanResult


def normalise_step(step: str) -> str:
    """``(PICK cube  goal)`` -> ``(pick cube goal)``."""
    return "(" + " ".join(step.strip().strip("()").lower().split()) + ")"


def _up_validate(problem: Any, plan: list[str]) -> None:
    from invman.pddl.unified_planning_import import defer_configspace

    defer_configspace()
    from unified_planning.plans import ActionInstance, SequentialPlan
    from unified_planning.shortcuts import PlanValidator, get_environment

    get_environment().credits_stream = None
    actions = []
    for step in plan:
        name, *args = step.strip("()").split()
        action = problem.action(name)
        actions.append(ActionInstance(action, tuple(problem.object(a) for a in args)))
    with PlanValidator(name="sequential_plan_validator") as validator:
        result = validator.validate(problem, SequentialPlan(actions))
    if result.status.name != "VALID":
        raise PlannerError(
            f"plan {plan} fails validation: {result.reason if hasattr(result, 'reason') else result.status}"
        )


def validate_with_up(task: PlanningTask, plan: list[str]) -> None:
    """Check the plan with unified-planning's sequential plan validator; raise when it rejects."""
    from invman.pddl.writer import to_up_problem

    _up_validate(to_up_problem(task), plan)


def read_up_problem(domain: str | Path, problem: str | Path) -> Any:
    """Parse PDDL with unified-planning's reader (for the features outside invman's own reader)."""
    from invman.pddl.unified_planning_import import defer_configspace

    defer_configspace()
    from unified_planning.io import PDDLReader

    try:
        return PDDLReader().parse_problem(str(domain), str(problem))
    except Exception as exc:  # the reader raises pyparsing and UP errors of many kinds
        message = " ".join(str(exc).split())
        raise PddlError(f"unified-planning's reader cannot read {domain} + {problem}: {message}") from exc


class StartedSearch:
    """A search begun on the user's files before invman reads them (``Planner.start``)."""

    def result(self, timeout_s: float) -> list[str] | None:
        """The plan (None when there is none), waiting at most ``timeout_s``."""
        raise NotImplementedError

    def cancel(self) -> None:
        """Stop the search; its result is not wanted."""
        raise NotImplementedError


class Planner:
    """Template method: subclasses implement ``search``; ``solve`` does the rest for every planner.

    ``features`` are the PDDL features the planner takes (``invman.pddl.reader`` names them); files
    with others are refused up front, naming the feature and the planners that take it. Within
    invman's fragment the task is read and grounded once, its unreachable goals split off, the plan
    simulated on the same ground task and checked a second time (``second_check``). Outside it, the
    files go to the planner unchanged and unified-planning's validator checks the plan.
    """

    name = "planner"
    needs_files = False  # search reads PDDL files rather than the grounded task
    searches_grounded = False  # search reads the grounded task: it is given the task's relevant part
    supports_negations = True
    features: frozenset[str] = FRAGMENT
    # the planners that take what this one lacks, for its refusal; the registry, which knows every
    # planner, gives each planner it makes this (a planner made by hand names none)
    alternatives: Callable[[frozenset[str]], list[str]] | None = None
    # the plan's second check, by code the planner does not share (invman's simulation on its ground
    # task is the first): "replay" (pyperplan's parser and grounder, ``replay.py``; unified-planning's
    # validator where pyperplan cannot read the task), "up" (unified-planning's validator), or None
    # where invman's simulation is already independent of the planner
    second_check: str | None = "replay"

    def available(self) -> tuple[bool, str]:
        """Whether the planner can run here, and why not."""
        return True, "built in"

    def search(
        self, task: PlanningTask, grounded: GroundTask, files: tuple[Path, Path] | None, timeout_s: float
    ) -> list[str] | None:
        """Return a plan for ``task`` (None when there is none)."""
        raise NotImplementedError

    def start(self, files: tuple[Path, Path]) -> StartedSearch | None:
        """Begin searching the user's own files before invman reads and grounds them (a planner that
        runs beside this process); None: ``search`` runs after the grounding. ``solve`` cancels it
        where the files prove not to be the task planned on (goals split off, negations compiled) or
        are refused."""
        return None

    def search_files(self, domain: Path, problem: Path, timeout_s: float) -> tuple[list[str] | None, Any]:
        """Plan on files outside invman's fragment; the plan and unified-planning's problem (or None)."""
        raise PlannerError(f"planner {self.name!r} reads only invman's typed STRIPS fragment")

    def solve(self, domain: str | Path, problem: str | Path, timeout_s: float = 60.0) -> PlanResult:
        """Plan for the reachable goal literals of the files, validate, and report the rest."""
        ok, why = self.available()
        if not ok:
            raise PlannerError(f"planner {self.name!r} is not available: {why}")
        started = time.monotonic()
        deadline = started + timeout_s
        given = (Path(domain), Path(problem))
        # a planner that runs beside this process starts on the user's files before invman has read
        # them (its modules for reading and grounding are imported after it): kept where they prove to
        # be the task planned on, cancelled where invman must write its own
        early = self.start(given) if self.needs_files else None
        try:
            from invman.pddl.reader import read_files
            from invman.planners.grounded import ground, unreachable_goals
            from invman.planners.result import PlanResult, PlanStatus

            task, features = read_files(domain, problem)
            missing = features - self.features
            if missing:
                alternatives = self.alternatives(missing) if self.alternatives else []
                raise PlannerError(unsupported(self.name, missing, alternatives))
            if features - FRAGMENT:
                if early is not None:
                    early.cancel()
                return self._solve_outside(given[0], given[1], deadline, started)
            grounded = ground(task, deadline)
            unreachable = unreachable_goals(task, grounded)
            reduced = task.with_goal(tuple(g for g in task.goal if g not in unreachable))
            ground_reduced = grounded.with_goal(reduced.goal)
            # the user's files are the task planned on unless goals were split off or negations compiled
            unchanged = not unreachable and (self.supports_negations or not task.has_negations)
            if early is not None and unchanged:
                plan = early.result(_remaining(self.name, deadline))
            else:
                if early is not None:
                    early.cancel()
                plan = self._search(
                    reduced, ground_reduced, given if unchanged and self.needs_files else None, deadline
                )
        finally:
            if early is not None:
                early.cancel()
        elapsed = time.monotonic() - started
        if plan is None:
            return PlanResult(self.name, PlanStatus.UNSOLVABLE, (), tuple(unreachable), elapsed)
        from invman.planners.deadline import before
        from invman.planners.grounded import simulate
        from invman.planners.replay import NAME as REPLAY
        from invman.planners.replay import replay, replays

        plan = [normalise_step(s) for s in plan]
        if not ground_reduced.satisfied(simulate(ground_reduced, plan)):
            raise PlannerError(f"plan {plan} from {self.name} does not reach the goal")
        check = self.second_check if self.second_check != "replay" or replays(features) else "up"
        validated_by: tuple[str, ...] = ("invman",)
        with before(deadline, "validating the plan"):
            if check == "replay":
                # pyperplan reads the user's files where they are the task planned on
                replay(reduced, plan, given if not unreachable and not task.has_negations else None)
                validated_by = ("invman", REPLAY)
            elif check == "up":
                from invman.pddl.either import compile_either, compiled_step, has_either

                if has_either(reduced):  # unified-planning models no either types: validate the compiled task
                    compiled = compile_either(reduced)
                    validate_with_up(compiled, [compiled_step(reduced, compiled, step) for step in plan])
                else:
                    validate_with_up(reduced, plan)
                validated_by = ("invman", "up:sequential_plan_validator")
        return PlanResult(self.name, PlanStatus.SOLVED, tuple(plan), tuple(unreachable), elapsed, validated_by)

    def _search(
        self, reduced: PlanningTask, ground_reduced: GroundTask, given: tuple[Path, Path] | None, deadline: float
    ) -> list[str] | None:
        """``search`` on the reachable goals; a planner that reads files gets ``given`` (the user's files,
        where they are the task planned on) or, when None, the task as invman writes it."""
        from invman.pddl.negation import compile_negations
        from invman.planners.relevance import relevant_part

        search_task = reduced if self.supports_negations else compile_negations(reduced)
        searched = relevant_part(ground_reduced) if self.searches_grounded else ground_reduced
        if given is not None or not self.needs_files:
            return self.search(search_task, searched, given, _remaining(self.name, deadline))
        import tempfile  # only a planner that reads files invman rewrites needs a folder

        with tempfile.TemporaryDirectory(prefix="invman-plan-") as workdir:
            files = _rewritten(search_task, Path(workdir))
            return self.search(search_task, searched, files, _remaining(self.name, deadline))

    def _solve_outside(self, domain: Path, problem: Path, deadline: float, started: float) -> PlanResult:
        from invman.planners.result import PlanResult, PlanStatus

        plan, up_problem = self.search_files(domain, problem, _remaining(self.name, deadline))
        elapsed = time.monotonic() - started
        if plan is None:
            return PlanResult(self.name, PlanStatus.UNSOLVABLE, (), (), elapsed)
        from invman.planners.deadline import before

        plan = [normalise_step(s) for s in plan]
        with before(deadline, "validating the plan"):
            _up_validate(up_problem if up_problem is not None else read_up_problem(domain, problem), plan)
        return PlanResult(self.name, PlanStatus.SOLVED, tuple(plan), (), elapsed, ("up:sequential_plan_validator",))


def _remaining(name: str, deadline: float) -> float:
    """What reading and grounding left of the timeout."""
    remaining = deadline - time.monotonic()
    if remaining <= 0:
        raise PlannerError(f"planner {name!r} ran out of the --timeout before searching")
    return remaining


def _rewritten(task: PlanningTask, directory: Path) -> tuple[Path, Path]:
    """Write the task invman planned on for a file-reading planner, and read it back before use."""
    from invman.pddl.reader import read_task
    from invman.pddl.writer import write_pddl

    files = write_pddl(task, directory)
    back = read_task(*files)
    if back.operators != task.operators or back.init != task.init or set(back.goal) != set(task.goal):
        raise PlannerError(f"the re-written files in {directory} do not read back as the task planned on")
    return files


def unsupported(planner: str, features: frozenset[str], names: list[str]) -> str:
    """One line: what the planner lacks and which planners (``names``) take it."""
    where = (
        f"planners here that support {'it' if len(features) == 1 else 'them'}: {', '.join(names)}"
        if names
        else "no installed planner supports it"
    )
    return f"{', '.join(sorted(features))} {'is' if len(features) == 1 else 'are'} not supported by planner {planner!r}; {where}"
