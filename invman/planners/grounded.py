"""Ground a PlanningTask into set-algebra STRIPS: facts, actions, reachability, plan simulation."""

from __future__ import annotations

from dataclasses import dataclass

from invman.errors import PlannerError
from invman.pddl.task import PlanningTask
from invman.structs import Atom, Literal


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
    """A grounded task: initial state, goal literals and all action instances."""

    init: frozenset[Atom]
    goal_positive: frozenset[Atom]
    goal_negative: frozenset[Atom]
    actions: tuple[GroundAction, ...]

    def satisfied(self, state: frozenset[Atom]) -> bool:
        """The goal holds in ``state``."""
        return self.goal_positive <= state and not (self.goal_negative & state)


def ground(task: PlanningTask) -> GroundTask:
    """Instantiate every operator over typed objects, pruning by static preconditions."""
    dynamic = {a.predicate for op in task.operators for a in op.add | op.delete}
    actions = []
    for op in task.operators:
        for args in task.groundings(tuple(t for _, t in op.parameters)):
            mapping = dict(zip((v for v, _ in op.parameters), args, strict=True))
            pre = frozenset(a.substitute(mapping) for a in op.pre)
            pre_neg = frozenset(a.substitute(mapping) for a in op.pre_negative)
            static_ok = all(a in task.init for a in pre if a.predicate not in dynamic) and not any(
                a in task.init for a in pre_neg if a.predicate not in dynamic
            )
            if not static_ok:
                continue
            name = "(" + " ".join((op.name, *args)) + ")"
            actions.append(
                GroundAction(
                    name,
                    pre,
                    pre_neg,
                    frozenset(a.substitute(mapping) for a in op.add),
                    frozenset(a.substitute(mapping) for a in op.delete),
                )
            )
    return GroundTask(
        init=task.init,
        goal_positive=frozenset(g.atom for g in task.goal if g.positive),
        goal_negative=frozenset(g.atom for g in task.goal if not g.positive),
        actions=tuple(actions),
    )


def unreachable_goals(task: PlanningTask, grounded: GroundTask | None = None) -> list[Literal]:
    """Goal literals that no action sequence can make true (delete-relaxed reachability).

    A positive literal is unreachable when no relaxed-reachable action adds it; a negative one when
    it holds initially and no relaxed-reachable action deletes it.
    """
    grounded = grounded or ground(task)
    reached = set(grounded.init)
    usable: list[GroundAction] = []
    changed = True
    while changed:
        changed = False
        for action in grounded.actions:
            if action not in usable and action.pre <= reached:
                usable.append(action)
                new = action.add - reached
                if new:
                    reached |= new
                changed = True
    deletable = {a for action in usable for a in action.delete}
    missing = []
    for lit in task.goal:
        if lit.positive and lit.atom not in reached:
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
