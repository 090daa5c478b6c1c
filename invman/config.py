"""``domains/<task>/task.toml`` -> a frozen TaskConfig, passed explicitly to whatever needs it."""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from types import MappingProxyType
from typing import Any

from grounding import GroundingError, SoftPredicate, build_repertoire
from grounding.maniskill import ObjectBinding
from invman.errors import ConfigError

# the shipped task folders: package data inside an installed invman, ``domains/`` in a source tree
_PACKAGED = Path(__file__).resolve().parent / "domains"
SHIPPED_DOMAINS = _PACKAGED if _PACKAGED.is_dir() else Path(__file__).resolve().parent.parent / "domains"
DOMAINS_ENV = "INVMAN_DOMAINS"  # more task folders, searched before the shipped ones (os.pathsep-separated)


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
class PrimitiveSettings:
    """Gains and limits of the scripted TCP controller (see ``invman.sim.arm``)."""

    speed: float
    gain: float
    position_tolerance: float
    motion_steps: int
    approach_height: float
    lift_height: float
    tilt_from_x: float
    tilt_per_m: float
    max_tilt: float
    settle_steps: int


@dataclass(frozen=True)
class HandoffSettings:
    """Fence/active threshold theta, the checked literals C and the retry bound."""

    theta: float
    check: tuple[str, ...]
    max_retries: int


# a number's valid range: (lowest, whether the lowest itself is allowed); every setting must be finite
_AT_LEAST_ZERO, _ABOVE_ZERO = (0.0, True), (0.0, False)


def _check_number(where: str, name: str, value: Any, kind: type, bound: tuple[float, bool] | None) -> Any:
    """``value`` as ``kind`` (int or float), or a ConfigError naming the setting and what is valid."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"[{where}] {name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ConfigError(f"[{where}] {name} must be finite, got {value!r}")
    if kind is int and value != int(value):
        raise ConfigError(f"[{where}] {name} must be a whole number, got {value!r}")
    value = kind(value)
    if bound is not None:
        lowest, inclusive = bound
        if value < lowest or (value == lowest and not inclusive):
            raise ConfigError(f"[{where}] {name} must be {'>=' if inclusive else '>'} {lowest:g}, got {value!r}")
    return value


def _valid_ent_coef(value: Any) -> bool:
    """SAC's entropy coefficient: a number > 0, ``auto``, or ``auto_X`` tuned from X > 0."""
    if isinstance(value, bool) or not isinstance(value, str | float | int):
        return False
    if isinstance(value, str):
        if value == "auto":
            return True
        start = value.removeprefix("auto_")
        try:
            return value.startswith("auto_") and math.isfinite(float(start)) and float(start) > 0
        except ValueError:
            return False
    return math.isfinite(value) and value > 0


@dataclass(frozen=True)
class SacSettings:
    """stable-baselines3 SAC's hyper-parameters (``[residual.sac]``)."""

    learning_rate: float = 3e-4
    buffer_size: int = 100_000
    learning_starts: int = 100  # env steps before the first gradient step (the policy acts from the first)
    batch_size: int = 256
    tau: float = 0.005
    gamma: float = 0.98
    train_freq: int = 1
    gradient_steps: int = 1
    # "auto_X": tuned from X toward SAC's target entropy once the actor trains (after critic_warmup)
    ent_coef: str = "auto_0.05"
    net_arch: tuple[int, ...] = (256, 256)

    def __post_init__(self) -> None:
        bounds = {"learning_rate": _ABOVE_ZERO, "tau": _ABOVE_ZERO, "gamma": _AT_LEAST_ZERO}
        for f in fields(self):
            if f.name in ("ent_coef", "net_arch"):
                continue
            kind = int if f.type in ("int", int) else float
            bound = bounds.get(f.name, _AT_LEAST_ZERO if f.name == "learning_starts" else (1.0, True))
            object.__setattr__(self, f.name, _check_number("residual.sac", f.name, getattr(self, f.name), kind, bound))
        if not 0.0 <= self.gamma <= 1.0 or not 0.0 < self.tau <= 1.0:
            raise ConfigError(
                f"[residual.sac] gamma must lie in [0, 1] and tau in (0, 1], got {self.gamma}, {self.tau}"
            )
        if not _valid_ent_coef(self.ent_coef):
            raise ConfigError(
                f"[residual.sac] ent_coef must be a number > 0, 'auto' or 'auto_X' with X > 0, got {self.ent_coef!r}"
            )
        if self.buffer_size < self.batch_size:
            raise ConfigError(
                f"[residual.sac] buffer_size {self.buffer_size} is smaller than batch_size {self.batch_size}; "
                "the replay buffer must hold at least one batch"
            )
        arch = tuple(self.net_arch) if isinstance(self.net_arch, list | tuple) else None
        if not arch or any(isinstance(w, bool) or not isinstance(w, int) or w < 1 for w in arch):
            raise ConfigError(f"[residual.sac] net_arch must be a list of layer widths >= 1, got {self.net_arch!r}")
        object.__setattr__(self, "net_arch", arch)

    def sb3_kwargs(self) -> dict[str, Any]:
        """The keyword arguments of ``stable_baselines3.SAC``."""
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "net_arch"}
        # Adam over a list of tensors at once: on the CPU torch otherwise loops over them one by one;
        # the same numbers either way
        policy = {"net_arch": list(self.net_arch), "optimizer_kwargs": {"foreach": True}}
        return {**values, "policy_kwargs": policy}


