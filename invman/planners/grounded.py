"""Ground a PlanningTask by relaxed reachability into set-algebra STRIPS; simulate plans on it.

Only actions whose positive preconditions can all become true are instantiated (as Fast Downward's
translator and pyperplan's grounder do): a fixpoint over the reached facts, each round joining the
preconditions of every operator against them with at least one fact new since the round before
(semi-naive evaluation). Memory grows with the reachable ground actions, not with the product of
the objects. Negative preconditions on changing predicates are ignored while grounding (the
relaxation) and kept in the ground actions; those on static predicates and (in)equalities are
decided here, once.
"""

from __future__ import annotations

import itertools
import time
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass

from invman.errors import PlannerError
from invman.pddl.task import EQUALITY, PlanningTask
from invman.symbolic.structs import Atom, Literal, Operator

Binding = dict[str, str]


@dataclass(frozen=True)
class GroundAction:
    """One action instance: positive and negative preconditions, add and delete sets."""

    name: str
    pre: frozenset[Atom]
    pre_negative: frozenset[Atom]
    add: frozenset[Atom]
    delete: frozenset[Atom]

    def applicable(self, state: frozenset[Atom]) -> bool:
        """Preconditions hold in ``state``."""
        return self.pre <= state and not (self.pre_negative & state)

    def apply(self, state: frozenset[Atom]) -> frozenset[Atom]:
        """Successor state (deletes first, then adds, as in PDDL)."""
        return (state - self.delete) | self.add


@dataclass(frozen=True)
class GroundTask:
    """A grounded task: initial state, goal literals, the reachable action instances and facts."""

    init: frozenset[Atom]
    goal_positive: frozenset[Atom]
    goal_negative: frozenset[Atom]
    actions: tuple[GroundAction, ...]
    reachable: frozenset[Atom] = frozenset()  # every fact some relaxed action sequence makes true

    def satisfied(self, state: frozenset[Atom]) -> bool:
        """The goal holds in ``state``."""
        return self.goal_positive <= state and not (self.goal_negative & state)

    def with_goal(self, goal: tuple[Literal, ...]) -> GroundTask:
        """The same ground actions with another goal (e.g. without its unreachable literals)."""
        return GroundTask(
            self.init,
            frozenset(g.atom for g in goal if g.positive),
            frozenset(g.atom for g in goal if not g.positive),
            self.actions,
            self.reachable,
        )


class _Facts:
    """Reached facts, indexed by predicate and by (predicate, position, object) for the joins."""

    def __init__(self) -> None:
        self.by_predicate: dict[str, set[tuple[str, ...]]] = defaultdict(set)
        self.by_argument: dict[tuple[str, int, str], list[tuple[str, ...]]] = defaultdict(list)

    def add(self, atom: Atom) -> bool:
        known = self.by_predicate[atom.predicate]
        if atom.args in known:
            return False
        known.add(atom.args)
        for position, value in enumerate(atom.args):
            self.by_argument[(atom.predicate, position, value)].append(atom.args)
        return True

    def matching(self, atom: Atom, binding: Binding) -> Iterator[tuple[str, ...]]:
        """Facts of ``atom``'s predicate that agree with ``binding`` and its constants."""
        fixed = [(i, binding.get(a, a)) for i, a in enumerate(atom.args) if not a.startswith("?") or a in binding]
        if not fixed:
            yield from list(self.by_predicate.get(atom.predicate, ()))
            return
        buckets = [self.by_argument.get((atom.predicate, i, v), []) for i, v in fixed]
        smallest = min(buckets, key=len)
        for args in list(smallest):
            if all(args[i] == v for i, v in fixed):
                yield args


class _Schema:
    """An operator prepared for grounding: parameter domains, the joinable and the decided preconditions."""

    def __init__(self, op: Operator, task: PlanningTask, static: set[str]) -> None:
        self.op = op
        self.variables = [v for v, _ in op.parameters]
        self.domains = {v: set(task.objects_of(t)) for v, t in op.parameters}
        self.join = [a for a in sorted(op.pre) if a.predicate != EQUALITY]
        self.equal = [a for a in op.pre if a.predicate == EQUALITY]
        self.unequal = [a for a in op.pre_negative if a.predicate == EQUALITY]
        self.static_absent = [a for a in op.pre_negative if a.predicate in static]
        self.dynamic_absent = [a for a in op.pre_negative if a.predicate != EQUALITY and a.predicate not in static]
        self.free = [v for v in self.variables if not any(v in a.args for a in self.join)]
        self.static_pre = {a for a in self.join if a.predicate in static}

    def bindings(self, facts: _Facts, delta: _Facts | None) -> Iterator[Binding]:
        """Bindings of the joinable preconditions over ``facts``, at least one from ``delta`` (None: any)."""
        if not self.join:
            if delta is None:
                yield {}
            return
        for first in range(len(self.join)) if delta is not None else [None]:
            if first is None:
                yield from self._extend({}, list(range(len(self.join))), facts, facts)
                continue
            assert delta is not None
            rest = [i for i in range(len(self.join)) if i != first]
            for binding in self._match({}, self.join[first], delta):
                yield from self._extend(binding, rest, facts, facts)

    def _match(self, binding: Binding, atom: Atom, source: _Facts) -> Iterator[Binding]:
        for args in source.matching(atom, binding):
            extended = dict(binding)
            for variable, value in zip(atom.args, args, strict=True):
                if variable.startswith("?") and (
                    value not in self.domains[variable] or extended.setdefault(variable, value) != value
                ):
                    break
            else:
                yield extended

    def _extend(self, binding: Binding, remaining: list[int], facts: _Facts, source: _Facts) -> Iterator[Binding]:
        """Join the remaining preconditions, the one with the most bound arguments first."""
        if not remaining:
            yield binding
            return
        best = max(remaining, key=lambda i: sum(1 for a in self.join[i].args if not a.startswith("?") or a in binding))
        rest = [i for i in remaining if i != best]
        for extended in self._match(binding, self.join[best], source):
            yield from self._extend(extended, rest, facts, facts)

    def complete(self, binding: Binding) -> Iterator[Binding]:
        """``binding`` with every free parameter enumerated over its type."""
        if not self.free:
            yield binding
            return
        for values in itertools.product(*(sorted(self.domains[v]) for v in self.free)):
            yield {**binding, **dict(zip(self.free, values, strict=True))}

    def instantiate(self, binding: Binding, init: frozenset[Atom]) -> GroundAction | None:
        """The ground action, or None where an (in)equality or a static negative precondition fails."""

        def value(arg: str) -> str:
            return binding.get(arg, arg)

        if any(value(a.args[0]) != value(a.args[1]) for a in self.equal):
            return None
        if any(value(a.args[0]) == value(a.args[1]) for a in self.unequal):
            return None
        if any(a.substitute(binding) in init for a in self.static_absent):
            return None
        args = tuple(binding[v] for v in self.variables)
        return GroundAction(
            "(" + " ".join((self.op.name, *args)) + ")",
            frozenset(a.substitute(binding) for a in self.join if a not in self.static_pre),
            frozenset(a.substitute(binding) for a in self.dynamic_absent),
            frozenset(a.substitute(binding) for a in self.op.add),
            frozenset(a.substitute(binding) for a in self.op.delete),
        )


