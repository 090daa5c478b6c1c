"""Operator + primitives + I(o) -> the inverse planning task, its files and the bindings sidecar.

The forward operator joins the domain with one extra static precondition, ``can_<skill>``: the
scripted skill is known to work only along its demonstrated binding (PushCube's push goes +x, from
src to goal), so the planner may not "push back" by calling it with its poses swapped.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import replace
from pathlib import Path
from typing import Any

from grounding import SceneGraph, SoftPredicate, ground_atoms
from invman.errors import ConfigError, PddlError
from invman.pddl.negation import compile_negations
from invman.pddl.reader import read_operators
from invman.pddl.task import PlanningTask
from invman.pddl.writer import render
from invman.runtime.atomic import json_text, write_texts
from invman.symbolic.structs import Atom, InverseTarget, Operator

NEGATION_MODES = ("compile", "keep")
FILE_NAMES = {"domain": "domain.pddl", "problem": "problem.pddl", "bindings": "bindings.json"}


def skill_guard(operator: Operator) -> Atom:
    """The static precondition that ties the forward operator to its demonstrated binding."""
    return Atom(f"can_{operator.name}", tuple(v for v, _ in operator.parameters))


def inverse_task(
    name: str,
    primitives_pddl: str | Path,
    soft_predicates: Mapping[str, SoftPredicate],
    forward: Operator,
    binding: dict[str, str],
    state: SceneGraph,
    target: InverseTarget,
    theta: float,
) -> PlanningTask:
    """Build the inverse planning task of task ``name``: init = atoms scored >= theta at ``state``, goal = I(o) less what it waives.

    ``primitives_pddl`` holds the hand-written primitive schemas; ``soft_predicates`` are the task's
    repertoire, whose atoms at ``state`` make the initial state.
    """
    primitives = read_operators(primitives_pddl)
    operators = primitives.operators
    guard = skill_guard(forward)
    guarded = replace(forward, pre=forward.pre | {guard})
    guard_types = tuple(t for _, t in forward.parameters)
    predicates = dict(primitives.predicates)
    for predicate_name, predicate in soft_predicates.items():
        predicates.setdefault(predicate_name, predicate.param_types)
    predicates[guard.predicate] = guard_types
    types = {type_name: parent for type_name, parent in primitives.types}
    for obj in state.objects:
        types.setdefault(obj.type, None)
    objects = tuple((o.name, o.type) for o in state.objects)
    used = set(predicates)
    init = {
        Atom(a.predicate, a.args)
        for a in ground_atoms(state, soft_predicates)
        if a.score >= theta and a.predicate in used
    }
    init.add(Atom(guard.predicate, tuple(binding[v[1:]] for v, _ in forward.parameters)))
    return PlanningTask(
        domain_name=f"{name}_inverse",
        problem_name=f"{name}_undo_{forward.name}",
        types=tuple(types.items()),
        predicates=tuple(predicates.items()),
        operators=(*operators, guarded),
        objects=objects,
        init=frozenset(init),
        goal=tuple(t.literal for t in target.required),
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
    objects = {}
    for obj in state.objects:
        objects[names.get(obj.name, obj.name)] = {
            "scene": obj.name,
            "type": obj.type,
            "position": list(obj.position),
            "size": list(obj.size),
        }
    sidecar = {"negations": negations, "objects": objects, **(extra or {})}
    paths = {kind: Path(directory) / name for kind, name in FILE_NAMES.items()}
    texts = {"domain": domain_text, "problem": problem_text, "bindings": json_text(sidecar)}
    write_texts({paths[kind]: texts[kind] for kind in FILE_NAMES})  # the three files as one set
    return paths


def load_bindings(path: str | Path) -> dict[str, Any]:
    """Read a bindings sidecar."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise PddlError(f"bindings file {str(path)!r} does not exist") from None
    except (IsADirectoryError, UnicodeDecodeError):
        raise PddlError(f"bindings file {str(path)!r} is not a UTF-8 text file") from None
    except json.JSONDecodeError as exc:
        raise PddlError(f"bindings file {str(path)!r} is not valid JSON: {exc}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("objects"), dict):
        raise PddlError(f"bindings file {str(path)!r} has no 'objects' map")
    return data
