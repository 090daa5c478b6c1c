"""PlanningTask -> unified-planning Problem -> PDDL text, and files on disk (atomic)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from invman.atomic import write_text
from invman.pddl.task import PlanningTask


def _strip(var: str) -> str:
    return var[1:] if var.startswith("?") else var


def to_up_problem(task: PlanningTask) -> Any:
    """Build the unified-planning model of ``task``."""
    from unified_planning.shortcuts import BoolType, Fluent, InstantaneousAction, Not, Object, Problem, UserType

    types: dict[str, Any] = {}

    def user_type(name: str) -> Any:
        if name not in types:
            parent = dict(task.types).get(name)
            types[name] = UserType(name, user_type(parent) if parent else None)
        return types[name]

    for name, _ in task.types:
        user_type(name)
    fluents = {
        name: Fluent(name, BoolType(), **{f"a{i}": user_type(t) for i, t in enumerate(arg_types)})
        for name, arg_types in task.predicates
    }
    problem = Problem(task.problem_name)
    for fluent in fluents.values():
        problem.add_fluent(fluent, default_initial_value=False)
    objects = {name: Object(name, user_type(kind)) for name, kind in task.objects}
    problem.add_objects(objects.values())
    for op in task.operators:
        action = InstantaneousAction(op.name, **{_strip(v): user_type(t) for v, t in op.parameters})
        scope = {v: action.parameter(_strip(v)) for v, _ in op.parameters}

        def expr(atom: Any, scope: dict[str, Any] = scope) -> Any:
            return fluents[atom.predicate](*(scope[a] if a in scope else objects[a] for a in atom.args))

        for atom in sorted(op.pre):
            action.add_precondition(expr(atom))
        for atom in sorted(op.pre_negative):
            action.add_precondition(Not(expr(atom)))
        for atom in sorted(op.add):
            action.add_effect(expr(atom), True)
        for atom in sorted(op.delete - op.add):
            action.add_effect(expr(atom), False)
        problem.add_action(action)
    for atom in sorted(task.init):
        problem.set_initial_value(fluents[atom.predicate](*(objects[a] for a in atom.args)), True)
    for lit in task.goal:
        node = fluents[lit.atom.predicate](*(objects[a] for a in lit.atom.args))
        problem.add_goal(node if lit.positive else Not(node))
    return problem


def render(task: PlanningTask) -> tuple[str, str, dict[str, str]]:
    """Return domain text, problem text and object renamings, as unified-planning's PDDLWriter writes them.

    The writer renames objects that clash with PDDL keywords (``goal`` becomes ``goal_``); the
    renamings (object -> PDDL name) go into the bindings sidecar.
    """
    from unified_planning.io import PDDLWriter

    up_problem = to_up_problem(task)
    writer = PDDLWriter(up_problem)
    domain = writer.get_domain().replace(f"(domain {task.problem_name}-domain)", f"(domain {task.domain_name})")
    problem = writer.get_problem().replace(f"(:domain {task.problem_name}-domain)", f"(:domain {task.domain_name})")
    names = {o.name: writer.get_pddl_name(o) for o in up_problem.all_objects}
    return domain, problem, names


def pddl_texts(task: PlanningTask) -> tuple[str, str]:
    """Return (domain text, problem text)."""
    domain, problem, _ = render(task)
    return domain, problem


def write_pddl(task: PlanningTask, directory: str | Path) -> tuple[Path, Path]:
    """Write ``domain.pddl`` and ``problem.pddl`` into ``directory`` atomically."""
    domain, problem = pddl_texts(task)
    directory = Path(directory)
    return write_text(directory / "domain.pddl", domain), write_text(directory / "problem.pddl", problem)
