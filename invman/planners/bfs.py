"""Built-in breadth-first search over grounded STRIPS states: shortest plans."""

from __future__ import annotations

import time
from collections import deque

from invman.errors import PlannerError
from invman.planners.grounded import GroundTask
from invman.runtime import interrupt

MAX_FACTS = 50_000_000  # facts held over all stored states, ~2 GB: beyond it the machine would swap


def breadth_first_search(task: GroundTask, timeout_s: float = 60.0, max_states: int = 2_000_000) -> list[str] | None:
    """Return a shortest plan as step strings, or None when the goal cannot be reached.

    The clock is read inside an expansion too: with 20 000 objects one state has 20 000 successors of
    20 000 facts each, so one expansion alone can take minutes.
    """
    start = time.monotonic()
    if task.satisfied(task.init):
        return []
    parents: dict[frozenset, tuple[frozenset, str] | None] = {task.init: None}
    frontier = deque([task.init])
    expanded = 0
    while frontier:
        state = frontier.popleft()
        expanded += 1
        for index, action in enumerate(task.actions):
            if index % 256 == 255:
                _within_limits(start, timeout_s, len(parents), len(state))
            if not action.applicable(state):
                continue
            successor = action.apply(state)
            if successor in parents:
                continue
            parents[successor] = (state, action.name)
            if task.satisfied(successor):
                plan = []
                node: frozenset = successor
                while parents[node] is not None:
                    previous, name = parents[node]  # type: ignore[misc]
                    plan.append(name)
                    node = previous
                return plan[::-1]
            frontier.append(successor)
        if expanded % 1024 == 0:
            interrupt.check()  # a safe point for Ctrl-C and SIGTERM in a long search
        if len(parents) > max_states:
            raise PlannerError(f"bfs gave up after {max_states} states; try pyperplan:gbf or up:fast-downward")
        _within_limits(start, timeout_s, len(parents), len(state))
    return None


def _within_limits(start: float, timeout_s: float, states: int, facts: int) -> None:
    """Raise when the search ran past its time or would hold more than MAX_FACTS facts."""
    if time.monotonic() - start > timeout_s:
        raise PlannerError(f"bfs timed out after {timeout_s:.0f} s ({states} states)")
    if states * facts > MAX_FACTS:
        raise PlannerError(
            f"bfs gave up after {states} states of {facts} facts ({MAX_FACTS} facts held at most); "
            "try pyperplan:gbf or up:fast-downward"
        )
