"""pyperplan by name: ``pyperplan`` (breadth-first) or ``pyperplan:SEARCH`` (astar, gbf, wastar, ehs, ids, sat).

pyperplan's searches cannot be interrupted in-process, and its SAT search writes ``input.cnf`` into
the working directory: it runs in a forked child in a folder of its own, killed with its group when
``--timeout`` runs out.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from invman.errors import PlannerError
from invman.pddl.task import PlanningTask
from invman.planners.base import Planner
from invman.planners.grounded import GroundTask
from invman.planners.process import call_forked

HEURISTIC_SEARCHES = {"astar", "wastar", "gbf", "ehs"}


def _plan_with_pyperplan(domain: str, problem: str, search: str, heuristic: str | None) -> list[str] | None:
    """pyperplan's own parse, grounding and search; the plan's action names (None: no plan)."""
    import logging

    logging.disable(logging.CRITICAL)
    from pyperplan.planner import HEURISTICS, SEARCHES, search_plan

    solution = search_plan(domain, problem, SEARCHES[search], HEURISTICS[heuristic] if heuristic else None)
    return None if solution is None else [op.name for op in solution]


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

    def validate_name(self) -> None:
        """Raise when the search is unknown."""
        from pyperplan.planner import SEARCHES

        if self.search_name not in SEARCHES:
            raise PlannerError(f"unknown pyperplan search {self.search_name!r}; valid are {sorted(SEARCHES)}")

    def search(
        self, task: PlanningTask, grounded: GroundTask, files: tuple[Path, Path] | None, timeout_s: float
    ) -> list[str] | None:
        self.validate_name()
        if files is None:
            raise PlannerError("pyperplan reads PDDL files; none were written")
        heuristic = self.heuristic if self.search_name in HEURISTIC_SEARCHES else None
        domain, problem = (str(Path(f).resolve()) for f in files)  # it runs in a folder of its own
        import tempfile

        with tempfile.TemporaryDirectory(prefix="invman-plan-") as workdir:  # the SAT search writes input.cnf here
            plan = call_forked(
                lambda: _plan_with_pyperplan(domain, problem, self.search_name, heuristic),
                timeout_s,
                workdir,
                f"planner {self.name}",
            )
        return None if plan is None else [str(step) for step in plan]
