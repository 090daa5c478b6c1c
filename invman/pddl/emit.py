"""Operator + primitives + I(o) -> the inverse planning task, its files and the bindings sidecar.

The forward operator joins the domain with one extra static precondition, ``can_<skill>``: the
scripted skill is known to work only along its demonstrated binding (PushCube's push goes +x, from
src to goal), so the planner may not "push back" by calling it with its poses swapped.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from grounding import SceneGraph, ground_atoms
from invman.atomic import write_json, write_text
from invman.config import TaskConfig
from invman.errors import ConfigError
from invman.pddl.negation import compile_negations
from invman.pddl.reader import read_operators
from invman.pddl.task import PlanningTask
from invman.pddl.writer import render
from invman.structs import Atom, InverseTarget, Operator

NEGATION_MODES = ("compile", "keep")


def skill_guard(operator: Operator) -> Atom:
    """The static precondition that ties the forward operator to its demonstrated binding."""
    return Atom(f"can_{operator.name}", tuple(v for v, _ in operator.parameters))


def inverse_task(
    config: TaskConfig,
    forward: Operator,
    binding: dict[str, str],
    state: SceneGraph,
    target: InverseTarget,
    theta: float,
) -> PlanningTask:
    """Build the inverse planning task: init = atoms scored >= theta at ``state``, goal = I(o)."""
    primitives, operators = read_operators(config.primitives_pddl)
    guard = skill_guard(forward)
    guarded = replace(forward, pre=forward.pre | {guard})
    guard_types = tuple(t for _, t in forward.parameters)
    predicates = dict(primitives.predicates)
    for name, predicate in config.predicates.items():
        predicates.setdefault(name, predicate.param_types)
    predicates[guard.predicate] = guard_types
    types = {name: parent for name, parent in primitives.types}
    for obj in state.objects:
        types.setdefault(obj.type, None)
    objects = tuple((o.name, o.type) for o in state.objects)
    used = set(predicates)
    init = {
        Atom(a.predicate, a.args)
        for a in ground_atoms(state, config.predicates)
        if a.score >= theta and a.predicate in used
    }
    init.add(Atom(guard.predicate, tuple(binding[v[1:]] for v, _ in forward.parameters)))
    return PlanningTask(
        domain_name=f"{config.name}_inverse",
        problem_name=f"{config.name}_undo_{forward.name}",
        types=tuple(types.items()),
        predicates=tuple(predicates.items()),
        operators=(*operators, guarded),
        objects=objects,
        init=frozenset(init),
        goal=tuple(t.literal for t in target.literals),
    )


def emit(
    task: PlanningTask,
    state: SceneGraph,
    directory: str | Path,
    negations: str = "compile",
    extra: dict[str, Any] | None = None,
) -> dict[str, Path]:
    """Write domain.pddl, problem.pddl and bindings.json (PDDL object -> scene object and coordinates)."""
    if negations not in NEGATION_MODES:
        raise ConfigError(f"unknown negation mode {negations!r}; valid are {list(NEGATION_MODES)}")
    written = compile_negations(task) if negations == "compile" else task
    domain_text, problem_text, names = render(written)
    domain = write_text(Path(directory) / "domain.pddl", domain_text)
    problem = write_text(Path(directory) / "problem.pddl", problem_text)
    objects = {}
    for obj in state.objects:
        objects[names.get(obj.name, obj.name)] = {
            "scene": obj.name,
            "type": obj.type,
            "position": list(obj.position),
            "size": list(obj.size),
        }
    sidecar = {"negations": negations, "objects": objects, **(extra or {})}
    bindings = write_json(Path(directory) / "bindings.json", sidecar)
    return {"domain": domain, "problem": problem, "bindings": bindings}


def load_bindings(path: str | Path) -> dict[str, Any]:
    """Read a bindings sidecar."""
    import json

    from invman.errors import ExecutionError

    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ExecutionError(f"bindings file {str(path)!r} does not exist") from None
    except json.JSONDecodeError as exc:
        raise ExecutionError(f"bindings file {str(path)!r} is not valid JSON: {exc}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("objects"), dict):
        raise ExecutionError(f"bindings file {str(path)!r} has no 'objects' map")
    return data
