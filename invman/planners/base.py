"""The planner template: read the files, split off unreachable goals, search, validate, report."""

from __future__ import annotations

import enum
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from invman.errors import PlannerError
from invman.pddl.negation import compile_negations
from invman.pddl.reader import read_task
from invman.pddl.task import PlanningTask
from invman.pddl.writer import to_up_problem, write_pddl
from invman.planners.grounded import GroundTask, ground, simulate, unreachable_goals
from invman.structs import Literal


class PlanStatus(enum.Enum):
    """How planning ended."""

    SOLVED = "solved"  # every reachable goal literal is achieved by the validated plan
    UNSOLVABLE = "unsolvable"  # the reachable goal literals cannot be achieved together


@dataclass(frozen=True)
class PlanResult:
    """A planner's answer: never None; failures that are the user's to fix raise PlannerError."""

    planner: str
    status: PlanStatus
    plan: tuple[str, ...]
    unreachable: tuple[Literal, ...]
    time_s: float
    validated_by: tuple[str, ...] = field(default_factory=tuple)

    def to_dict(self) -> dict[str, Any]:
        """The ``invman plan --json`` shape."""
        return {
            "planner": self.planner,
            "status": self.status.value,
            "plan": list(self.plan),
            "unreachable": [str(lit) for lit in self.unreachable],
            "time_s": round(self.time_s, 4),
            "validated_by": list(self.validated_by),
        }


def normalise_step(step: str) -> str:
    """``(PICK cube  goal)`` -> ``(pick cube goal)``."""
    return "(" + " ".join(step.strip().strip("()").lower().split()) + ")"


def validate_with_up(task: PlanningTask, plan: list[str]) -> None:
    """Check the plan with unified-planning's sequential plan validator; raise when it rejects."""
    from unified_planning.plans import ActionInstance, SequentialPlan
    from unified_planning.shortcuts import PlanValidator

    problem = to_up_problem(task)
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


class Planner:
    """Template method: subclasses implement ``search``; ``solve`` does the rest for every planner."""

    name = "planner"
    needs_files = False  # search reads PDDL files rather than the grounded task
    supports_negations = True

    def available(self) -> tuple[bool, str]:
        """Whether the planner can run here, and why not."""
        return True, "built in"

    def search(
        self, task: PlanningTask, grounded: GroundTask, files: tuple[Path, Path] | None, timeout_s: float
    ) -> list[str] | None:
        """Return a plan for ``task`` (None when there is none)."""
        raise NotImplementedError

    def solve(self, domain: str | Path, problem: str | Path, timeout_s: float = 60.0) -> PlanResult:
        """Plan for the reachable goal literals of the files, validate, and report the rest."""
        ok, why = self.available()
        if not ok:
            raise PlannerError(f"planner {self.name!r} is not available: {why}")
        started = time.monotonic()
        task = read_task(domain, problem)
        unreachable = unreachable_goals(task)
        reduced = task.with_goal(tuple(g for g in task.goal if g not in unreachable))
        search_task = reduced if self.supports_negations else compile_negations(reduced)
        grounded = ground(search_task)
        with tempfile.TemporaryDirectory(prefix="invman-plan-") as workdir:
            # file-reading planners get the reduced (and, where needed, negation-compiled) task re-written
            files = write_pddl(search_task, workdir) if self.needs_files else None
            # the search gets what reading and grounding left of the timeout
            remaining = timeout_s - (time.monotonic() - started)
            if remaining <= 0:
                raise PlannerError(
                    f"planner {self.name!r} timed out after {timeout_s:g} s (--timeout) before searching"
                )
            plan = self.search(search_task, grounded, files, remaining)
        elapsed = time.monotonic() - started
        if plan is None:
            return PlanResult(self.name, PlanStatus.UNSOLVABLE, (), tuple(unreachable), elapsed)
        plan = [normalise_step(s) for s in plan]
        check = ground(reduced)
        if not check.satisfied(simulate(check, plan)):
            raise PlannerError(f"plan {plan} from {self.name} does not reach the goal")
        validate_with_up(reduced, plan)
        return PlanResult(
            self.name,
            PlanStatus.SOLVED,
            tuple(plan),
            tuple(unreachable),
            elapsed,
            ("invman", "up:sequential_plan_validator"),
        )
