"""The part of a ground task a search needs: static facts decided once, irrelevant facts and actions dropped.

A blind search visits every combination of the facts it keeps, so facts no goal depends on multiply
its states for nothing (pyperplan's breadth-first search visits 2 074 states of satellite task02
after its grounder drops them; with them kept it is hundreds of thousands). As pyperplan's grounder
and Fast Downward's translator do, before the search:

- a fact that holds initially and that no action deletes always holds: it leaves the states and the
  preconditions, and an action that needs it absent never applies; a fact that no action adds and
  that does not hold initially never holds: it leaves the negative preconditions;
- an effect that changes nothing where its action applies leaves the action: adding one of its
  preconditions, deleting a fact it also adds (as pyperplan's grounder: without it an action that
  takes and gives back a resource, as rovers' ``communicate_*`` with ``channel_free``, stays
  relevant through it);
- backward relevance: the goal's facts are relevant, and so is every precondition of an action with
  a relevant effect, to a fixpoint; irrelevant effects are dropped, and then the actions left with
  no effect, which no shortest plan needs;
- actions identical in what is left are kept once, the first by name.

No shortest plan gets longer: an action that changes only irrelevant facts can be left out of any
plan, and the goal's own facts are relevant by definition. The goal literals that no action reaches
are split off before (``unreachable_goals`` on the full task), and a plan is checked on the full task.
"""

from __future__ import annotations

from invman.planners.grounded import GroundAction, GroundTask
from invman.symbolic.structs import Atom


def relevant_part(task: GroundTask) -> GroundTask:
    """``task`` with the static facts decided and every fact and action no goal depends on removed."""
    added = {atom for action in task.actions for atom in action.add}
    deleted = {atom for action in task.actions for atom in action.delete}
    always = {atom for atom in task.init if atom not in deleted}
    never = {atom for atom in task.goal_negative | {a for action in task.actions for a in action.pre_negative}}
    never = {atom for atom in never if atom not in added and atom not in task.init}
    # an effect that changes nothing where the action applies is none: adding a precondition (it
    # holds already), deleting what the action adds (STRIPS adds it)
    actions = [
        GroundAction(
            action.name,
            action.pre - always,
            action.pre_negative - never,
            action.add - always - action.pre,
            action.delete - action.add,
        )
        for action in task.actions
        if not (action.pre_negative & always)
    ]
    goal_positive = task.goal_positive - always
    goal_negative = task.goal_negative - never
    relevant = set(goal_positive | goal_negative)
    while True:
        before = len(relevant)
        for action in actions:
            if (action.add & relevant) or (action.delete & relevant):
                relevant |= action.pre
                relevant |= action.pre_negative
        if len(relevant) == before:
            break
    kept: dict[tuple[frozenset[Atom], ...], GroundAction] = {}
    for action in actions:  # in name order: the first of identical actions stays
        add, delete = action.add & relevant, action.delete & relevant
        if not add and not delete:
            continue
        key = (action.pre, action.pre_negative, add, delete)
        kept.setdefault(key, GroundAction(action.name, action.pre, action.pre_negative, add, delete))
    return GroundTask(
        init=frozenset(task.init & relevant),
        goal_positive=frozenset(goal_positive),
        goal_negative=frozenset(goal_negative),
        actions=tuple(kept.values()),
        reachable=frozenset(task.reachable & relevant),
    )
