"""``domains/<task>/task.toml`` -> a frozen TaskConfig, passed explicitly to whatever needs it."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from types import MappingProxyType
from typing import Any

from grounding import GroundingError, SoftPredicate, build_repertoire
from grounding.maniskill import ObjectBinding
from invman.errors import ConfigError

DOMAINS_DIR = Path(__file__).resolve().parent.parent / "domains"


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


@dataclass(frozen=True)
class ResidualSettings:
    """The residual learning problem: episode length, perturbation, curriculum, snapshot pool."""

    episode_steps: int = 50
    perturbation: float = 0.02
    curriculum_start: float = 0.005
    curriculum_fraction: float = 0.5
    curriculum_start_blend: float = 1.0  # < 1: training episodes start part of the way to a contact posture
    curriculum_posture: str = "push"  # that posture: "push" (behind the object) or "grasp" (around it)
    relabel_goals: int = 4  # hindsight goals per real transition (HER "future"); 0 turns relabelling off
    demo_episodes: int = 0  # scripted restorations put in the replay buffer first (they count as env steps)
    demo_bc_weight: float = 0.0  # > 0: also clone them with this weight (invman.residual.demo_sac) ...
    demo_bc_filter: bool = True  # ... only where the critic rates the demonstrated action higher (Q filter)
    demo_pretrain_steps: int = 0  # behaviour-cloning steps on the demonstrations before RL starts ...
    demo_pretrain_lr: float = 3e-4  # ... at this learning rate (SAC's own afterwards)
    demo_label_visited: bool = False  # the demonstrator labels every state the learner visits (DAgger)
    demo_rl_actor_scale: float = 1.0  # SAC's actor steps at this share of its learning rate (0: cloning only)
    demo_q_weight: float = 0.0  # > 0: one actor loss, cloning + this x -Q / mean |Q| (TD3+BC); replaces SAC's step
    handoff_pool: int = 32
    handoff_height: float = 0.05  # TCP above the cube centre when the residual policy takes over
    eval_episodes: int = 20
    eval_every: int = 2500
    checkpoint_every: int = 5000

    def __post_init__(self) -> None:
        if self.curriculum_posture not in ("push", "grasp"):
            raise ConfigError(f"[residual] curriculum_posture {self.curriculum_posture!r}; valid are ['grasp', 'push']")
        if not 0.0 <= self.curriculum_start_blend <= 1.0:
            raise ConfigError(
                f"[residual] curriculum_start_blend must lie in [0, 1], got {self.curriculum_start_blend}"
            )
        if self.demo_episodes < 0:
            raise ConfigError(f"[residual] demo_episodes must be >= 0, got {self.demo_episodes}")
        if self.demo_pretrain_steps < 0 or self.demo_pretrain_lr <= 0:
            raise ConfigError(
                f"[residual] demo_pretrain_steps must be >= 0 and demo_pretrain_lr > 0, got "
                f"{self.demo_pretrain_steps} and {self.demo_pretrain_lr}"
            )
        if self.demo_rl_actor_scale < 0:
            raise ConfigError(
                f"[residual] demo_rl_actor_scale must be >= 0 (0 = cloning only), got {self.demo_rl_actor_scale}"
            )
        if self.demo_q_weight < 0:
            raise ConfigError(f"[residual] demo_q_weight must be >= 0 (0 = cloning only), got {self.demo_q_weight}")
        if self.relabel_goals < 0:
            raise ConfigError(f"[residual] relabel_goals must be >= 0 (0 = off), got {self.relabel_goals}")


@dataclass(frozen=True)
class TaskConfig:
    """Everything task-specific: env, objects, poses, predicate thresholds, primitives, residual."""

    name: str
    directory: Path
    env_id: str
    control_mode: str
    forward_skill: str
    max_episode_steps: int
    objects: tuple[ObjectBinding, ...]
    poses: tuple[PoseSpec, ...]
    skills: Mapping[str, tuple[SkillParameter, ...]]
    predicate_config: Mapping[str, Mapping[str, Any]]
    extraction_theta: float
    handoff: HandoffSettings
    primitives: PrimitiveSettings
    forward: Mapping[str, Mapping[str, float]]
    residual: ResidualSettings | None = None
    raw: Mapping[str, Any] = field(default_factory=dict, compare=False, repr=False)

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


def available_tasks(domains_dir: Path = DOMAINS_DIR) -> list[str]:
    """Names of the task folders that hold a task.toml."""
    return sorted(p.parent.name for p in domains_dir.glob("*/task.toml"))


def load_task(name_or_path: str | Path, domains_dir: Path = DOMAINS_DIR) -> TaskConfig:
    """Load a task by folder name under ``domains/`` or by a path to its task.toml."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = domains_dir / str(name_or_path) / "task.toml"
    if not path.is_file():
        raise ConfigError(f"unknown task {str(name_or_path)!r}; available tasks are {available_tasks(domains_dir)}")
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: malformed TOML: {exc}") from exc
    try:
        return _parse(raw, path.parent)
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, GroundingError):
            raise ConfigError(f"{path}: {exc}") from exc
        raise ConfigError(f"{path}: missing or mistyped setting {exc}") from exc


