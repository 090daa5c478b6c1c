"""The predicate repertoire: margin functions, and their thresholds read from a task's config.

Every margin is in metres. Thresholds are not defaults in code: each task's ``task.toml`` gives them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from grounding.errors import GroundingError
from grounding.predicates import Array, MarginFn, SceneArrays, SoftPredicate, minimum, norm


def at_pose_margin(state: SceneArrays, args: tuple[str, ...], params: Mapping[str, float]) -> Array:
    """``tau - ||x_o - p||`` for a point pose.

    A pose with a size is a region (PushCube's goal disc): the object must lie within its radius
    (size_x / 2) in xy and within ``tau`` of its height, so a cube lifted above it is not "at" it.
    """
    obj, pose = args
    offset = state.position(obj) - state.position(pose)
    radius = state.sizes[pose][..., 0] / 2 if pose in state.sizes else 0.0
    if float(_max(radius)) > 0:
        return minimum(radius - norm(offset[..., :2]), params["tau"] - (offset[..., 2] * offset[..., 2]) ** 0.5)
    return params["tau"] - norm(offset)


def gripper_open_margin(state: SceneArrays, args: tuple[str, ...], params: Mapping[str, float]) -> Array:
    """``w - w_min``: finger distance above the open threshold."""
    return state.gripper_width - params["w_min"]


def tcp_near_margin(state: SceneArrays, args: tuple[str, ...], params: Mapping[str, float]) -> Array:
    """``delta - ||x_tcp - x_o||``."""
    (obj,) = args
    return params["delta"] - norm(state.tcp_position - state.position(obj))


def holding_margin(state: SceneArrays, args: tuple[str, ...], params: Mapping[str, float]) -> Array:
    """The TCP sits within ``radius`` of the object and the fingers are closed on it.

    Closed on it means the finger distance lies in [w_lo, w_hi]: below w_lo the fingers would be
    inside the object, above w_hi they do not touch it.
    """
    (obj,) = args
    near = params["radius"] - norm(state.tcp_position - state.position(obj))
    width = state.gripper_width
    closed = minimum(params["w_hi"] - width, width - params["w_lo"])
    return minimum(near, closed)


def on_margin(state: SceneArrays, args: tuple[str, ...], params: Mapping[str, float]) -> Array:
    """``a`` rests on ``b``: xy offset within ``tau_xy`` and a's bottom within ``tau_z`` of b's top."""
    top, bottom = args
    offset = state.position(top) - state.position(bottom)
    xy = params["tau_xy"] - norm(offset[..., :2])
    stacked_gap = (state.sizes[top][..., 2] + state.sizes[bottom][..., 2]) / 2
    gap = offset[..., 2] - stacked_gap
    z = params["tau_z"] - (gap * gap) ** 0.5
    return minimum(xy, z)


def next_to_margin(state: SceneArrays, args: tuple[str, ...], params: Mapping[str, float]) -> Array:
    """``a`` stands beside ``b``: centres within ``d_max`` in xy, at the same height within ``tau_z``."""
    first, second = args
    offset = state.position(first) - state.position(second)
    return minimum(params["d_max"] - norm(offset[..., :2]), params["tau_z"] - (offset[..., 2] * offset[..., 2]) ** 0.5)


def clear_margin(state: SceneArrays, args: tuple[str, ...], params: Mapping[str, float]) -> Array:
    """Nothing rests on ``o``: the least any other object misses ``on(other, o)`` by (``on``'s margin with
    this predicate's own ``tau_xy`` and ``tau_z``), negated; ``tau_xy`` with no other object.

    The other objects are the entries with a height: a reference pose has none (its size is
    ``(2r, 2r, 0)``, or no size at all).
    """
    (obj,) = args
    others = [name for name, size in state.sizes.items() if name != obj and _max(size[..., 2]) > 0]
    if not others:
        return params["tau_xy"] + 0.0 * state.position(obj)[..., 0]
    margin = -on_margin(state, (others[0], obj), params)
    for other in others[1:]:
        margin = minimum(margin, -on_margin(state, (other, obj), params))
    return margin


def _max(value: Any) -> float:
    return float(value.max()) if hasattr(value, "max") else float(value)


# name -> (argument types, margin function, the thresholds it needs)
REPERTOIRE: dict[str, tuple[tuple[str, ...], MarginFn, tuple[str, ...]]] = {
    "at_pose": (("block", "pose"), at_pose_margin, ("tau",)),
    "gripper_open": ((), gripper_open_margin, ("w_min",)),
    "tcp_near": (("block",), tcp_near_margin, ("delta",)),
    "holding": (("block",), holding_margin, ("radius", "w_lo", "w_hi")),
    "on": (("block", "block"), on_margin, ("tau_xy", "tau_z")),
    "next_to": (("block", "block"), next_to_margin, ("d_max", "tau_z")),
    "clear": (("block",), clear_margin, ("tau_xy", "tau_z")),
}

COMMON_PARAMS = ("temperature", "scale", "tolerance")


def build_repertoire(config: Mapping[str, Mapping[str, Any]]) -> dict[str, SoftPredicate]:
    """Return the predicates named in ``config`` (name -> thresholds), checked and typed.

    ``config[name]`` holds ``temperature``, ``scale``, ``tolerance`` and the predicate's own
    thresholds; an optional ``types`` list overrides the argument types.
    """
    predicates: dict[str, SoftPredicate] = {}
    for name, values in config.items():
        if name not in REPERTOIRE:
            raise GroundingError(f"unknown predicate {name!r}; the repertoire has {sorted(REPERTOIRE)}")
        default_types, margin_fn, own_params = REPERTOIRE[name]
        missing = [p for p in (*COMMON_PARAMS, *own_params) if p not in values]
        if missing:
            raise GroundingError(f"predicate {name} misses threshold(s) {missing}")
        unknown = sorted(set(values) - {*COMMON_PARAMS, *own_params, "types"})
        if unknown:
            raise GroundingError(
                f"predicate {name} has unknown setting(s) {unknown}; valid are {sorted({*COMMON_PARAMS, *own_params, 'types'})}"
            )
        types = tuple(str(t) for t in values.get("types", default_types))
        if len(types) != len(default_types):
            raise GroundingError(f"predicate {name} takes {len(default_types)} argument(s), types lists {list(types)}")
        params = {p: _threshold(name, p, values[p]) for p in own_params}
        predicates[name] = SoftPredicate(
            name=name,
            param_types=types,
            margin_fn=margin_fn,
            params=params,
            temperature=_threshold(name, "temperature", values["temperature"]),
            scale=_threshold(name, "scale", values["scale"]),
            tolerance=_threshold(name, "tolerance", values["tolerance"]),
        )
    return predicates


def _threshold(predicate: str, key: str, value: Any) -> float:
    """A threshold: a finite number >= 0 (distances, widths, temperatures); booleans are not numbers."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise GroundingError(f"predicate {predicate}: {key} must be a number, got {value!r}")
    if not math.isfinite(value) or value < 0:
        raise GroundingError(f"predicate {predicate}: {key} must be a finite number >= 0, got {value!r}")
    return float(value)
