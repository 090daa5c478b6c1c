"""A plan checked by code that shares nothing with invman's grounding: pyperplan's own PDDL parser and
grounder replay it step by step, on the user's files where they are the task planned on (no goal
split off, no negation to compile), else on the task as invman writes it.

It is the second check of every plan of a planner that is not pyperplan (invman's own simulation on
its ground task is the first), where the task is within pyperplan's language (typed STRIPS, constants,
either types; negations compiled away first, since the compiled task has the same plans). It costs a
few milliseconds to import where unified-planning's validator costs ~0.4 s, which is most of a short
``invman plan`` call (results/NOTES.md, "The built-in bfs searches the relevant part").
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from invman.errors import PlannerError
from invman.pddl.task import PlanningTask

NAME = "pyperplan:replay"
LANGUAGE = frozenset({"strips", "typing", "constants", "either-types", "negative-preconditions"})


def replays(features: frozenset[str]) -> bool:
    """Whether pyperplan reads a task of these features (after compiling its negations)."""
    return features <= LANGUAGE


def replay(task: PlanningTask, plan: list[str], files: tuple[Path, Path] | None = None) -> None:
    """Replay ``plan`` with pyperplan on ``files`` where they are ``task`` as the user wrote it (and
    pyperplan's parser reads them), else on ``task`` written out; raise PlannerError naming the first
    step that fails."""
    import logging

    from pyperplan.grounding import ground
    from pyperplan.pddl.parser import Parser

    logging.getLogger("root").disabled = True  # pyperplan logs its grounding at INFO on the root logger
    try:
        problem = None
        if files is not None:
            try:
                problem = _parsed(Parser, files)
            except Exception:  # noqa: BLE001 (syntax invman reads and pyperplan's parser does not: the task written out)
                problem = None
        if problem is None:
            import tempfile

            from invman.pddl.negation import compile_negations
            from invman.pddl.writer import write_pddl

            with tempfile.TemporaryDirectory(prefix="invman-replay-") as folder:
                written = write_pddl(compile_negations(task) if task.has_negations else task, Path(folder))
                problem = _parsed(Parser, written)
        grounded = ground(problem, remove_statics_from_initial_state=False, remove_irrelevant_operators=False)
    finally:
        logging.getLogger("root").disabled = False
    operators = {op.name: op for op in grounded.operators}
    state = grounded.initial_state
    for index, step in enumerate(plan):
        operator = operators.get(step)
        if operator is None:
            raise PlannerError(
                f"plan {plan} fails pyperplan's replay: step {index + 1} {step} is no action of the task"
            )
        if not operator.applicable(state):
            missing = sorted(operator.preconditions - state)
            raise PlannerError(f"plan {plan} fails pyperplan's replay: step {index + 1} {step} needs {missing}")
        state = operator.apply(state)
    if not grounded.goal_reached(state):
        raise PlannerError(
            f"plan {plan} fails pyperplan's replay: the goal {sorted(grounded.goals - state)} is not reached"
        )


def _parsed(parser_class: Any, files: tuple[Path, Path]) -> Any:
    """pyperplan's problem of the two files."""
    parser = parser_class(str(files[0]), str(files[1]))
    return parser.parse_problem(parser.parse_domain())
