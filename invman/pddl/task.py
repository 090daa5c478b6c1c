"""A typed STRIPS planning task (domain + problem) as plain frozen data."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

from invman.symbolic.structs import Atom, Literal, Operator

EQUALITY = "="  # the built-in predicate of :equality, evaluated on the objects, never a fact
_EITHER = "(either "


def either_type(names: list[str] | tuple[str, ...]) -> str:
    """The type name of ``(either a b)``, as PDDL writes it."""
    return _EITHER + " ".join(names) + ")"


def type_members(type_name: str) -> list[str]:
    """``(either a b)`` -> [a, b]; a plain type -> [type]."""
    if type_name.startswith(_EITHER):
        return type_name[len(_EITHER) : -1].split()
    return [type_name]


@dataclass(frozen=True)
class PlanningTask:
    """Types, predicates, operators, objects, initial atoms and goal literals."""

    domain_name: str
    problem_name: str
    types: tuple[tuple[str, str | None], ...]  # (type, parent or None)
    predicates: tuple[tuple[str, tuple[str, ...]], ...]  # (name, argument types)
    operators: tuple[Operator, ...]
    objects: tuple[tuple[str, str], ...]  # (name, type)
    init: frozenset[Atom]
    goal: tuple[Literal, ...]
    constants: tuple[tuple[str, str], ...] = ()  # the domain's (name, type); also among ``objects``

    @property
    def has_negations(self) -> bool:
        """Whether any precondition or goal literal is negative (an inequality ``not (= a b)`` is not)."""
        negative = [a for op in self.operators for a in op.pre_negative if a.predicate != EQUALITY]
        return bool(negative) or any(not g.positive and g.atom.predicate != EQUALITY for g in self.goal)

    def subtypes(self, type_name: str) -> set[str]:
        """``type_name`` and every type below it."""
        found = {type_name}
        changed = True
        while changed:
            changed = False
            for child, parent in self.types:
                if parent in found and child not in found:
                    found.add(child)
                    changed = True
        return found

    def objects_of(self, type_name: str) -> list[str]:
        """Objects whose type is ``type_name`` (or one of an ``either``'s) or a subtype (``object`` matches all)."""
        if type_name == "object":
            return [name for name, _ in self.objects]
        kinds = set().union(*(self.subtypes(member) for member in type_members(type_name)))
        return [name for name, kind in self.objects if set(type_members(kind)) & kinds]

    def groundings(self, arg_types: tuple[str, ...]) -> list[tuple[str, ...]]:
        """Every tuple of objects matching ``arg_types``."""
        return list(itertools.product(*(self.objects_of(t) for t in arg_types)))

    def with_goal(self, goal: tuple[Literal, ...]) -> PlanningTask:
        """The same task with another goal."""
        return replace(self, goal=goal)
