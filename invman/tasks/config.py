"""``domains/<task>/task.toml`` -> a frozen TaskConfig, passed explicitly to whatever needs it: the task's
tables read and checked here; its numbers' settings in ``settings``, where tasks are found in
``task_search``, the ``--set`` and overlay syntax in ``overrides``."""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from types import MappingProxyType
from typing import Any

from grounding import GroundingError, SoftPredicate, build_repertoire
from grounding.maniskill import SHAPES, ObjectBinding
from grounding.repertoire import COMMON_PARAMS, READS_YAW, REPERTOIRE, check_predicate_tables
from invman.errors import ConfigError
from invman.tasks.overrides import TABLES, merge_overlay, read_toml
from invman.tasks.search import search_path, task_folders
from invman.tasks.settings import (
    ABOVE_ZERO,
    AT_LEAST_ZERO,
    FORWARD_SETTINGS,
    HandoffSettings,
    PrimitiveSettings,
    ResidualSettings,
    SacSettings,
    check_number,
)


@dataclass(frozen=True)
class PoseSpec:
    """How a reference pose is found: an object's position at reset, or a live actor."""

    name: str
    from_object: str | None
    actor: str | None
    radius: float
    z: float | None


@dataclass(frozen=True)
class SkillParameter:
    """One parameter of a forward skill: PDDL variable name, type, and the demo's scene object."""

    name: str
    type: str
    bound_to: str


