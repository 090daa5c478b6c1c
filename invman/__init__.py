"""invman: learn to undo robot skills with symbolic planning and a residual policy.

The public surface is ``invman.api``'s, re-exported here and imported on first use, so that
``import invman`` loads neither the simulator nor torch:

    task = invman.load_task("pushcube")
    operator = invman.extract(task)                      # from the task's committed demos
    files = invman.emit(task, "out")                     # out/domain.pddl, problem.pddl, bindings.json
    result = invman.plan(files["domain"], files["problem"], planner="pyperplan")
    episode = invman.run_episode(task, seed=0, policy=task.directory / "policy.zip")
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"
__all__ = [
    "emit",
    "evaluate",
    "extract",
    "fit",
    "ground",
    "load_task",
    "make_env",
    "make_learner",
    "plan",
    "list_planners",
    "record_demos",
    "report",
    "run_episode",
    "select",
    "sweep",
    "list_tasks",
    "train",
]

if TYPE_CHECKING:
    from invman.api import (
        emit,
        evaluate,
        extract,
        fit,
        ground,
        list_planners,
        list_tasks,
        load_task,
        make_env,
        make_learner,
        plan,
        record_demos,
        report,
        run_episode,
        select,
        sweep,
        train,
    )


def __getattr__(name: str) -> Any:
    if name in __all__:
        from invman import api

        return getattr(api, name)
    raise AttributeError(f"module 'invman' has no attribute {name!r}; its public names are {__all__}")
