"""Built-in breadth-first search over grounded STRIPS states: shortest plans.

The search runs on the task's relevant part (``relevance.py``, which the planner template applies)
with states as integers, one bit a fact: a state costs a few dozen bytes instead of a frozenset of
atoms, and hashing, testing and applying an action are a handful of integer operations. Successors
come from an index of the actions by one precondition each (the least common one), so an expansion
looks at the actions whose index fact holds, not at every action of the task.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Iterable

from invman.errors import PlannerError
from invman.planners.grounded import GroundTask
from invman.runtime import interrupt
from invman.symbolic.structs import Atom

# the bytes the stored states may take, ~2 GB: beyond it the machine would swap
MAX_BYTES = 2_000_000_000
STATE_OVERHEAD = 150  # bytes a stored state costs beyond its bits: the int, its dict entry, its parent


class CompactTask:
    """A ground task over integer states: per action its precondition, absence, add and delete masks."""

    def __init__(self, task: GroundTask) -> None:
        facts = sorted(
            set(task.init)
            | task.goal_positive
            | task.goal_negative
            | {
                atom
                for action in task.actions
                for atom in action.pre | action.pre_negative | action.add | action.delete
            }
        )
        self.bit = {atom: 1 << index for index, atom in enumerate(facts)}
        self.facts = len(facts)
        self.init = self.mask(task.init)
        self.goal = self.mask(task.goal_positive)
        self.goal_absent = self.mask(task.goal_negative)
        self.names = [action.name for action in task.actions]
        self.pre = [self.mask(action.pre) for action in task.actions]
        self.absent = [self.mask(action.pre_negative) for action in task.actions]
        self.keep = [~self.mask(action.delete) for action in task.actions]
        self.add = [self.mask(action.add) for action in task.actions]
        # each action under its least common precondition; those with none are tried in every state
        counts: dict[int, int] = {}
        for pre in self.pre:
            for bit in _bits(pre):
                counts[bit] = counts.get(bit, 0) + 1
        self.by_fact: dict[int, list[int]] = {}
        self.unconditional: list[int] = []
        for index, pre in enumerate(self.pre):
            bits = list(_bits(pre))
            if bits:
                self.by_fact.setdefault(min(bits, key=lambda b: (counts[b], b)), []).append(index)
            else:
                self.unconditional.append(index)
        for indices in self.by_fact.values():
            indices.sort()
        self.indexed = self.mask(())
        for bit in self.by_fact:
            self.indexed |= bit

    def mask(self, atoms: Iterable[Atom]) -> int:
        """The bits of ``atoms``."""
        value = 0
        for atom in atoms:
            value |= self.bit[atom]
        return value

    def satisfied(self, state: int) -> bool:
        """The goal holds in ``state``."""
        return state & self.goal == self.goal and not state & self.goal_absent

    def candidates(self, state: int) -> list[int]:
        """The actions whose index fact holds in ``state`` (or that need none), in name order."""
        found = list(self.unconditional)
        for bit in _bits(state & self.indexed):
            found.extend(self.by_fact[bit])
        found.sort()
        return found


def _bits(value: int) -> Iterable[int]:
    while value:
        low = value & -value
        yield low
        value ^= low


def breadth_first_search(
    task: GroundTask, timeout_s: float = 60.0, stats: dict[str, int] | None = None
) -> list[str] | None:
    """Return a shortest plan as step strings, or None when the goal cannot be reached.

    Of equally short plans it returns the first in the order of the actions' names, breadth first.
    ``stats``, where given, receives the states ``expanded`` and ``generated`` (for benchmarks).
    The clock is read inside an expansion too: with 20 000 objects one state has 20 000 successors,
    so one expansion alone can take minutes.
    """
    start = time.monotonic()
    compact = CompactTask(task)
    if compact.satisfied(compact.init):
        return []
    state_bytes = STATE_OVERHEAD + compact.facts // 8
    pre, absent, keep, add = compact.pre, compact.absent, compact.keep, compact.add
    parents: dict[int, tuple[int, int] | None] = {compact.init: None}
    frontier = deque([compact.init])
    expanded = 0
    try:
        while frontier:
            state = frontier.popleft()
            expanded += 1
            for count, index in enumerate(compact.candidates(state)):
                if count % 256 == 255:
                    _within_limits(start, timeout_s, len(parents), compact.facts, state_bytes)
                needed = pre[index]
                if state & needed != needed or state & absent[index]:
                    continue
                successor = (state & keep[index]) | add[index]
                if successor in parents:
                    continue
                parents[successor] = (state, index)
                if compact.satisfied(successor):
                    return _plan(parents, successor, compact.names)
                frontier.append(successor)
            if expanded % 1024 == 0:
                interrupt.check()  # a safe point for Ctrl-C and SIGTERM in a long search
                _within_limits(start, timeout_s, len(parents), compact.facts, state_bytes)
        return None
    finally:
        if stats is not None:  # counted once, at the end: not on the search's hot path
            stats.update(expanded=expanded, generated=len(parents) - 1)


def _plan(parents: dict[int, tuple[int, int] | None], state: int, names: list[str]) -> list[str]:
    plan = []
    link = parents[state]
    while link is not None:
        previous, index = link
        plan.append(names[index])
        link = parents[previous]
    return plan[::-1]


def _within_limits(start: float, timeout_s: float, states: int, facts: int, state_bytes: int) -> None:
    """Raise when the search ran past its time or its states would take more than MAX_BYTES."""
    if time.monotonic() - start > timeout_s:
        raise PlannerError(f"bfs timed out after {timeout_s:.0f} s ({states} states)")
    if states * state_bytes > MAX_BYTES:
        raise PlannerError(
            f"bfs gave up after {states} states of {facts} relevant facts ({MAX_BYTES / 1e9:.0f} GB of states "
            "held at most); try pyperplan:gbf or up:fast-downward"
        )