def _section(raw: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    value = raw.get(name)
    if not isinstance(value, Mapping):
        raise ConfigError(f"task.toml has no [{name}] section")
    return value


def _dataclass_from(cls: Any, values: Mapping[str, Any], where: str) -> Any:
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ConfigError(f"[{where}] has unknown key(s) {unknown}; valid are {sorted(names)}")
    kwargs = {}
    for f in fields(cls):
        if f.name in values:
            caster = int if f.type in ("int", int) else float if f.type in ("float", float) else None
            kwargs[f.name] = caster(values[f.name]) if caster else values[f.name]
    return cls(**kwargs)


def _parse(raw: Mapping[str, Any], directory: Path) -> TaskConfig:
    task = _section(raw, "task")
    objects = tuple(
        ObjectBinding(name, str(o["type"]), str(o["actor"]), tuple(float(v) for v in o["size"]))  # type: ignore[arg-type]
        for name, o in _section(raw, "objects").items()
    )
    poses = tuple(
        PoseSpec(
            name=name,
            from_object=p.get("from_object"),
            actor=p.get("actor"),
            radius=float(p.get("radius", 0.0)),
            z=float(p["z"]) if "z" in p else None,
        )
        for name, p in _section(raw, "poses").items()
    )
    for pose in poses:
        if (pose.from_object is None) == (pose.actor is None):
            raise ConfigError(f"[poses.{pose.name}] needs exactly one of from_object or actor")
    skills = {
        name: tuple(SkillParameter(str(n), str(t), str(b)) for n, t, b in s["parameters"])
        for name, s in _section(raw, "skills").items()
    }
    predicate_config = {k: dict(v) for k, v in _section(raw, "predicates").items()}
    build_repertoire(predicate_config)  # fail early on unknown predicates or missing thresholds
    handoff = _section(raw, "handoff")
    residual = raw.get("residual")
    forward_skill = str(task["forward_skill"])
    if forward_skill not in skills:
        raise ConfigError(
            f"forward_skill {forward_skill!r} has no [skills.{forward_skill}]; skills are {sorted(skills)}"
        )
    return TaskConfig(
        name=str(task["name"]),
        directory=directory,
        env_id=str(task["env_id"]),
        control_mode=str(task.get("control_mode", "pd_ee_delta_pos")),
        forward_skill=forward_skill,
        max_episode_steps=int(task.get("max_episode_steps", 2000)),
        objects=objects,
        poses=poses,
        skills=MappingProxyType(skills),
        predicate_config=MappingProxyType(predicate_config),
        extraction_theta=float(_section(raw, "extraction")["theta"]),
        handoff=HandoffSettings(
            theta=float(handoff["theta"]),
            check=tuple(str(c) for c in handoff.get("check", ())),
            max_retries=int(handoff.get("max_retries", 3)),
        ),
        primitives=_dataclass_from(PrimitiveSettings, _section(raw, "primitives"), "primitives"),
        forward=MappingProxyType({k: dict(v) for k, v in raw.get("forward", {}).items()}),
        residual=_dataclass_from(ResidualSettings, residual, "residual") if isinstance(residual, Mapping) else None,
        raw=raw,
    )
