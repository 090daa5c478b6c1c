"""pyperplan by name: ``pyperplan`` (breadth-first) or ``pyperplan:SEARCH`` (astar, gbf, wastar, ehs, ids, sat).

pyperplan's searches cannot be interrupted in-process, and its SAT search writes ``input.cnf`` into
the working directory: it runs as a child process in the planning folder, killed with its group when
``--timeout`` runs out.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
import sys
import tempfile
from pathlib import Path

from invman.errors import PlannerError
from invman.pddl.task import PlanningTask
from invman.planners.base import Planner
from invman.planners.grounded import GroundTask
from invman.planners.process import run_in_group

HEURISTIC_SEARCHES = {"astar", "wastar", "gbf", "ehs"}
# the child: plan with pyperplan, print the plan's action names as JSON (null: no plan)
_CHILD = """
import json, logging, sys
logging.disable(logging.CRITICAL)
from pyperplan.planner import HEURISTICS, SEARCHES, search_plan
domain, problem, search, heuristic = sys.argv[1:5]
solution = search_plan(domain, problem, SEARCHES[search], HEURISTICS[heuristic] if heuristic != "-" else None)
print(json.dumps(None if solution is None else [op.name for op in solution]))
"""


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
        heuristic = self.heuristic if self.search_name in HEURISTIC_SEARCHES else "-"
        domain, problem = (str(Path(f).resolve()) for f in files)  # it runs in a folder of its own
        argv = [sys.executable, "-c", _CHILD, domain, problem, self.search_name, heuristic]
        with tempfile.TemporaryDirectory(prefix="invman-plan-") as workdir:  # the SAT search writes input.cnf here
            completed = run_in_group(argv, timeout_s, workdir, f"planner {self.name}")
        if completed.returncode != 0:
            tail = completed.stderr.strip().splitlines()[-1:] or ["no message"]
            raise PlannerError(f"planner {self.name} failed (exit {completed.returncode}): {tail[0][:300]}")
        lines = completed.stdout.strip().splitlines()
        try:
            plan = json.loads(lines[-1]) if lines else None
        except json.JSONDecodeError:
            raise PlannerError(f"planner {self.name} printed no plan: {lines[-1][:200]!r}") from None
        return None if plan is None else [str(step) for step in plan]
