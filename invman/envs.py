"""Gymnasium ids for every task's residual env: ``invman/<Task>-Residual-v0`` and ``invman/Residual-v0``.

Gymnasium < 1.0 registers the ids itself on import, from the ``gymnasium.envs`` entry point
(pyproject.toml); 1.x loads no plugins, so there an id is found by naming this module in it
(gymnasium imports it first): ``gymnasium.make("invman.envs:invman/PushCube-Residual-v0")``, or
``import invman.envs`` once and then ``gymnasium.make("invman/PushCube-Residual-v0")``. The ids cover
the shipped tasks and those on ``$INVMAN_DOMAINS``; ``invman/Residual-v0`` takes ``task=`` (a name
or a folder). Every id takes ``reward=``, ``overrides=`` (``--set`` assignments), ``domains=`` and
``handoffs=`` (``invman.residual.make.make_residual_env``). A bad task or override raises
gymnasium's ``Error`` with invman's one-line message.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from invman.errors import InvmanError
from invman.tasks.config import load_task
from invman.tasks.search import available_tasks

NAMESPACE = "invman"


def env_id(task: str) -> str:
    """``pushcube`` -> ``invman/PushCube-Residual-v0``: the task's title (``[task] title``; by default its
    env id's spelling, ``PushCube-v1``, where that is the task's name)."""
    return f"{NAMESPACE}/{load_task(task).title}-Residual-v0"


def make(task: str | Path, **kwargs: Any) -> gym.Env:
    """The entry point every id names: invman's errors become gymnasium's, with invman's message."""
    from invman.residual.make import make_residual_env

    try:
        return make_residual_env(task, **kwargs)
    except InvmanError as exc:
        raise gym.error.Error(f"invman: {exc}") from exc
    except TypeError as exc:  # an unknown keyword
        raise gym.error.Error(
            f"invman: {exc}; the residual env takes task, reward, overrides, domains, handoffs, progress"
        ) from exc


def register_envs() -> None:
    """Register ``invman/Residual-v0`` and one id per task found (again: a call after ``$INVMAN_DOMAINS``
    changed adds the new tasks)."""
    ids: dict[str, dict[str, str]] = {f"{NAMESPACE}/Residual-v0": {}}
    for task in available_tasks():
        try:
            ids[env_id(task)] = {"task": task}
        except InvmanError:
            continue  # a task folder that does not load has no id; gymnasium.make(task=...) names its error
    for name, kwargs in ids.items():
        if name not in gym.registry:
            gym.register(id=name, entry_point="invman.envs:make", kwargs=kwargs, disable_env_checker=False)


register_envs()
