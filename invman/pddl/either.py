"""Compile ``either`` types away, for models without them (unified-planning): one operator copy per member type.

An operator whose parameter ``?x`` has type ``(either a b)`` becomes ``op`` with ``?x - a`` and
``op--b`` with ``?x - b`` (one copy per combination of members); predicate arguments of an ``either``
type become ``object``. A plan over the copies maps back by dropping the suffix, and a plan over the
original operators maps to the copies by the types of its objects.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

from invman.errors import PddlError
from invman.pddl.task import PlanningTask, type_members
from invman.symbolic.structs import Operator

SUFFIX = "--"


def has_either(task: PlanningTask) -> bool:
    """Whether any parameter, predicate argument or object has an ``either`` type."""
    kinds = [t for op in task.operators for _, t in op.parameters]
    kinds += [t for _, args in task.predicates for t in args] + [k for _, k in task.objects]
    return any(len(type_members(k)) > 1 for k in kinds)


def compile_either(task: PlanningTask) -> PlanningTask:
    """The same task without ``either`` types (objects of an ``either`` type cannot be compiled)."""
    odd = [name for name, kind in task.objects if len(type_members(kind)) > 1]
    if odd:
        raise PddlError(f"objects {odd[:3]} have an either type; only parameters and predicates may")
    operators: list[Operator] = []
    for op in task.operators:
        choices = [type_members(t) for _, t in op.parameters]
        for index, combination in enumerate(itertools.product(*choices)):
            parameters = tuple((v, t) for (v, _), t in zip(op.parameters, combination, strict=True))
            split = any(len(c) > 1 for c in choices)
            name = op.name if index == 0 or not split else op.name + SUFFIX + "-".join(combination)
            operators.append(replace(op, name=name, parameters=parameters))
    predicates = tuple(
        (name, tuple("object" if len(type_members(t)) > 1 else t for t in args)) for name, args in task.predicates
    )
    return replace(task, operators=tuple(operators), predicates=predicates)


def original_step(step: str) -> str:
    """``(op--b x y)`` -> ``(op x y)``."""
    name, *args = step.strip("()").split()
    return "(" + " ".join((name.split(SUFFIX)[0], *args)) + ")"


def compiled_step(task: PlanningTask, compiled: PlanningTask, step: str) -> str:
    """The copy of ``step``'s operator in ``compiled`` whose parameter types its objects have."""
    name, *args = step.strip("()").split()
    for op in compiled.operators:
        if op.name.split(SUFFIX)[0] != name or len(op.parameters) != len(args):
            continue
        if all(a in task.objects_of(t) for a, (_, t) in zip(args, op.parameters, strict=True)):
            return "(" + " ".join((op.name, *args)) + ")"
    return step
