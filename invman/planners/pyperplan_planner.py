"""pyperplan by name: ``pyperplan`` (breadth-first) or ``pyperplan:SEARCH`` (astar, gbf, wastar, ehs, ids, sat).

pyperplan's searches cannot be interrupted in-process: it runs in a forked child, killed with its
group when ``--timeout`` runs out. On the user's own files it starts before invman reads them
(``start``): pyperplan's import, parse, grounding and search run beside invman's reading and grounding.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import TYPE_CHECKING

from invman.errors import PlannerError
from invman.planners.base import Planner, StartedSearch
from invman.planners.process import ForkedCall

if TYPE_CHECKING:
    from invman.pddl.task import PlanningTask
    from invman.planners.grounded import GroundTask

HEURISTIC_SEARCHES = {"astar", "wastar", "gbf", "ehs"}


def _plan_with_pyperplan(domain: str, problem: str, search: str, heuristic: str | None) -> list[str] | None:
    """pyperplan's own parse, grounding and search; the plan's action names (None: no plan)."""
    import logging

    logging.disable(logging.CRITICAL)
    from pyperplan.planner import HEURISTICS, SEARCHES, search_plan

    if search not in SEARCHES:
        raise PlannerError(f"unknown pyperplan search {search!r}; valid are {sorted(SEARCHES)}")
    solution = search_plan(domain, problem, SEARCHES[search], HEURISTICS[heuristic] if heuristic else None)
    return None if solution is None else [op.name for op in solution]


class StartedPyperplan(StartedSearch):
    """pyperplan's run in a forked child; the SAT search's in a folder of its own that goes with the
    child, since it writes ``input.cnf`` where it runs (the other searches write nothing)."""

    def __init__(self, name: str, domain: str, problem: str, search: str, heuristic: str | None) -> None:
        self.name = name
        self.workdir: str | None = None
        if search == "sat":
            import tempfile

            self.workdir = tempfile.mkdtemp(prefix="invman-plan-")
        try:
            self.call = ForkedCall(lambda: _plan_with_pyperplan(domain, problem, search, heuristic), self.workdir)
        except BaseException:
            self._remove()
            raise

    def result(self, timeout_s: float) -> list[str] | None:
        try:
            plan = self.call.result(timeout_s, f"planner {self.name}")
        finally:
            self._remove()
        return None if plan is None else [str(step) for step in plan]

    def cancel(self) -> None:
        self.call.cancel()
        self._remove()

    def _remove(self) -> None:
        if self.workdir is not None:
            import shutil

            shutil.rmtree(self.workdir, ignore_errors=True)
            self.workdir = None


class PyperplanPlanner(Planner):
    """Runs pyperplan on the (negation-compiled) PDDL files."""

    needs_files = True
    supports_negations = False  # pyperplan rejects negative preconditions and goals: they are compiled
    second_check = None  # invman's own simulation shares no code with pyperplan; a replay by it would
    features = frozenset({"strips", "typing", "negative-preconditions", "constants", "either-types"})

    def __init__(self, search: str = "bfs", heuristic: str = "hff") -> None:
        self.search_name = search
        self.heuristic = heuristic
        self.name = "pyperplan" if search == "bfs" else f"pyperplan:{search}"

    def available(self) -> tuple[bool, str]:
        if importlib.util.find_spec("pyperplan") is None:
            return False, "pip install pyperplan"
        import shutil

        if self.search_name == "sat" and shutil.which("minisat") is None:
            return False, "pyperplan's sat search needs the minisat executable on PATH (apt-get install minisat)"
        return True, "installed"

    def start(self, files: tuple[Path, Path]) -> StartedPyperplan:
        heuristic = self.heuristic if self.search_name in HEURISTIC_SEARCHES else None
        domain, problem = (str(Path(f).resolve()) for f in files)  # it runs in a folder of its own
        return StartedPyperplan(self.name, domain, problem, self.search_name, heuristic)

    def search(
        self, task: PlanningTask, grounded: GroundTask, files: tuple[Path, Path] | None, timeout_s: float
    ) -> list[str] | None:
        if files is None:
            raise PlannerError("pyperplan reads PDDL files; none were written")
        return self.start(files).result(timeout_s)
