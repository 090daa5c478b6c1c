"""Every name a PDDL file uses is one it declares: requirements, types, predicates, parameters, objects.

The reader builds what the files say; without this check a typo plans on: a goal atom over an
undeclared object or predicate is a literal no action adds, which the planner layer splits off as
"unreachable" and leaves for the residual learner, with exit status 0. Planners' own front ends
refuse such files (Fast Downward's translator stops at an undefined predicate), and so does invman,
naming the bad name, where it is, and what would be valid.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

from invman.errors import PddlError
from invman.pddl.task import EQUALITY, type_members
from invman.symbolic.structs import Atom, Operator

# PDDL 1.2 to 3.1's requirement flags (IPC usage, Fast Downward's and unified-planning's readers)
REQUIREMENTS = frozenset(
    {
        ":strips",
        ":typing",
        ":negative-preconditions",
        ":disjunctive-preconditions",
        ":equality",
        ":existential-preconditions",
        ":universal-preconditions",
        ":quantified-preconditions",
        ":conditional-effects",
        ":fluents",
        ":numeric-fluents",
        ":object-fluents",
        ":adl",
        ":durative-actions",
        ":duration-inequalities",
        ":continuous-effects",
        ":derived-predicates",
        ":timed-initial-literals",
        ":preferences",
        ":constraints",
        ":action-costs",
        ":domain-axioms",
        ":subgoals-through-axioms",
        ":safety-constraints",
        ":expression-evaluation",
        ":open-world",
        ":true-negation",
        ":ucpop",
    }
)


def _valid(names: Iterable[str], bad: str) -> str:
    """``valid are [...]`` (the first 12), with the closest name first when one is close."""
    names = sorted(set(names))
    close = difflib.get_close_matches(bad, names, n=1)
    shown = names if len(names) <= 12 else [*names[:12], f"... ({len(names)} in all)"]
    hint = f"did you mean {close[0]!r}? " if close else ""
    return f"{hint}valid are [{', '.join(shown)}]" if names else "none is declared"


def check_requirements(flags: Iterable[str], where: str) -> None:
    """Each flag of ``(:requirements ...)`` is one of PDDL's."""
    for flag in flags:
        if flag not in REQUIREMENTS:
            raise PddlError(f"{where}: unknown requirement {flag!r}; {_valid(REQUIREMENTS, flag)}")


def declared_types(types: Iterable[tuple[str, str | None]]) -> set[str]:
    """``object``, every type of ``(:types ...)`` and every parent named there (PDDL declares those too)."""
    names = {"object"}
    for child, parent in types:
        names.add(child)
        if parent is not None:
            names |= set(type_members(parent))
    return names


def check_type(type_name: str, types: set[str], what: str, where: str) -> None:
    """``type_name`` (or each member of an ``either``) is declared."""
    for member in type_members(type_name):
        if member not in types:
            raise PddlError(f"{where}: {what} has type {member!r}, which is not declared; {_valid(types, member)}")


def check_atom(atom: Atom, predicates: dict[str, int], terms: set[str], what: str, where: str, term_kind: str) -> None:
    """``atom`` names a declared predicate (or ``=``) with its arity, over declared ``terms``."""
    arity = 2 if atom.predicate == EQUALITY else predicates.get(atom.predicate)
    shown = f"({' '.join((atom.predicate, *atom.args))})"
    if arity is None:
        raise PddlError(
            f"{where}: {what} {shown} uses predicate {atom.predicate!r}, which is not declared; "
            f"{_valid(predicates, atom.predicate)}"
        )
    if len(atom.args) != arity:
        raise PddlError(
            f"{where}: {what} {shown} gives {atom.predicate!r} {len(atom.args)} argument(s); it takes {arity}"
        )
    for arg in atom.args:
        if arg not in terms:
            raise PddlError(f"{where}: {what} {shown} names {arg!r}, which is not {term_kind}; {_valid(terms, arg)}")


def check_domain(
    types: tuple[tuple[str, str | None], ...],
    constants: tuple[tuple[str, str], ...],
    predicates: tuple[tuple[str, tuple[str, ...]], ...],
    operators: tuple[Operator, ...],
    where: str,
) -> None:
    """Types, constants, predicates and every action's parameters and atoms are declared and consistent."""
    known = declared_types(types)
    _unique([name for name, _ in predicates], "predicate", where)
    _unique([op.name for op in operators], "action", where)
    for name, kind in constants:
        check_type(kind, known, f"constant {name!r}", where)
    arities = {name: len(arg_types) for name, arg_types in predicates}
    for name, arg_types in predicates:
        for index, kind in enumerate(arg_types):
            check_type(kind, known, f"argument {index + 1} of predicate {name!r}", where)
    constant_names = {name for name, _ in constants}
    for op in operators:
        here = f"{where}, action {op.name}"
        _unique([p for p, _ in op.parameters], "parameter", here)
        for parameter, kind in op.parameters:
            check_type(kind, known, f"parameter {parameter}", here)
        terms = {p for p, _ in op.parameters} | constant_names
        for part, atoms in (("precondition", op.pre | op.pre_negative), ("effect", op.add | op.delete)):
            for atom in sorted(atoms, key=str):
                check_atom(atom, arities, terms, part, here, "a parameter of the action or a constant")


def check_problem(
    types: tuple[tuple[str, str | None], ...],
    predicates: tuple[tuple[str, tuple[str, ...]], ...],
    objects: list[tuple[str, str]],
    init: Iterable[Atom],
    goal: Iterable[Atom],
    where: str,
) -> None:
    """The objects' types are the domain's; the initial and goal atoms use its predicates over declared objects."""
    known = declared_types(types)
    seen: dict[str, str] = {}
    for name, kind in objects:
        check_type(kind, known, f"object {name!r}", where)
        if seen.setdefault(name, kind) != kind:
            raise PddlError(f"{where}: object {name!r} is declared twice, as {seen[name]!r} and as {kind!r}")
    arities = {name: len(arg_types) for name, arg_types in predicates}
    names = set(seen)  # once for every atom: a problem may declare tens of thousands of objects
    for part, atoms in (("initial atom", init), ("goal atom", goal)):
        for atom in sorted(atoms, key=str):
            check_atom(atom, arities, names, part, where, "a declared object or constant")


def _unique(names: list[str], what: str, where: str) -> None:
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise PddlError(f"{where}: {what} {repeated[0]!r} is declared more than once")