# the largest count each setting may take: beyond it a run would not end in any budget this machine has
_MOST = {
    "episode_steps": 10_000,
    "handoff_pool": 10_000,
    "eval_episodes": 10_000,
    "eval_every": 10_000_000,
    "checkpoint_every": 10_000_000,
}


@dataclass(frozen=True)
class ResidualSettings:
    """The residual learning problem and its learner; the defaults are the shipped configuration."""

    episode_steps: int = 50  # the residual's step budget (2.5 s at 20 Hz)
    perturbation: float = 0.02  # +-2 cm uniform in x and y at the handoff
    relabel_goals: int = 4  # hindsight goals per real transition (HER "future"); 0 turns relabelling off
    base: str = "restore"  # the base controller the learned residual is added to; "none": the reward alone
    residual_scale: float = 0.1  # the residual's reach: 0.1 = 1 cm of TCP target per step, 0.1 of the gripper
    initial_std: float = 0.3  # the residual's spread before the squashing at the start (its mean starts at 0)
    critic_warmup: int = 2000  # gradient steps on the critic alone before the actor moves
    residual_penalty: float = 10.0  # the actor's loss + this x the mean squared residual of its mean action
    handoff_pool: int = 32  # valid handoffs snapshotted from training seeds
    handoff_height: float = 0.05  # TCP above the object centre, upright and open, when the residual takes over
    eval_episodes: int = 20  # periodic evaluation during training (training handoffs, fixed offsets)
    eval_every: int = 2500
    checkpoint_every: int = 5000
    # the curriculum on the handoff perturbation: training starts at this radius and widens it by
    # curriculum_step each time curriculum_success of the last CURRICULUM_EPISODES training episodes
    # at the current radius succeed, up to ``perturbation``; equal to ``perturbation``: no curriculum
    curriculum_start: float = 0.02
    curriculum_step: float = 0.0025
    curriculum_success: float = 0.8
    sac: SacSettings = field(default_factory=SacSettings)

    def __post_init__(self) -> None:
        positive = {"episode_steps", "handoff_pool", "eval_episodes", "eval_every", "checkpoint_every"}
        for name in positive:
            value = getattr(self, name)
            if isinstance(value, int | float) and not isinstance(value, bool) and value > _MOST[name]:
                raise ConfigError(f"[residual] {name} must be at most {_MOST[name]:,}, got {value!r}")
        above_zero = {"residual_scale", "initial_std"}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "base":
                if not isinstance(value, str):
                    raise ConfigError(f"[residual] base must be the name of a base controller, got {value!r}")
                continue
            if f.name == "sac":
                if not isinstance(value, SacSettings):
                    raise ConfigError(f"[residual] sac must be a [residual.sac] table, got {value!r}")
                continue
            kind = int if f.type in ("int", int) else float
            bound = (1.0, True) if f.name in positive else _ABOVE_ZERO if f.name in above_zero else _AT_LEAST_ZERO
            object.__setattr__(self, f.name, _check_number("residual", f.name, value, kind, bound))
        if self.residual_scale > 2.0:
            raise ConfigError(
                f"[residual] residual_scale must lie in (0, 2] (actions are clipped to [-1, 1]), got {self.residual_scale}"
            )
        if self.perturbation > 0.2:
            raise ConfigError(
                f"[residual] perturbation is a radius in metres on the table, at most 0.2, got {self.perturbation}"
            )
        if self.curriculum_start > self.perturbation:
            raise ConfigError(
                f"[residual] curriculum_start {self.curriculum_start} is beyond perturbation {self.perturbation}: "
                "the curriculum widens toward the evaluation's perturbation, it must start at or inside it"
            )
        if self.curriculum_start < self.perturbation and (self.curriculum_step <= 0 or self.curriculum_success > 1):
            raise ConfigError(
                f"[residual] the curriculum never reaches perturbation {self.perturbation} from curriculum_start "
                f"{self.curriculum_start}: curriculum_step must be > 0 (got {self.curriculum_step}) and "
                f"curriculum_success at most 1 (got {self.curriculum_success})"
            )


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
    forward: Mapping[str, Mapping[str, float]]
    residual: ResidualSettings = field(default_factory=ResidualSettings)

    @property
    def forward_skill(self) -> str:
        """The forward execution's name: its one skill, or the sequence's (``a_then_b``, the composed
        operator's PDDL action)."""
        return SEQUENCE_JOIN.join(self.forward_skills)

    @property
    def predicates(self) -> dict[str, SoftPredicate]:
        """The task's soft predicates, built from its thresholds."""
        return build_repertoire(self.predicate_config)

    @property
    def primitives_pddl(self) -> Path:
        """The hand-written primitive schemas beside task.toml."""
        return self.directory / "primitives.pddl"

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

