"""Any installed unified-planning engine by name: ``up:fast-downward``, ``up:pyperplan``, ``up:tamer`` ..."""

from __future__ import annotations

from pathlib import Path

from invman.errors import PlannerError
from invman.pddl.task import PlanningTask
from invman.pddl.writer import to_up_problem
from invman.planners.base import Planner
from invman.planners.grounded import GroundTask


def installed_engines() -> list[str]:
    """Names of the unified-planning engines that can solve one-shot planning problems here."""
    from unified_planning.shortcuts import get_environment

    factory = get_environment().factory
    names = []
    for name in factory.engines:
        engine = factory.engine(name)
        if getattr(engine, "is_oneshot_planner", lambda: False)() and "[" not in name:
            names.append(name)
    return names


class UpPlanner(Planner):
    """Solves the task with a unified-planning OneshotPlanner; negations are compiled when it lacks them."""

    supports_negations = False  # compiled first: several engines (Fast Downward) blow up on them

    def __init__(self, engine: str) -> None:
        self.engine = engine
        self.name = f"up:{engine}"

    def available(self) -> tuple[bool, str]:
        try:
            engines = installed_engines()
        except ImportError:
            return False, "pip install unified-planning"
        if self.engine not in engines:
            hint = " (pip install 'invman[fast-downward]')" if "fast-downward" in self.engine else ""
            return False, f"engine {self.engine!r} is not installed{hint}; installed: {engines}"
        return True, "installed"

    def search(
        self, task: PlanningTask, grounded: GroundTask, files: tuple[Path, Path] | None, timeout_s: float
    ) -> list[str] | None:
        from unified_planning.engines import PlanGenerationResultStatus as Status
        from unified_planning.shortcuts import OneshotPlanner, get_environment

        get_environment().credits_stream = None
        problem = to_up_problem(task)
        with OneshotPlanner(name=self.engine) as planner:
            result = planner.solve(problem, timeout=timeout_s)
        if result.status == Status.TIMEOUT:
            raise PlannerError(f"{self.name} timed out after {timeout_s:.0f} s")
        if result.plan is None:
            if result.status in (Status.UNSOLVABLE_PROVEN, Status.UNSOLVABLE_INCOMPLETELY):
                return None
            raise PlannerError(f"{self.name} returned no plan (status {result.status.name})")
        return [
            "(" + " ".join((a.action.name, *(str(p) for p in a.actual_parameters))) + ")" for a in result.plan.actions
        ]
