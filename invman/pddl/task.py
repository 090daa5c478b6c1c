"""A typed STRIPS planning task (domain + problem) as plain frozen data."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

from invman.structs import Atom, Literal, Operator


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

    @property
    def has_negations(self) -> bool:
        """Whether any precondition or goal literal is negative."""
        return any(op.pre_negative for op in self.operators) or any(not g.positive for g in self.goal)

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
        """Objects whose type is ``type_name`` or one of its subtypes (``object`` matches all)."""
        if type_name == "object":
            return [name for name, _ in self.objects]
        kinds = self.subtypes(type_name)
        return [name for name, kind in self.objects if kind in kinds]

    def groundings(self, arg_types: tuple[str, ...]) -> list[tuple[str, ...]]:
        """Every tuple of objects matching ``arg_types``."""
        return list(itertools.product(*(self.objects_of(t) for t in arg_types)))

    def with_goal(self, goal: tuple[Literal, ...]) -> PlanningTask:
        """The same task with another goal."""
        return replace(self, goal=goal)