TABLES = (
    "task",
    "objects",
    "poses",
    "skills",
    "predicates",
    "extraction",
    "handoff",
    "primitives",
    "forward",
    "residual",
)


def search_path(extra: Sequence[str | Path] = ()) -> list[Path]:
    """Where tasks are looked up, first match wins: ``extra``, then $INVMAN_DOMAINS, then the shipped tasks."""
    given = [Path(p) for p in extra]
    from_env = [Path(p) for p in os.environ.get(DOMAINS_ENV, "").split(os.pathsep) if p]
    # a mistyped folder would otherwise be skipped in silence, and the shipped task of that name used
    for where, folders in (("--domains", given), (f"${DOMAINS_ENV} entry", from_env)):
        for folder in folders:
            if not folder.is_dir():
                state = "is a file" if folder.exists() else "does not exist"
                raise ConfigError(f"{where} {str(folder)!r} {state}; give a folder that holds task folders")
    return [*given, *from_env, SHIPPED_DOMAINS]


def task_folders(domains: Sequence[str | Path] = ()) -> dict[str, Path]:
    """Task name -> folder holding its task.toml, over the search path (earlier folders shadow later ones)."""
    found: dict[str, Path] = {}
    for directory in search_path(domains):
        for toml in sorted(directory.glob("*/task.toml")) if directory.is_dir() else []:
            found.setdefault(toml.parent.name, toml.parent)
    return found


def available_tasks(domains: Sequence[str | Path] = ()) -> list[str]:
    """Names of the task folders found on the search path."""
    return sorted(task_folders(domains))


def load_task(
    name_or_path: str | Path, domains: Sequence[str | Path] = (), overlay: Mapping[str, Any] | None = None
) -> TaskConfig:
    """Load a task by name (looked up on ``search_path``), by its folder or by its task.toml.

    ``overlay`` is a nested mapping laid over task.toml before it is parsed (``--set`` and
    ``--config-overlay``): variants are overlays, never edits of the task's own file.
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
    raw = _read_toml(path)
    merged = merge_overlay(raw, overlay or {})
    try:
        return _parse(merged, path.parent)
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, GroundingError):
            raise ConfigError(f"{path}: {exc}") from exc
        raise ConfigError(f"{path}: missing or mistyped setting {exc}") from exc
    except ConfigError as exc:
        raise ConfigError(f"{path}: {exc}") from exc


def _read_toml(path: Path) -> dict[str, Any]:
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: malformed TOML: {exc}") from exc
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror or exc}") from exc


def merge_overlay(base: Mapping[str, Any], overlay: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``overlay`` laid over it, table by table."""
    merged = dict(base)
    for key, value in overlay.items():
        if isinstance(value, Mapping) and isinstance(merged.get(key), Mapping):
            merged[key] = merge_overlay(merged[key], value)
        else:
            merged[key] = value
    return merged


