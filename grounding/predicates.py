"""Soft predicates (paper Eq. 1 and Eq. 3): a typed margin, a temperature, a scale, a tolerance.

Margins are computed on ``SceneArrays``, whose leaves are numpy arrays or torch tensors of shape
``(..., 3)``; the leading dimensions are a batch of states, so the residual reward can score many
states in one call.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from grounding.errors import GroundingError
from grounding.scene import SceneGraph

Array = Any  # numpy.ndarray or torch.Tensor


@dataclass(frozen=True)
class SceneArrays:
    """The quantities margins read, as (possibly batched) arrays."""

    positions: Mapping[str, Array]  # name -> (..., 3)
    sizes: Mapping[str, Array]  # name -> (..., 3)
    tcp_position: Array  # (..., 3)
    gripper_width: Array  # (...)
    # name -> (...) turn about world z (rad), for the objects and the poses that have an orientation
    # (a pose taken from an actor, such as a goal marker, has none: ``ObjectState.has_yaw``)
    yaws: Mapping[str, Array] = field(default_factory=dict)

    @classmethod
    def from_scene(cls, scene: SceneGraph) -> SceneArrays:
        """Return the unbatched arrays of one scene graph."""
        return cls(
            positions={o.name: np.asarray(o.position, dtype=np.float64) for o in scene.objects},
            sizes={o.name: np.asarray(o.size, dtype=np.float64) for o in scene.objects},
            tcp_position=np.asarray(scene.robot.tcp_position, dtype=np.float64),
            gripper_width=np.asarray(scene.robot.gripper_width, dtype=np.float64),
            yaws={o.name: np.float64(yaw_of(o.orientation)) for o in scene.objects if o.has_yaw},
        )

    @classmethod
    def stack(cls, scenes: list[SceneGraph]) -> SceneArrays:
        """Return the arrays of many scenes with the same objects, batched on axis 0."""
        if not scenes:
            raise GroundingError("cannot stack an empty list of scenes")
        names = [o.name for o in scenes[0].objects]
        return cls(
            positions={n: np.stack([np.asarray(s.get(n).position) for s in scenes]) for n in names},
            sizes={n: np.stack([np.asarray(s.get(n).size) for s in scenes]) for n in names},
            tcp_position=np.stack([np.asarray(s.robot.tcp_position) for s in scenes]),
            gripper_width=np.asarray([s.robot.gripper_width for s in scenes]),
            yaws={
                o.name: np.asarray([yaw_of(s.get(o.name).orientation) for s in scenes])
                for o in scenes[0].objects
                if o.has_yaw
            },
        )

    def position(self, name: str) -> Array:
        """Return the position of ``name``; unknown names raise GroundingError."""
        try:
            return self.positions[name]
        except KeyError:
            raise GroundingError(f"no object {name!r}; objects are {sorted(self.positions)}") from None


def yaw_of(quaternion: Any) -> float:
    """The turn about world z (rad, in [-pi, pi]) of a wxyz quaternion: the z of its z-y-x Euler angles."""
    w, x, y, z = (float(v) for v in quaternion)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def is_torch(value: Array) -> bool:
    """Tell whether ``value`` is a torch tensor, without importing torch."""
    return type(value).__module__.startswith("torch")


def norm(vector: Array) -> Array:
    """Euclidean norm over the last axis, for numpy and torch alike."""
    return (vector * vector).sum(-1) ** 0.5


def minimum(first: Array, second: Array) -> Array:
    """Elementwise minimum for numpy and torch alike."""
    if is_torch(first) or is_torch(second):
        import torch

        return torch.minimum(torch.as_tensor(first), torch.as_tensor(second))
    return np.minimum(first, second)


def tanh(value: Array) -> Array:
    """Hyperbolic tangent for numpy and torch alike."""
    return value.tanh() if is_torch(value) else np.tanh(value)


def sigmoid(value: Array) -> Array:
    """Logistic function, numerically safe for large |value|, numpy and torch alike."""
    if is_torch(value):
        return value.sigmoid()
    value = np.asarray(value, dtype=np.float64)
    return np.exp(-np.logaddexp(0.0, -value))


MarginFn = Callable[[SceneArrays, tuple[str, ...], Mapping[str, float]], Array]


@dataclass(frozen=True)
class SoftPredicate:
    """A named, typed soft predicate (paper Eq. 1).

    ``params`` holds the predicate's own thresholds (e.g. ``tau`` for at_pose); ``temperature`` is
    T_p of Eq. 1, ``scale`` is c_p of Eq. 3 and ``tolerance`` is eps_p of the handoff check.
    """

    name: str
    param_types: tuple[str, ...]
    margin_fn: MarginFn
    params: Mapping[str, float]
    temperature: float
    scale: float
    tolerance: float

    def __post_init__(self) -> None:
        for field_name in ("temperature", "scale", "tolerance"):
            value = getattr(self, field_name)
            if not value > 0:
                raise GroundingError(f"predicate {self.name}: {field_name} must be > 0, got {value!r}")

    @property
    def arity(self) -> int:
        """Number of arguments."""
        return len(self.param_types)

    def _check_args(self, args: tuple[str, ...]) -> None:
        if len(args) != self.arity:
            raise GroundingError(
                f"predicate {self.name} takes {self.arity} argument(s) {list(self.param_types)}, got {list(args)}"
            )

    def margin(self, state: SceneArrays | SceneGraph, args: tuple[str, ...]) -> Array:
        """Signed margin m_p: > 0 where the predicate holds, in metres or the predicate's own unit."""
        self._check_args(args)
        arrays = SceneArrays.from_scene(state) if isinstance(state, SceneGraph) else state
        return self.margin_fn(arrays, args, self.params)

    def score(self, state: SceneArrays | SceneGraph, args: tuple[str, ...]) -> Array:
        """Soft score V_p = sigmoid(m_p / T_p) in [0, 1] (Eq. 1)."""
        return sigmoid(self.margin(state, args) / self.temperature)

    def normalised_margin(self, margin: Array, sign: int = 1) -> Array:
        """Signed normalised margin sigma_p * tanh(m_p / c_p) in [-1, 1] (Eq. 3)."""
        if sign not in (1, -1):
            raise GroundingError(f"sign must be +1 or -1, got {sign!r}")
        return sign * tanh(margin / self.scale)
