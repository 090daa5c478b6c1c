"""Compile negative preconditions and goals away: a complement predicate ``not_P`` kept by every action.

For planners without ``:negative-preconditions`` (pyperplan, and Fast Downward's translator, which
blows up on native negative goals): every action that adds P deletes not_P and vice versa, and the
initial state holds not_P for every grounding where P is false.
"""

from __future__ import annotations

from dataclasses import replace

from invman.pddl.task import EQUALITY, PlanningTask
from invman.symbolic.structs import Atom, Literal

PREFIX = "not_"


def complement(atom: Atom) -> Atom:
    """``not_P(args)`` for ``P(args)``."""
    return Atom(PREFIX + atom.predicate, atom.args)


def compile_negations(task: PlanningTask) -> PlanningTask:
    """Return an equivalent task with no negative precondition or goal literal."""
    negated = {a.predicate for op in task.operators for a in op.pre_negative}
    negated |= {g.atom.predicate for g in task.goal if not g.positive}
    negated.discard(EQUALITY)  # an inequality is decided on the objects, not kept as a fact
    if not negated:
        return task
    existing = {name for name, _ in task.predicates}
    clash = sorted(PREFIX + n for n in negated if PREFIX + n in existing)
    if clash:
        from invman.errors import PddlError

        raise PddlError(f"cannot compile negations: predicate name(s) {clash} already exist")
    operators = []
    for op in task.operators:
        add = set(op.add) | {complement(a) for a in op.delete if a.predicate in negated}
        delete = set(op.delete) | {complement(a) for a in op.add if a.predicate in negated}
        pre = set(op.pre) | {complement(a) for a in op.pre_negative if a.predicate != EQUALITY}
        inequalities = frozenset(a for a in op.pre_negative if a.predicate == EQUALITY)
        operators.append(
            replace(op, pre=frozenset(pre), add=frozenset(add), delete=frozenset(delete), pre_negative=inequalities)
        )
    signatures = dict(task.predicates)
    init = set(task.init)
    for name in sorted(negated):
        for args in task.groundings(signatures[name]):
            if Atom(name, args) not in task.init:
                init.add(Atom(PREFIX + name, args))
    goal = tuple(g if g.positive or g.atom.predicate == EQUALITY else Literal(complement(g.atom)) for g in task.goal)
    predicates = task.predicates + tuple((PREFIX + n, signatures[n]) for n in sorted(negated))
    return replace(task, predicates=predicates, operators=tuple(operators), init=frozenset(init), goal=goal)