def setting_overlay(assignments: Sequence[str]) -> dict[str, Any]:
    """``["residual.critic_warmup=0", "gamma=0.99"]`` -> a nested overlay.

    The value is read as a TOML value (``0``, ``0.5``, ``true``, ``"x"``, ``[1, 2]``); a bare word is a
    string. A key without a dot names a ``[residual]`` setting, or a ``[residual.sac]`` one.
    """
    overlay: dict[str, Any] = {}
    for assignment in assignments:
        key, sep, text = assignment.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError(f"--set {assignment!r}: expected KEY=VALUE, e.g. residual.critic_warmup=0")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        path = key.split(".") if "." in key else _bare_setting(key)
        node = overlay
        for part in path[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise ConfigError(f"--set {assignment!r}: {part} is both a value and a table")
        node[path[-1]] = value
    return overlay


def _bare_setting(key: str) -> list[str]:
    if key in TABLES:
        raise ConfigError(f"--set {key}: [{key}] is a table; set one of its keys, e.g. residual.critic_warmup=0")
    residual = {f.name for f in fields(ResidualSettings)} - {"sac"}
    sac = {f.name for f in fields(SacSettings)}
    if key in residual:
        return ["residual", key]
    if key in sac:
        return ["residual", "sac", key]
    raise ConfigError(
        f"--set {key}: unknown setting; [residual] has {sorted(residual)}, [residual.sac] has {sorted(sac)}; "
        "other tables take a dotted key such as predicates.at_pose.tau"
    )


def read_overlay(path: str | Path) -> dict[str, Any]:
    """A ``--config-overlay`` TOML file: tables laid over the task's task.toml."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"--config-overlay {str(path)!r} is not a file; give a TOML file of settings")
    return _read_toml(path)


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


def _check_literal(text: str, repertoire: Mapping[str, SoftPredicate], names: set[str]) -> None:
    """A handoff check such as ``not at_pose(cube,goal)``: a known predicate over the task's objects and poses."""
    body = text.strip().removeprefix("not ").strip()
    predicate, _, rest = body.partition("(")
    args = [a.strip() for a in rest.rstrip(")").split(",") if a.strip()]
    if predicate not in repertoire or not rest.endswith(")"):
        raise ConfigError(
            f"[handoff] check {text!r}: expected a literal such as at_pose(cube,src) over {sorted(repertoire)}"
        )
    if len(args) != repertoire[predicate].arity or not set(args) <= names:
        raise ConfigError(
            f"[handoff] check {text!r}: {predicate} takes {repertoire[predicate].arity} of the task's objects and poses {sorted(names)}"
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
            value = _check_number(where, f.name, value, int if f.type in ("int", int) else float, None)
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
            tuple(_check_number(f"objects.{name}", "size", v, float, _ABOVE_ZERO) for v in o["size"]),  # type: ignore[arg-type]
        )
        for name, o in _section(raw, "objects").items()
    )
    for obj in objects:
        if len(obj.size) != 3:
            raise ConfigError(f"[objects.{obj.name}] size must be 3 numbers (x, y, z in m), got {list(obj.size)}")
    return objects


def _poses(raw: Mapping[str, Any]) -> tuple[PoseSpec, ...]:
    poses = tuple(
        PoseSpec(
            name=name,
            from_object=p.get("from_object"),
            actor=p.get("actor"),
            radius=_check_number(f"poses.{name}", "radius", p.get("radius", 0.0), float, _AT_LEAST_ZERO),
            z=_check_number(f"poses.{name}", "z", p["z"], float, None) if "z" in p else None,
        )
        for name, p in _section(raw, "poses").items()
    )
    for pose in poses:
        if (pose.from_object is None) == (pose.actor is None):
            raise ConfigError(f"[poses.{pose.name}] needs exactly one of from_object or actor")
    return poses


def _handoff(raw: Mapping[str, Any], repertoire: Mapping[str, SoftPredicate], names: set[str]) -> HandoffSettings:
    for where in ("extraction", "handoff"):
        theta = _section(raw, where).get("theta")
        if isinstance(theta, int | float) and not isinstance(theta, bool) and not theta < 1.0:
            raise ConfigError(f"[{where}] theta is a score threshold in (0, 1), got {theta!r}")
    handoff = _section(raw, "handoff")
    for check in handoff.get("check", ()):
        _check_literal(str(check), repertoire, names)
    return HandoffSettings(
        theta=_check_number("handoff", "theta", handoff["theta"], float, _ABOVE_ZERO),
        check=tuple(str(c) for c in handoff.get("check", ())),
        max_retries=_check_number("handoff", "max_retries", handoff.get("max_retries", 3), int, _AT_LEAST_ZERO),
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
    repertoire = build_repertoire(predicate_config)  # fail early on unknown predicates or missing thresholds
    handoff = _handoff(raw, repertoire, {o.name for o in objects} | {p.name for p in poses})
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
        max_episode_steps=_check_number(
            "task", "max_episode_steps", task.get("max_episode_steps", 2000), int, (1.0, True)
        ),
        objects=objects,
        poses=poses,
        skills=MappingProxyType(skills),
        predicate_config=MappingProxyType(predicate_config),
        extraction_theta=_check_number("extraction", "theta", _section(raw, "extraction")["theta"], float, _ABOVE_ZERO),
        handoff=handoff,
        primitives=_dataclass_from(PrimitiveSettings, _section(raw, "primitives"), "primitives"),
        forward=MappingProxyType(
            {
                skill: {key: _check_number(f"forward.{skill}", key, value, float, None) for key, value in table.items()}
                for skill, table in raw.get("forward", {}).items()
            }
        ),
        residual=_dataclass_from(ResidualSettings, residual, "residual"),
    )
