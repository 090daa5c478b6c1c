"""PDDL files -> PlanningTask, through unified-planning's PDDLReader; only typed STRIPS is accepted."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from invman.errors import PddlError
from invman.pddl.task import PlanningTask
from invman.structs import Atom, Literal, Operator


def read_up_problem(domain: str | Path, problem: str | Path | None = None) -> Any:
    """Parse PDDL with unified-planning; syntax errors name the file, line and what is wrong."""
    from unified_planning.io import PDDLReader

    for path in (domain, problem):
        if path is not None and not Path(path).is_file():
            what = "is a folder" if Path(path).is_dir() else "does not exist"
            raise PddlError(f"PDDL file {str(path)!r} {what}; give a .pddl file")
        if path is not None:
            try:
                Path(path).read_text(encoding="utf-8")
            except UnicodeDecodeError as exc:
                raise PddlError(
                    f"PDDL file {str(path)!r} is not UTF-8 text ({exc.reason} at byte {exc.start})"
                ) from exc
            except OSError as exc:
                raise PddlError(f"PDDL file {str(path)!r} cannot be read: {exc.strerror or exc}") from exc
    reader = PDDLReader()
    try:
        if problem is None:
            return reader.parse_problem(str(domain))
        return reader.parse_problem(str(domain), str(problem))
    except Exception as exc:  # the reader raises pyparsing and UP errors of many kinds
        message = " ".join(str(exc).split())
        raise PddlError(f"cannot parse {domain}{' + ' + str(problem) if problem else ''}: {message}") from exc


def _atom(node: Any, where: str) -> Atom:
    if not node.is_fluent_exp():
        raise PddlError(f"{where}: unsupported expression {node} (only predicates and their negations)")
    args = []
    for arg in node.args:
        if arg.is_parameter_exp():
            args.append("?" + arg.parameter().name)
        elif arg.is_object_exp():
            args.append(arg.object().name)
        else:
            raise PddlError(f"{where}: unsupported argument {arg}")
    return Atom(node.fluent().name, tuple(args))


def _literals(node: Any, where: str) -> list[Literal]:
    if node.is_and():
        return [lit for arg in node.args for lit in _literals(arg, where)]
    if node.is_not():
        return [Literal(_atom(node.arg(0), where), False)]
    if node.is_true():
        return []
    return [Literal(_atom(node, where), True)]


def from_up_problem(problem: Any, domain_name: str = "domain") -> PlanningTask:
    """Convert a unified-planning problem in the typed STRIPS fragment to a PlanningTask."""
    from unified_planning.model import InstantaneousAction

    types = tuple((t.name, t.father.name if t.father is not None else None) for t in problem.user_types)
    predicates = []
    for fluent in problem.fluents:
        if not fluent.type.is_bool_type():
            raise PddlError(f"fluent {fluent.name} is not boolean: numeric PDDL is not supported")
        predicates.append((fluent.name, tuple(p.type.name for p in fluent.signature)))
    operators = []
    for action in problem.actions:
        where = f"action {action.name}"
        if not isinstance(action, InstantaneousAction):
            raise PddlError(f"{where}: only instantaneous STRIPS actions are supported")
        pre_literals = [lit for node in action.preconditions for lit in _literals(node, where)]
        add: set[Atom] = set()
        delete: set[Atom] = set()
        for effect in action.effects:
            if effect.is_conditional() or not effect.value.is_bool_constant() or effect.is_forall():
                raise PddlError(f"{where}: unsupported effect {effect} (conditional, forall or numeric)")
            (add if effect.value.is_true() else delete).add(_atom(effect.fluent, where))
        operators.append(
            Operator(
                name=action.name,
                parameters=tuple(("?" + p.name, p.type.name) for p in action.parameters),
                pre=frozenset(lit.atom for lit in pre_literals if lit.positive),
                add=frozenset(add),
                delete=frozenset(delete),
                pre_negative=frozenset(lit.atom for lit in pre_literals if not lit.positive),
            )
        )
    objects = tuple((o.name, o.type.name) for o in problem.all_objects)
    init = frozenset(
        _atom(node, "initial state") for node, value in problem.explicit_initial_values.items() if value.is_true()
    )
    goal = tuple(lit for node in problem.goals for lit in _literals(node, "goal"))
    return PlanningTask(domain_name, problem.name, types, tuple(predicates), tuple(operators), objects, init, goal)


def _domain_name(path: str | Path) -> str:
    import re

    match = re.search(r"\(\s*domain\s+([^\s)]+)", Path(path).read_text(), re.IGNORECASE)
    return match.group(1) if match else "domain"


def read_task(domain: str | Path, problem: str | Path) -> PlanningTask:
    """Read a domain and problem file into a PlanningTask."""
    return from_up_problem(read_up_problem(domain, problem), _domain_name(domain))


def read_operators(domain: str | Path) -> tuple[PlanningTask, tuple[Operator, ...]]:
    """Read only a domain file (e.g. a task's primitives.pddl) and return its operators."""
    task = from_up_problem(read_up_problem(domain), _domain_name(domain))
    return task, task.operators
