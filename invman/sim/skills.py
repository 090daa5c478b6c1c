"""The skills and primitives by name, a registry per task: invman's own, and a task folder's ``skills.py``
for the forward skills it demonstrates and the primitives its plans call.

A skill is a function ``(primitives, *scene_objects) -> PrimitiveResult``; its arguments are the scene
objects its PDDL parameters are bound to, in order. invman's own register below; a task folder that
needs another puts a ``skills.py`` beside its task.toml::

    from invman.sim.skills import skill

    @skill("nudge")
    def nudge(primitives, obj, pose):
        ...

It is imported (once a process) when the task's world is made, before any simulation; its skills are
that task's alone, so in a sweep one task's never run for another, and none may replace invman's own.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable, Collection
from pathlib import Path
from typing import Any

from invman.errors import ConfigError, InvmanError
from invman.tasks.config import TaskConfig

Skill = Callable[..., Any]  # (Primitives, *scene objects) -> PrimitiveResult


def _primitive(name: str) -> Skill:
    """The skill that runs the Primitives method ``name`` on its scene objects."""
    return lambda primitives, *objects: getattr(primitives, name)(*objects)


# invman's own skills are the Primitives methods of the same name; every task has them
BUILTIN_SKILLS: dict[str, Skill] = {
    name: _primitive(name)
    for name in (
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
    )
}
_TASK_SKILLS: dict[Path, dict[str, Skill]] = {}  # a task folder's skills.py -> what it registered (imported once)
_collecting: list[dict[str, Skill]] = []  # the registrations of the skills.py being imported now


def skill(name: str) -> Callable[[Skill], Skill]:
    """Register a skill under ``name`` (task.toml's [skills.NAME] and the PDDL actions use it) for the
    task whose ``skills.py`` is being imported: a task's skills belong to that task alone."""

    def register(function: Skill) -> Skill:
        if not _collecting:
            raise ConfigError(f"@skill({name!r}) registers a skill of a task folder's skills.py, as invman imports it")
        if name in BUILTIN_SKILLS:
            raise ConfigError(
                f"@skill({name!r}) would replace invman's own skill {name!r}; give the task's skill another name "
                f"(invman's are {sorted(BUILTIN_SKILLS)})"
            )
        _collecting[-1][name] = function
        return function

    return register


def _import_skills(path: Path) -> dict[str, Skill]:
    """What a task folder's skills.py registers; its errors, and a ``sys.exit``, name the file."""
    module_name = f"invman_task_skills_{abs(hash(str(path)))}"
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise ConfigError(f"{path}: cannot be imported as a Python module")
    module = importlib.util.module_from_spec(spec)
    _collecting.append({})
    try:
        spec.loader.exec_module(module)
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc
    except SystemExit as exc:
        raise ConfigError(
            f"{path} called sys.exit({exc.code!r}) while invman imported it; a skills.py registers skills"
        ) from None
    except Exception as exc:  # a user's module may raise anything while it loads
        raise ConfigError(f"{path}: failed to import: {type(exc).__name__}: {exc}") from exc
    finally:
        registered = _collecting.pop()
    return registered


def task_skills(config: TaskConfig) -> dict[str, Skill]:
    """invman's skills and the task folder's own (its skills.py, imported once a process), checked: every
    skill of task.toml has an implementation (the primitives' actions: ``check_primitives``)."""
    path = (config.directory / "skills.py").resolve()
    if path.is_file() and path not in _TASK_SKILLS:
        _TASK_SKILLS[path] = _import_skills(path)
    skills = {**BUILTIN_SKILLS, **_TASK_SKILLS.get(path, {})}
    missing = sorted(set(config.skills) - set(skills))
    if missing:
        raise ConfigError(
            f"{config.directory / 'task.toml'}: [skills.{missing[0]}] has no implementation; registered skills are "
            f"{sorted(skills)} (register more in {path} with @invman.sim.skills.skill)"
        )
    return skills


def check_primitives(config: TaskConfig, skills: dict[str, Skill], actions: Collection[str]) -> None:
    """Refuse a primitives.pddl action (``actions``, read by the symbolic side) that no skill implements."""
    unimplemented = sorted(set(actions) - set(skills))
    if unimplemented:
        raise ConfigError(
            f"{config.primitives_pddl}: action {unimplemented[0]!r} has no primitive; registered are {sorted(skills)}"
        )


def run_named(skills: dict[str, Skill], name: str, primitives: Any, args: tuple[str, ...]) -> Any:
    """Run the skill ``name`` of ``skills`` (a task's, ``task_skills``) on scene objects ``args``; a task's
    own skill that raises is named with its error."""
    if name not in skills:
        raise ConfigError(f"no skill {name!r}; registered skills are {sorted(skills)}")
    if name in BUILTIN_SKILLS:
        return skills[name](primitives, *args)
    try:
        return skills[name](primitives, *args)
    except (InvmanError, KeyboardInterrupt):
        raise
    except Exception as exc:  # the task's own code
        raise ConfigError(f"skill {name!r} of the task's skills.py raised {type(exc).__name__}: {exc}") from exc