@dataclass(frozen=True)
class TaskConfig:
    """Everything task-specific: env, objects, poses, predicate thresholds, primitives, residual."""

    name: str
    directory: Path
    env_id: str
    control_mode: str
    forward_skills: tuple[str, ...]  # the forward execution: one skill, or a sequence run in order
    max_episode_steps: int
    objects: tuple[ObjectBinding, ...]
    poses: tuple[PoseSpec, ...]
    skills: Mapping[str, tuple[SkillParameter, ...]]
    predicate_config: Mapping[str, Mapping[str, Any]]
    extraction_theta: float
    handoff: HandoffSettings
    primitives: PrimitiveSettings
    forward: Mapping[str, Any]  # [forward.SKILL]: a settings class of FORWARD_SETTINGS, or a task's own table
    residual: ResidualSettings = field(default_factory=ResidualSettings)
    # the name as ids and reports spell it ([task] title; by default the env id's, PushCube for pushcube,
    # where it is the task's name in another case, else the task's name)
    title: str = ""
    # how the task was loaded, for what a run records and for the output check (``outputs.py``): the
    # overlay laid over task.toml, the files read (what each is, its path), the --domains searched
    overlay: Mapping[str, Any] = field(default_factory=dict)
    sources: tuple[tuple[str, Path], ...] = ()
    domains: tuple[str, ...] = ()

    @property
    def forward_skill(self) -> str:
        """The forward execution's name: its one skill, or the sequence's (``a_then_b``, the composed
        operator's PDDL action)."""
        return SEQUENCE_JOIN.join(self.forward_skills)

    @property
    def settings_digest(self) -> str:
        """A short digest of what a policy observes and the episodes it is trained on: the predicates'
        numbers, the handoff's check, the residual's episode (its steps, handoff height and
        perturbation). A policy records the one it was trained with. How it learned (base and reach,
        which the policy records itself, and the learner's settings) is left out: a SAC-alone
        policy sees the same observation under the task's default settings."""
        import dataclasses
        import hashlib
        import json

        residual = self.residual
        text = json.dumps(
            {
                "predicates": {k: dict(v) for k, v in self.predicate_config.items()},
                "handoff": dataclasses.asdict(self.handoff),
                "episode": [residual.episode_steps, residual.handoff_height, residual.perturbation],
                # only where set: the digests of the tasks that turn nothing stay what their policies recorded
                **({"turn": [residual.yaw_perturbation, residual.action]} if residual.action != "position" else {}),
            },
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def predicates(self) -> dict[str, SoftPredicate]:
        """The task's soft predicates, built from its thresholds; a task folder may leave them out, and
        then they come from ``invman fit``'s overlay."""
        try:
            predicates = build_repertoire(self.predicate_config)
        except GroundingError as exc:
            raise ConfigError(f"task {self.name}: {exc}; {self._fit_hint}") from None
        for check, name in zip(self.handoff.check, self.handoff.checked_predicates, strict=True):
            if name not in predicates:
                raise ConfigError(
                    f"task {self.name}: [handoff] check {check!r} uses {name}, which has no thresholds; {self._fit_hint}"
                )
        return predicates

    def missing_predicate_numbers(self) -> list[str]:
        """The predicates the task names (its [predicates] tables, its handoff check) whose numbers are
        not all given: what ``invman fit`` would fill in. Numbers given but invalid are not missing."""
        missing = []
        for name, values in self.predicate_config.items():
            needed = (*COMMON_PARAMS, *REPERTOIRE[name][2]) if name in REPERTOIRE else ()
            if isinstance(values, Mapping) and any(p not in values for p in needed):
                missing.append(name)
        missing += [n for n in self.handoff.checked_predicates if n not in self.predicate_config and n not in missing]
        return missing

    @property
    def _fit_hint(self) -> str:
        return (
            f"fit them from the demos: invman fit --task {self.name} --out fitted.toml, then pass "
            "--config-overlay fitted.toml (or write them into [predicates.*] of task.toml)"
        )

    @property
    def primitives_pddl(self) -> Path:
        """The hand-written primitive schemas beside task.toml."""
        return self.directory / "primitives.pddl"

    def forward_settings(self, skill: str) -> Any:
        """``[forward.SKILL]`` of one of invman's own skills, its defaults where the task sets none."""
        return self.forward.get(skill) or FORWARD_SETTINGS[skill]()

    def skill(self, name: str) -> tuple[SkillParameter, ...]:
        """Return a skill's parameters; unknown names list the valid ones."""
        if name not in self.skills:
            raise ConfigError(f"task {self.name} has no skill {name!r}; skills are {sorted(self.skills)}")
        return self.skills[name]

    # A config crosses process boundaries (the handoff pool's workers): its read-only mappings pickle
    # as plain dicts and are read-only again on arrival.
    _READ_ONLY = ("skills", "predicate_config", "forward")

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        for name in self._READ_ONLY:
            state[name] = dict(state[name])
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        for name, value in state.items():
            object.__setattr__(self, name, MappingProxyType(value) if name in self._READ_ONLY else value)


SEQUENCE_JOIN = "_then_"  # a sequence's name: its skills joined, in order


def load_task(
    name_or_path: str | Path,
    domains: Sequence[str | Path] = (),
    overlay: Mapping[str, Any] | None = None,
    overlay_file: str | Path | None = None,
) -> TaskConfig:
    """Load a task by name (looked up on ``search_path``), by its folder or by its task.toml.

    ``overlay`` is a nested mapping laid over task.toml before it is parsed (``--set`` and
    ``--config-overlay``): variants are overlays, never edits of the task's own file.
    ``overlay_file``: the ``--config-overlay`` file the overlay came from, recorded as an input.
    """
    path = Path(name_or_path)
    if path.is_dir():
        path = path / "task.toml"
    elif path.suffix != ".toml":
        folders = task_folders(domains)
        if str(name_or_path) not in folders:
            searched = [str(d) for d in search_path(domains)]
            raise ConfigError(f"unknown task {str(name_or_path)!r}; searched {searched}, found tasks {sorted(folders)}")
        path = folders[str(name_or_path)] / "task.toml"
    if not path.is_file():
        raise ConfigError(f"task file {str(path)!r} does not exist; give a task name or a folder with a task.toml")
    raw = read_toml(path)
    merged = merge_overlay(raw, overlay or {})
    try:
        config = _parse(merged, path.parent)
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, GroundingError):
            raise ConfigError(f"{path}: {exc}") from exc
        raise ConfigError(f"{path}: missing or mistyped setting {exc}") from exc
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc
    sources = [("the task's task.toml", path)]
    if overlay_file is not None:
        sources.append(("the --config-overlay", Path(overlay_file)))
    object.__setattr__(config, "overlay", merge_overlay({}, overlay or {}))
    object.__setattr__(config, "sources", tuple(sources))
    object.__setattr__(config, "domains", tuple(str(d) for d in domains))
    return config


