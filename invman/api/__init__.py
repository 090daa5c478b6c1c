"""invman's public Python surface, one function a step of the pipeline; ``invman`` re-exports it and the
command line is a thin layer over it.

Each function takes plain values (a task name or folder, paths, seeds) or what an earlier one returned,
and raises ``invman.errors.InvmanError`` subclasses naming a bad value. Simulation, torch and
stable-baselines3 are imported when a function needs them, never by ``import invman``.
"""

from invman.api.episodes import (
    evaluate,
    make_env,
    make_learner,
    policies_act_as_set,
    report,
    reward_names,
    reward_variant,
    run_episode,
    select,
    sweep,
    train,
)
from invman.api.symbolic import (
    demos_task,
    emit,
    extract,
    fit,
    ground,
    list_planners,
    list_tasks,
    load_task,
    plan,
    record_demos,
)
from invman.evaluation.method_names import METHOD_NAMES, method_name
from invman.planners.registry import NAME_FORMS as PLANNER_NAME_FORMS

__all__ = [
    "METHOD_NAMES",
    "PLANNER_NAME_FORMS",
    "demos_task",
    "emit",
    "evaluate",
    "extract",
    "fit",
    "ground",
    "load_task",
    "make_env",
    "make_learner",
    "method_name",
    "plan",
    "list_planners",
    "policies_act_as_set",
    "record_demos",
    "report",
    "reward_names",
    "reward_variant",
    "run_episode",
    "select",
    "sweep",
    "list_tasks",
    "train",
]
