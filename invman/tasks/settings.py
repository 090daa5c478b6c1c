"""The numbers of a task's learning problem and its tools, each default written once: the residual's
settings and its learner's (SAC), the scripted primitives', the handoff's; checked where they are made."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from invman.errors import ConfigError


@dataclass(frozen=True)
class PrimitiveSettings:
    """Gains and limits of the scripted TCP controller (see ``invman.sim.arm``), the same for every
    shipped task: a task.toml's ``[primitives]`` says only what its task changes."""

    speed: float = 0.5  # largest |a[:3]| per step (0.05 m of TCP target)
    gain: float = 4.0  # proportional gain on the TCP error, per 0.1 m
    position_tolerance: float = 0.004  # a motion ends within 4 mm of its target
    motion_steps: int = 150  # step limit of one motion
    approach_height: float = 0.10  # TCP height above a cube's centre before descending
    lift_height: float = 0.06
    tilt_from_x: float = 0.15  # beyond this x the wrist pitches forward to reach (ENVIRONMENT.md)
    tilt_per_m: float = 6.0  # radians of pitch per metre beyond tilt_from_x
    max_tilt: float = 0.75
    settle_steps: int = 8


@dataclass(frozen=True)
class HandoffSettings:
    """Fence/active threshold theta, the checked literals C and the retry bound."""

    theta: float
    check: tuple[str, ...]
    max_retries: int

    @property
    def checked_predicates(self) -> list[str]:
        """The predicate each checked literal names (``not at_pose(cube,goal)`` -> ``at_pose``)."""
        return [text.strip().removeprefix("not ").strip().partition("(")[0] for text in self.check]


# a number's valid range: (lowest, whether the lowest itself is allowed); every setting must be finite
AT_LEAST_ZERO, ABOVE_ZERO = (0.0, True), (0.0, False)


def check_number(where: str, name: str, value: Any, kind: type, bound: tuple[float, bool] | None) -> Any:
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
        bounds = {"learning_rate": ABOVE_ZERO, "tau": ABOVE_ZERO, "gamma": AT_LEAST_ZERO}
        for f in fields(self):
            if f.name in ("ent_coef", "net_arch"):
                continue
            kind = int if f.type in ("int", int) else float
            bound = bounds.get(f.name, AT_LEAST_ZERO if f.name == "learning_starts" else (1.0, True))
            object.__setattr__(self, f.name, check_number("residual.sac", f.name, getattr(self, f.name), kind, bound))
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
    yaw_perturbation: float = 0.0  # +- this turn about z (rad), uniform, at the handoff (TurnCube: 10 degrees)
    # what the residual's action moves (ACTIONS): the TCP and the fingers, or the wrist's turn about z as well
    action: str = "position"
    # with no base, how the action's finger entry moves the fingers (GRIPPERS); with a base, the base's
    # open or shut decides, and the residual's tenth of it never turns it round
    gripper: str = "target"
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
    # the run's policy.zip: the best periodic policy or the last, whichever ranks first on this many
    # validation episodes (invman select's); 0: the best periodic policy unjudged
    choice_episodes: int = 100
    checkpoint_every: int = 5000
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
            if f.name == "action":
                if value not in ACTIONS:
                    raise ConfigError(f"[residual] action must be one of {sorted(ACTIONS)}, got {value!r}")
                continue
            if f.name == "gripper":
                if value not in GRIPPERS:
                    raise ConfigError(f"[residual] gripper must be one of {sorted(GRIPPERS)}, got {value!r}")
                continue
            if f.name == "sac":
                if not isinstance(value, SacSettings):
                    raise ConfigError(f"[residual] sac must be a [residual.sac] table, got {value!r}")
                continue
            kind = int if f.type in ("int", int) else float
            bound = (1.0, True) if f.name in positive else ABOVE_ZERO if f.name in above_zero else AT_LEAST_ZERO
            object.__setattr__(self, f.name, check_number("residual", f.name, value, kind, bound))
        if self.residual_scale > 2.0:
            raise ConfigError(
                f"[residual] residual_scale must lie in (0, 2] (actions are clipped to [-1, 1]), got {self.residual_scale}"
            )
        if self.perturbation > 0.2:
            raise ConfigError(
                f"[residual] perturbation is a radius in metres on the table, at most 0.2, got {self.perturbation}"
            )
        if self.yaw_perturbation > math.pi / 4:
            raise ConfigError(
                f"[residual] yaw_perturbation is a turn in rad, at most pi/4 (0.785: a cube's faces repeat every "
                f"quarter turn), got {self.yaw_perturbation}"
            )

    @property
    def action_size(self) -> int:
        """The length of the residual's action."""
        return len(ACTIONS[self.action])


# the residual's action layouts, entry by entry: ManiSkill's pd_ee_delta_pos action, and the same with the
# wrist's turn about z after it (sent through pd_ee_delta_pose, the wrist's tilt held level)
ACTIONS: dict[str, tuple[str, ...]] = {
    "position": ("dx", "dy", "dz", "gripper"),
    "position_yaw": ("dx", "dy", "dz", "gripper", "dyaw"),
}
# the entries every layout starts with, the ones a base controller sets (the rest are the residual's whole)
BASE_ENTRIES = len(ACTIONS["position"])

# what the finger entry of an action with no base means. target: the fingers' target opening, as
# ManiSkill's pd_joint_pos gripper takes it (-1 shut, 1 open). delta: a move of that target from where
# the fingers are, residual_scale x the entry in the same units, so 0 holds them as the arm's 0 holds
# the TCP. SAC's entropy draws a mean the critic cannot tell apart toward the centre of the squashed
# box: as a target that is the fingers half shut, below gripper_open()'s w_min, which the policy ends
# short of where it holds still (results/NOTES.md); as a move it is the fingers left as they are.
GRIPPERS = ("target", "delta")


class _ForwardSettings:
    """A ``[forward.SKILL]`` table of invman's own skill: every number > 0."""

    SKILL: ClassVar[str]

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            check_number(f"forward.{self.SKILL}", f.name, getattr(self, f.name), float, ABOVE_ZERO)


@dataclass(frozen=True)
class PushSettings(_ForwardSettings):
    """``[forward.push]``: invman's push along the line from one pose to the other."""

    SKILL: ClassVar[str] = "push"
    stop_short: float = 0.05  # stop with the object this far short of the target pose's centre
    contact_gap: float = 0.012  # the TCP this far behind the object's face while pushing
    push_steps: int = 300  # step limit of the push


@dataclass(frozen=True)
class PullSettings(_ForwardSettings):
    """``[forward.pull]``: the mirror of push."""

    SKILL: ClassVar[str] = "pull"
    stop_short: float = 0.05
    contact_gap: float = 0.012  # the TCP this far beyond the object's far face while pulling
    pull_steps: int = 300


@dataclass(frozen=True)
class PlaceBesideSettings(_ForwardSettings):
    """``[forward.place_beside]``."""

    SKILL: ClassVar[str] = "place_beside"
    spacing: float = 0.058  # centre to centre: two cubes turned 45 degrees still do not touch


# the typed [forward.SKILL] tables of invman's own skills (a task's own skill reads its table as given)
FORWARD_SETTINGS: dict[str, type] = {"push": PushSettings, "pull": PullSettings, "place_beside": PlaceBesideSettings}