def _section(raw: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    value = raw.get(name)
    if not isinstance(value, Mapping):
        raise ConfigError(f"task.toml has no [{name}] section")
    return value


def _skill_parameters(name: str, table: Any) -> tuple[SkillParameter, ...]:
    parameters = table.get("parameters") if isinstance(table, Mapping) else None
    if not isinstance(parameters, list) or not all(isinstance(p, list) and len(p) == 3 for p in parameters):
        raise ConfigError(
            f"[skills.{name}] parameters must be a list of [pddl_name, type, scene_object] triples, got {parameters!r}"
        )
    return tuple(SkillParameter(str(n), str(t), str(b)) for n, t, b in parameters)


def _check_literal(text: str, names: set[str]) -> None:
    """A handoff check such as ``not at_pose(cube,goal)``: a known predicate over the task's objects and poses."""
    body = text.strip().removeprefix("not ").strip()
    predicate, _, rest = body.partition("(")
    args = [a.strip() for a in rest.rstrip(")").split(",") if a.strip()]
    if predicate not in REPERTOIRE or not rest.endswith(")"):
        raise ConfigError(
            f"[handoff] check {text!r}: expected a literal such as at_pose(cube,src) over {sorted(REPERTOIRE)}"
        )
    arity = len(REPERTOIRE[predicate][0])
    if len(args) != arity or not set(args) <= names:
        raise ConfigError(
            f"[handoff] check {text!r}: {predicate} takes {arity} of the task's objects and poses {sorted(names)}"
        )


def _dataclass_from(cls: Any, values: Mapping[str, Any], where: str) -> Any:
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ConfigError(f"[{where}] has unknown key(s) {unknown}; valid are {sorted(names)}")
    kwargs = {}
    for f in fields(cls):
        if f.name not in values:
            continue
        value = values[f.name]
        if f.type in ("int", int, "float", float):
            value = check_number(where, f.name, value, int if f.type in ("int", int) else float, None)
        elif f.type == "SacSettings":
            if not isinstance(value, Mapping):
                raise ConfigError(f"[{where}] {f.name} must be a table [{where}.{f.name}], got {value!r}")
            value = _dataclass_from(SacSettings, value, f"{where}.{f.name}")
        kwargs[f.name] = value
    return cls(**kwargs)


def _objects(raw: Mapping[str, Any]) -> tuple[ObjectBinding, ...]:
    objects = tuple(
        ObjectBinding(
            name,
            str(o["type"]),
            str(o["actor"]),
            tuple(check_number(f"objects.{name}", "size", v, float, ABOVE_ZERO) for v in o["size"]),  # type: ignore[arg-type]
            o.get("shape", "box"),
        )
        for name, o in _section(raw, "objects").items()
    )
    for obj in objects:
        if len(obj.size) != 3:
            raise ConfigError(f"[objects.{obj.name}] size must be 3 numbers (x, y, z in m), got {list(obj.size)}")
        if obj.shape not in SHAPES:
            raise ConfigError(f"[objects.{obj.name}] shape must be one of {list(SHAPES)}, got {obj.shape!r}")
    return objects


def _check_orientations(predicates: Mapping[str, Mapping[str, Any]], objects: tuple[ObjectBinding, ...]) -> None:
    """An orientation predicate needs objects whose turn shows: each object of its first argument's type
    must have a yaw symmetry (a box), and the predicate's ``symmetry`` must be that object's."""
    for name in READS_YAW & set(predicates):
        table = predicates[name]
        kind = str(table.get("types", REPERTOIRE[name][0])[0])
        for obj in (o for o in objects if o.type == kind):
            own = obj.yaw_symmetry
            if own is None:
                raise ConfigError(
                    f"[predicates.{name}] is over {kind} objects, and [objects.{obj.name}] is a {obj.shape}, whose "
                    "turn about z shows nothing; an orientation predicate needs a box (or drop the predicate)"
                )
            stated = table.get("symmetry")
            if (
                isinstance(stated, int | float)
                and not isinstance(stated, bool)
                and not math.isclose(stated, own, abs_tol=1e-6)
            ):
                raise ConfigError(
                    f"[predicates.{name}] symmetry {stated!r} rad is not that of [objects.{obj.name}] (a box of "
                    f"footprint {obj.size[0]:g} x {obj.size[1]:g} m repeats every {own:.7f} rad); give symmetry = {own:.7f}"
                )


def _poses(raw: Mapping[str, Any]) -> tuple[PoseSpec, ...]:
    poses = tuple(
        PoseSpec(
            name=name,
            from_object=p.get("from_object"),
            actor=p.get("actor"),
            radius=check_number(f"poses.{name}", "radius", p.get("radius", 0.0), float, AT_LEAST_ZERO),
            z=check_number(f"poses.{name}", "z", p["z"], float, None) if "z" in p else None,
        )
        for name, p in _section(raw, "poses").items()
    )
    for pose in poses:
        if (pose.from_object is None) == (pose.actor is None):
            raise ConfigError(f"[poses.{pose.name}] needs exactly one of from_object or actor")
    return poses


def _handoff(raw: Mapping[str, Any], names: set[str]) -> HandoffSettings:
    for where in ("extraction", "handoff"):
        theta = _section(raw, where).get("theta")
        if isinstance(theta, int | float) and not isinstance(theta, bool) and not theta < 1.0:
            raise ConfigError(f"[{where}] theta is a score threshold in (0, 1), got {theta!r}")
    handoff = _section(raw, "handoff")
    for check in handoff.get("check", ()):
        _check_literal(str(check), names)
    return HandoffSettings(
        theta=check_number("handoff", "theta", handoff["theta"], float, ABOVE_ZERO),
        check=tuple(str(c) for c in handoff.get("check", ())),
        max_retries=check_number("handoff", "max_retries", handoff.get("max_retries", 3), int, AT_LEAST_ZERO),
    )


def _forward_skills(value: Any, skills: Mapping[str, Any]) -> tuple[str, ...]:
    """``forward_skill``: one skill's name, or a list of them (a sequence, run and composed in order)."""
    names = [value] if isinstance(value, str) else value
    if not isinstance(names, list) or not names or not all(isinstance(n, str) and n for n in names):
        raise ConfigError(f"[task] forward_skill must be a skill name or a list of them, got {value!r}")
    for name in names:
        if name not in skills:
            raise ConfigError(
                f"[task] forward_skill names {name!r}, which has no [skills.{name}]; skills are {sorted(skills)}"
            )
    return tuple(names)


def _forward(raw: Any) -> dict[str, Any]:
    """``[forward.SKILL]`` tables: invman's own skills' typed (unknown keys refused), a task's own as given
    (numbers checked), every one a table."""
    if not isinstance(raw, Mapping):
        raise ConfigError(f"[forward] must be a table of [forward.SKILL] tables, got {raw!r}")
    forward: dict[str, Any] = {}
    for skill, table in raw.items():
        if not isinstance(table, Mapping):
            raise ConfigError(f"[forward.{skill}] must be a table, got {table!r}")
        if skill in FORWARD_SETTINGS:
            forward[skill] = _dataclass_from(FORWARD_SETTINGS[skill], table, f"forward.{skill}")
        else:
            forward[skill] = {
                key: check_number(f"forward.{skill}", key, value, float, None) for key, value in table.items()
            }
    return forward


def _closest(name: str, valid: Sequence[str]) -> str:
    """``valid`` as a message, the names closest to ``name`` first."""
    near = difflib.get_close_matches(name, list(valid), n=3, cutoff=0.5)
    return ", ".join(near + sorted(set(valid) - set(near)))


def _parse(raw: Mapping[str, Any], directory: Path) -> TaskConfig:
    unknown = sorted(set(raw) - set(TABLES))
    if unknown:
        raise ConfigError(
            f"unknown table [{unknown[0]}] (a typo is never ignored); tables are {_closest(unknown[0], TABLES)}"
        )
    task = _section(raw, "task")
    objects, poses = _objects(raw), _poses(raw)
    skills = {name: _skill_parameters(name, s) for name, s in _section(raw, "skills").items()}
    predicate_config = {k: dict(v) for k, v in _section(raw, "predicates").items()}
    # fail early on unknown predicates or keys; thresholds left out are invman fit's (TaskConfig.predicates)
    check_predicate_tables(predicate_config)
    _check_orientations(predicate_config, objects)
    handoff = _handoff(raw, {o.name for o in objects} | {p.name for p in poses})
    residual = raw.get("residual", {})
    if not isinstance(residual, Mapping):
        raise ConfigError(f"[residual] must be a table, got {residual!r}")
    forward_skills = _forward_skills(task["forward_skill"], skills)
    return TaskConfig(
        name=str(task["name"]),
        directory=directory,
        env_id=str(task["env_id"]),
        control_mode=str(task.get("control_mode", "pd_ee_delta_pos")),
        forward_skills=forward_skills,
        max_episode_steps=check_number(
            "task", "max_episode_steps", task.get("max_episode_steps", 2000), int, (1.0, True)
        ),
        objects=objects,
        poses=poses,
        skills=MappingProxyType(skills),
        predicate_config=MappingProxyType(predicate_config),
        extraction_theta=check_number("extraction", "theta", _section(raw, "extraction")["theta"], float, ABOVE_ZERO),
        handoff=handoff,
        primitives=_dataclass_from(PrimitiveSettings, raw.get("primitives", {}), "primitives"),
        forward=MappingProxyType(_forward(raw.get("forward", {}))),
        residual=_dataclass_from(ResidualSettings, residual, "residual"),
        title=_title(task),
    )


def _title(task: Mapping[str, Any]) -> str:
    stem = str(task["env_id"]).split("-")[0]
    title = task.get("title", stem if stem.lower() == str(task["name"]).lower() else str(task["name"]))
    if not isinstance(title, str) or not title.replace("_", "").isalnum():
        raise ConfigError(f"[task] title must be a name of letters and digits (TurnCube), got {title!r}")
    return title
