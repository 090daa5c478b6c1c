"""The built-in planner: breadth-first search on the grounded task."""

from __future__ import annotations

from pathlib import Path

from invman.pddl.task import PlanningTask
from invman.planners.base import Planner
from invman.planners.bfs import breadth_first_search
from invman.planners.grounded import GroundTask


class BfsPlanner(Planner):
    """Shortest plans by breadth-first search; reads typed STRIPS with negative preconditions."""

    name = "bfs"
    searches_grounded = True

    def search(
        self, task: PlanningTask, grounded: GroundTask, files: tuple[Path, Path] | None, timeout_s: float
    ) -> list[str] | None:
        return breadth_first_search(grounded, timeout_s=timeout_s)
