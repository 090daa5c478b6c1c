"""Any installed unified-planning engine by name: ``up:fast-downward``, ``up:pyperplan``, ``up:tamer`` ..."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from invman.errors import PlannerError
from invman.pddl.either import compile_either, has_either, original_step
from invman.pddl.features import BEYOND, FRAGMENT
from invman.pddl.task import PlanningTask
from invman.pddl.unified_planning_import import defer_configspace
from invman.planners.base import Planner
from invman.planners.grounded import GroundTask


def installed_engines() -> list[str]:
    """Names of the unified-planning engines that can solve one-shot planning problems here."""
    defer_configspace()
    from unified_planning.shortcuts import get_environment

    factory = get_environment().factory
    names = []
    for name in factory.engines:
        engine = factory.engine(name)
        if getattr(engine, "is_oneshot_planner", lambda: False)() and "[" not in name:
            names.append(name)
    return names


class UpPlanner(Planner):
    """Solves the task with a unified-planning OneshotPlanner; negations are compiled when it lacks them.

    Within invman's fragment the engine gets invman's task as a unified-planning model; outside it,
    unified-planning's reader reads the files unchanged and the engine's problem kind decides.
    unified-planning models no ``either`` types: they are compiled into operator copies (``either.py``).
    """

    supports_negations = False  # compiled first: several engines (Fast Downward) blow up on them
    second_check = "up"  # unified-planning is loaded for the engine anyway
    features = FRAGMENT | BEYOND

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
        from invman.pddl.writer import to_up_problem  # with its atomic file writing, only where UP plans

        if has_either(task):  # unified-planning models no either types: plan on the compiled copies
            plan = self._plan(to_up_problem(compile_either(task)), timeout_s)
            return None if plan is None else [original_step(step) for step in plan]
        return self._plan(to_up_problem(task), timeout_s)

    def search_files(self, domain: Path, problem: Path, timeout_s: float) -> tuple[list[str] | None, Any]:
        from invman.planners.base import read_up_problem

        up_problem = read_up_problem(domain, problem)
        return self._plan(up_problem, timeout_s), up_problem

    def _plan(self, problem: Any, timeout_s: float) -> list[str] | None:
        defer_configspace()
        from unified_planning.engines import PlanGenerationResultStatus as Status
        from unified_planning.shortcuts import OneshotPlanner, get_environment

        get_environment().credits_stream = None
        with OneshotPlanner(name=self.engine) as planner:
            if not planner.supports(problem.kind):
                supported = set(planner.supported_kind().features)
                lacking = sorted(f.lower() for f in problem.kind.features if f not in supported)
                raise PlannerError(
                    f"{', '.join(lacking) or 'this problem kind'} not supported by planner {self.name!r} "
                    f"(unified-planning's problem kind); try another up: engine or a cmd: planner"
                )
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
