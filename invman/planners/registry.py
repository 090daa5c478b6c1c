"""Planner names -> planners: an explicit registry; unknown names list the valid ones."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from invman.errors import PlannerError

if TYPE_CHECKING:
    from invman.planners.base import Planner

PYPERPLAN_SEARCHES = ("bfs", "astar", "wastar", "gbf", "ehs", "ids", "sat")
KNOWN_UP_ENGINES = ("fast-downward", "fast-downward-opt", "pyperplan", "pyperplan-opt", "tamer", "enhsp")
NAME_FORMS = ["bfs", "pyperplan", "pyperplan:SEARCH", "up:ENGINE", "cmd:TEMPLATE"]


# each family's module is imported when one of its planners is made: ``invman plan`` loads the one it runs
def _bfs(rest: str) -> Planner:
    from invman.planners.builtin import BfsPlanner

    return BfsPlanner()


def _pyperplan(rest: str) -> Planner:
    from invman.planners.pyperplan_planner import PyperplanPlanner

    search = rest or "bfs"
    if search not in PYPERPLAN_SEARCHES:
        raise PlannerError(f"unknown pyperplan search {search!r}; valid are {list(PYPERPLAN_SEARCHES)}")
    return PyperplanPlanner(search)


def _up(rest: str) -> Planner:
    from invman.planners.up_planner import UpPlanner

    return UpPlanner(rest)


def _command(rest: str) -> Planner:
    from invman.planners.command import CommandPlanner

    return CommandPlanner(rest)


# the one table of planner names: a family, and how the rest of the name (after ``family:``) makes one
FAMILIES: dict[str, Callable[[str], Planner]] = {"bfs": _bfs, "pyperplan": _pyperplan, "up": _up, "cmd": _command}
NEEDS_ARGUMENT = {"up", "cmd"}  # up:ENGINE and cmd:TEMPLATE name an engine or a command
TAKES_ARGUMENT = {"pyperplan"} | NEEDS_ARGUMENT


def get_planner(name: str) -> Planner:
    """Return the planner called ``name``: the one lookup of a name, at the edge (CLI, API, sweep spec)."""
    family, sep, rest = name.partition(":")
    if family in FAMILIES and (family in TAKES_ARGUMENT or not sep) and (rest or family not in NEEDS_ARGUMENT):
        planner = FAMILIES[family](rest)
        planner.alternatives = planners_supporting
        return planner
    raise PlannerError(f"unknown planner {name!r}; valid names are {NAME_FORMS}, e.g. up:fast-downward")


def list_planners() -> list[dict[str, object]]:
    """Every planner name this install knows, with whether it is available and why not."""
    from invman.planners.up_planner import installed_engines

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
    command = _command("{domain} {problem} {plan}")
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
