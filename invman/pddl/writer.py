"""PlanningTask -> PDDL text: unified-planning's model and writer for the emitted files, a plain writer
for the files handed to planners, and files on disk (atomic)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from invman.errors import InvmanError, PddlError
from invman.pddl.task import EQUALITY, PlanningTask, type_members
from invman.pddl.unified_planning_import import defer_configspace
from invman.runtime.atomic import write_text


def _strip(var: str) -> str:
    return var[1:] if var.startswith("?") else var


def to_up_problem(task: PlanningTask) -> Any:
    """Build the unified-planning model of ``task``; it has no ``either`` types (UnsupportedFeatures)."""
    import warnings

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # "Name cart already defined": valid in PDDL
            return _up_model(task)
    except InvmanError:
        raise
    except Exception as exc:  # unified-planning's type checker and model raise their own kinds
        raise PddlError(
            f"unified-planning cannot model task {task.problem_name}: {' '.join(str(exc).split())}"
        ) from exc


def _up_model(task: PlanningTask) -> Any:
    defer_configspace()
    from unified_planning.shortcuts import (
        BoolType,
        Equals,
        Fluent,
        InstantaneousAction,
        Not,
        Object,
        Problem,
        UserType,
        get_environment,
    )

    from invman.pddl.reader import UnsupportedFeatures

    # PDDL keeps types and objects apart (an object ``cart`` of type ``cart`` is valid)
    get_environment().error_used_name = False
    types: dict[str, Any] = {}
    used = [t for op in task.operators for _, t in op.parameters] + [t for _, args in task.predicates for t in args]
    # PDDL's ``object`` is every type's root; unified-planning has no implicit root, so one is made
    # where a name refers to it
    rooted = "object" in used + [k for _, k in task.objects]
    parents = {name: parent or ("object" if rooted and name != "object" else None) for name, parent in task.types}

    def user_type(name: str) -> Any:
        if len(type_members(name)) > 1:
            raise UnsupportedFeatures(frozenset({"either-types"}), "unified-planning's model")
        if name not in types:
            parent = parents.get(name)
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
            args = [scope[a] if a in scope else objects[a] for a in atom.args]
            return Equals(*args) if atom.predicate == EQUALITY else fluents[atom.predicate](*args)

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
    defer_configspace()
    from unified_planning.io import PDDLWriter

    up_problem = to_up_problem(task)
    writer = PDDLWriter(up_problem)
    domain = writer.get_domain().replace(f"(domain {task.problem_name}-domain)", f"(domain {task.domain_name})")
    problem = writer.get_problem().replace(f"(:domain {task.problem_name}-domain)", f"(:domain {task.domain_name})")
    names = {o.name: writer.get_pddl_name(o) for o in up_problem.all_objects}
    return domain, problem, names


def _typed(pairs: tuple[tuple[str, str], ...] | list[tuple[str, str]]) -> str:
    return " ".join(f"{name} - {kind}" for name, kind in pairs)


def _condition(literals: list[str]) -> str:
    return f"(and {' '.join(literals)})" if literals else "(and)"


def plain_texts(task: PlanningTask) -> tuple[str, str]:
    """Domain and problem text written directly, for the planners that read files.

    Unlike unified-planning's writer it keeps every name and every empty ``(:precondition (and))``,
    so a planner reads back exactly the task invman planned on.
    """
    requirements = [":strips", ":typing"]
    if task.has_negations:
        requirements.append(":negative-preconditions")
    uses_equality = any(a.predicate == EQUALITY for op in task.operators for a in op.pre | op.pre_negative)
    if uses_equality:
        requirements.append(":equality")
    types = " ".join(f"{name} - {parent or 'object'}" for name, parent in task.types)
    predicates = " ".join(
        "(" + " ".join([name, *(f"?a{i} - {t}" for i, t in enumerate(arg_types))]) + ")"
        for name, arg_types in task.predicates
    )
    lines = [f"(define (domain {task.domain_name})", f"  (:requirements {' '.join(requirements)})"]
    lines.append(f"  (:types {types})")
    if task.constants:
        lines.append(f"  (:constants {_typed(task.constants)})")
    lines.append(f"  (:predicates {predicates})")
    for op in task.operators:
        pre = [a.pddl_str() for a in sorted(op.pre)] + [f"(not {a.pddl_str()})" for a in sorted(op.pre_negative)]
        effect = [a.pddl_str() for a in sorted(op.add)] + [f"(not {a.pddl_str()})" for a in sorted(op.delete)]
        lines += [
            f"  (:action {op.name}",
            f"    :parameters ({_typed(op.parameters)})",
            f"    :precondition {_condition(pre)}",
            f"    :effect {_condition(effect)})",
        ]
    domain = "\n".join(lines) + ")\n"
    constants = {name for name, _ in task.constants}
    objects = [(name, kind) for name, kind in task.objects if name not in constants]
    problem = "\n".join(
        [
            f"(define (problem {task.problem_name}) (:domain {task.domain_name})",
            f"  (:objects {_typed(objects)})",
            f"  (:init {' '.join(a.pddl_str() for a in sorted(task.init))})",
            f"  (:goal {_condition([g.pddl_str() for g in task.goal])}))",
        ]
    )
    return domain, problem + "\n"


def write_pddl(task: PlanningTask, directory: str | Path) -> tuple[Path, Path]:
    """Write ``domain.pddl`` and ``problem.pddl`` into ``directory`` atomically (``plain_texts``)."""
    domain, problem = plain_texts(task)
    directory = Path(directory)
    return write_text(directory / "domain.pddl", domain), write_text(directory / "problem.pddl", problem)
