"""The skills and primitives by name: one registry for the forward skills a task demonstrates and the
primitives its plans call, extended by a task folder's own ``skills.py``.

A skill is a function ``(primitives, *scene_objects) -> PrimitiveResult``; its arguments are the scene
objects its PDDL parameters are bound to, in order. invman's own register below; a task folder that
needs another puts a ``skills.py`` beside its task.toml::

    from invman.sim.skills import skill

    @skill("nudge")
    def nudge(primitives, obj, pose):
        ...

It is imported when the task's world is made, before any simulation.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from invman.config import TaskConfig
from invman.errors import ConfigError

Skill = Callable[..., Any]  # (Primitives, *scene objects) -> PrimitiveResult
SKILLS: dict[str, Skill] = {}


def skill(name: str) -> Callable[[Skill], Skill]:
    """Register a skill under ``name`` (the name task.toml's [skills.NAME] and the PDDL actions use)."""

    def register(function: Skill) -> Skill:
        SKILLS[name] = function
        return function

    return register


def _primitive(name: str) -> Skill:
    """The skill that runs the Primitives method ``name`` on its scene objects."""
    return lambda primitives, *objects: getattr(primitives, name)(*objects)


# invman's own skills are the Primitives methods of the same name
for _name in (
    "push",
    "pull",
    "pick",
    "place",
    "put",
    "lift_to",
    "stack",
    "unstack",
    "place_beside",
    "stack_on_pair",
    "lift_off_pair",
    "pick_beside",
):
    SKILLS[_name] = _primitive(_name)


def load_task_skills(config: TaskConfig) -> None:
    """Import the task folder's skills.py (once), then check every skill and primitive has an implementation."""
    path = config.directory / "skills.py"
    if path.is_file():
        module_name = f"invman_task_skills_{abs(hash(str(path.resolve())))}"
        if module_name not in sys.modules:
            spec = importlib.util.spec_from_file_location(module_name, path)
            if spec is None or spec.loader is None:
                raise ConfigError(f"{path}: cannot be imported as a Python module")
            module = importlib.util.module_from_spec(spec)
            sys.modules[module_name] = module
            try:
                spec.loader.exec_module(module)
            except Exception as exc:  # a user's module may raise anything while it loads
                del sys.modules[module_name]
                raise ConfigError(f"{path}: failed to import: {type(exc).__name__}: {exc}") from exc
    missing = sorted(set(config.skills) - set(SKILLS))
    if missing:
        raise ConfigError(
            f"{config.directory / 'task.toml'}: [skills.{missing[0]}] has no implementation; registered skills are "
            f"{sorted(SKILLS)} (register more in {path} with @invman.sim.skills.skill)"
        )
    actions = _action_names(config.primitives_pddl)
    unimplemented = sorted(set(actions) - set(SKILLS))
    if unimplemented:
        raise ConfigError(
            f"{config.primitives_pddl}: action {unimplemented[0]!r} has no primitive; registered are {sorted(SKILLS)}"
        )


def run_named(name: str, primitives: Any, args: tuple[str, ...]) -> Any:
    """Run the skill ``name`` on scene objects ``args``."""
    if name not in SKILLS:
        raise ConfigError(f"no skill {name!r}; registered skills are {sorted(SKILLS)}")
    return SKILLS[name](primitives, *args)


def _action_names(path: Path) -> list[str]:
    """The ``(:action NAME`` of a primitives file (a scan: the simulator side does not parse PDDL)."""
    if not path.is_file():
        raise ConfigError(f"{path}: the task's primitives.pddl is missing; write the primitive schemas there")
    text = re.sub(r";[^\n]*", " ", path.read_text(encoding="utf-8"))
    return [name.lower() for name in re.findall(r"\(\s*:action\s+([^\s()]+)", text, re.IGNORECASE)]
