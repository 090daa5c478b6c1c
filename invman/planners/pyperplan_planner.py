"""pyperplan by name: ``pyperplan`` (breadth-first) or ``pyperplan:SEARCH`` (astar, gbf, wastar, ehs, ids, sat)."""

from __future__ import annotations

import importlib.util
import logging
import shutil
from pathlib import Path

from invman.errors import PlannerError
from invman.pddl.task import PlanningTask
from invman.planners.base import Planner
from invman.planners.grounded import GroundTask

HEURISTIC_SEARCHES = {"astar", "wastar", "gbf", "ehs"}


class PyperplanPlanner(Planner):
    """Runs pyperplan on the (negation-compiled) PDDL files."""

    needs_files = True
    supports_negations = False  # pyperplan rejects negative preconditions and goals

    def __init__(self, search: str = "bfs", heuristic: str = "hff") -> None:
        self.search_name = search
        self.heuristic = heuristic
        self.name = "pyperplan" if search == "bfs" else f"pyperplan:{search}"

    def available(self) -> tuple[bool, str]:
        if importlib.util.find_spec("pyperplan") is None:
            return False, "pip install pyperplan"
        if self.search_name == "sat" and shutil.which("minisat") is None:
            return False, "pyperplan's sat search needs the minisat executable on PATH (apt-get install minisat)"
        return True, "installed"

    def validate_name(self) -> None:
        """Raise when the search is unknown."""
        from pyperplan.planner import SEARCHES

        if self.search_name not in SEARCHES:
            raise PlannerError(f"unknown pyperplan search {self.search_name!r}; valid are {sorted(SEARCHES)}")

    def search(
        self, task: PlanningTask, grounded: GroundTask, files: tuple[Path, Path] | None, timeout_s: float
    ) -> list[str] | None:
        from pyperplan.planner import HEURISTICS, SEARCHES, search_plan

        self.validate_name()
        assert files is not None
        logging.getLogger().setLevel(logging.WARNING)
        heuristic = HEURISTICS[self.heuristic] if self.search_name in HEURISTIC_SEARCHES else None
        solution = search_plan(str(files[0]), str(files[1]), SEARCHES[self.search_name], heuristic)
        if solution is None:
            return None
        return [op.name for op in solution]