def ground(task: PlanningTask, deadline: float | None = None) -> GroundTask:
    """Instantiate the relaxed-reachable actions of ``task``; past ``deadline`` (monotonic) raise."""
    static = {name for name, _ in task.predicates} - {a.predicate for op in task.operators for a in op.add | op.delete}
    schemas = [_Schema(op, task, static) for op in task.operators]
    facts = _Facts()
    for atom in task.init:
        facts.add(atom)
    actions: dict[str, GroundAction] = {}
    delta: _Facts | None = None  # None in the first round: every binding is new
    checked = 0
    while True:
        if deadline is not None and time.monotonic() > deadline:
            raise PlannerError(
                f"grounding ran out of the --timeout after {len(actions)} actions; "
                "a planner that grounds on its own (up:fast-downward) may be faster"
            )
        fresh = _Facts()
        for schema in schemas:
            for partial in schema.bindings(facts, delta):
                for binding in schema.complete(partial):
                    checked += 1
                    if deadline is not None and checked % 4096 == 0 and time.monotonic() > deadline:
                        raise PlannerError(
                            f"grounding ran out of the --timeout after {len(actions)} actions; "
                            "a planner that grounds on its own (up:fast-downward) may be faster"
                        )
                    key = schema.op.name + "\0" + "\0".join(binding[v] for v in schema.variables)
                    if key in actions:
                        continue
                    action = schema.instantiate(binding, task.init)
                    if action is None:
                        continue
                    actions[key] = action
                    for atom in action.add:
                        if atom.args not in facts.by_predicate[atom.predicate]:
                            fresh.add(atom)
        if not fresh.by_predicate:
            break
        for atom_args in [(p, a) for p, args in fresh.by_predicate.items() for a in args]:
            facts.add(Atom(*atom_args))
        delta = fresh
    reachable = frozenset(Atom(p, a) for p, args in facts.by_predicate.items() for a in args)
    return GroundTask(
        init=task.init,
        goal_positive=frozenset(g.atom for g in task.goal if g.positive),
        goal_negative=frozenset(g.atom for g in task.goal if not g.positive),
        # sorted by name: found in the order of hashed sets, the actions would come in an order that
        # changes with PYTHONHASHSEED, and a search that keeps the first of equally short plans
        # would pick another plan in every process
        actions=tuple(sorted(actions.values(), key=lambda action: action.name)),
        reachable=reachable,
    )


def unreachable_goals(task: PlanningTask, grounded: GroundTask) -> list[Literal]:
    """Goal literals that no action sequence can make true (delete-relaxed reachability).

    A positive literal is unreachable when no relaxed-reachable action adds it (nor does it hold
    initially); a negative one when it holds initially and no reachable action deletes it.
    """
    deletable = {a for action in grounded.actions for a in action.delete}
    missing = []
    for lit in task.goal:
        if lit.atom.predicate == EQUALITY:
            holds = lit.atom.args[0] == lit.atom.args[1]
            if holds != lit.positive:
                missing.append(lit)
        elif lit.positive and lit.atom not in grounded.reachable:
            missing.append(lit)
        elif not lit.positive and lit.atom in grounded.init and lit.atom not in deletable:
            missing.append(lit)
    return missing


def simulate(grounded: GroundTask, plan: list[str]) -> frozenset[Atom]:
    """Run ``plan`` (step strings like ``(pick cube goal)``) from the initial state; raise if a step fails."""
    by_name = {a.name: a for a in grounded.actions}
    state = grounded.init
    for index, step in enumerate(plan):
        key = "(" + " ".join(step.strip("() ").lower().split()) + ")"
        action = by_name.get(key)
        if action is None:
            raise PlannerError(f"plan step {index + 1} {step!r} is not an action of the domain")
        if not action.applicable(state):
            raise PlannerError(f"plan step {index + 1} {step!r} is not applicable: its preconditions fail")
        state = action.apply(state)
    return state
