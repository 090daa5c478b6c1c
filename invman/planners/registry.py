"""Planner names -> planners: an explicit registry; unknown names list the valid ones."""

from __future__ import annotations

from invman.errors import PlannerError
from invman.planners.base import Planner
from invman.planners.builtin import BfsPlanner
from invman.planners.command import CommandPlanner
from invman.planners.pyperplan_planner import PyperplanPlanner
from invman.planners.up_planner import UpPlanner, installed_engines

PYPERPLAN_SEARCHES = ("bfs", "astar", "wastar", "gbf", "ehs", "ids", "sat")
KNOWN_UP_ENGINES = ("fast-downward", "fast-downward-opt", "pyperplan", "pyperplan-opt", "tamer", "enhsp")
NAME_FORMS = ["bfs", "pyperplan", "pyperplan:SEARCH", "up:ENGINE", "cmd:TEMPLATE"]


def get_planner(name: str) -> Planner:
    """Return the planner called ``name``."""
    if name == "bfs":
        return BfsPlanner()
    if name == "pyperplan" or name.startswith("pyperplan:"):
        search = name.partition(":")[2] or "bfs"
        if search not in PYPERPLAN_SEARCHES:
            raise PlannerError(f"unknown pyperplan search {search!r}; valid are {list(PYPERPLAN_SEARCHES)}")
        return PyperplanPlanner(search)
    if name.startswith("up:") and name[3:]:
        return UpPlanner(name[3:])
    if name.startswith("cmd:") and name[4:]:
        return CommandPlanner(name[4:])
    raise PlannerError(f"unknown planner {name!r}; valid names are {NAME_FORMS}, e.g. up:fast-downward")


def list_planners() -> list[dict[str, object]]:
    """Every planner name this install knows, with whether it is available and why not."""
    names = ["bfs", *(["pyperplan"] + [f"pyperplan:{s}" for s in PYPERPLAN_SEARCHES if s != "bfs"])]
    try:
        engines = installed_engines()
    except ImportError:
        engines = []
    names += [f"up:{e}" for e in sorted(set(engines) | set(KNOWN_UP_ENGINES))]
    rows: list[dict[str, object]] = []
    for name in names:
        planner = get_planner(name)
        ok, why = planner.available()
        rows.append({"name": name, "available": ok, "why": why, "features": sorted(planner.features)})
    command = CommandPlanner("{domain} {problem} {plan}")
    rows.append(
        {
            "name": "cmd:TEMPLATE",
            "available": True,
            "why": "any command with {domain} {problem} {plan}",
            "features": sorted(command.features),
        }
    )
    return rows


def planners_supporting(features: frozenset[str]) -> list[str]:
    """The available planners whose declared features include ``features``: one name a family
    (``pyperplan:SEARCH`` as ``pyperplan``; the up: engines as the first of them, unified-planning's
    problem kind decides per engine)."""
    names: list[str] = []
    families: set[str] = set()
    for row in list_planners():
        name = str(row["name"])
        family = name.split(":")[0] if name.startswith(("pyperplan", "up:")) else name
        if not row["available"] or family in families:
            continue
        if features <= set(str(f) for f in row["features"]):  # type: ignore[attr-defined]
            names.append(name)
            families.add(family)
    return names
