"""The predicate repertoire: margin functions, and their thresholds read from a task's config.

Every margin is in metres. Thresholds are not defaults in code: each task's ``task.toml`` gives them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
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


def oriented_margin(state: SceneArrays, args: tuple[str, ...], params: Mapping[str, float]) -> Array:
    """``tol - |yaw_o - yaw_p|``, the difference folded into the shape's symmetry (``symmetry``, rad: a
    cube's faces repeat every quarter turn), in radians. A pose with no orientation (a goal marker) is
    never matched: the margin is ``tol - symmetry / 2``, the farthest a folded turn can be."""
    return params["tol"] - yaw_error(state, args, params["symmetry"])


def yaw_error(state: SceneArrays, args: tuple[str, ...], symmetry: float) -> Array:
    """|the object's turn about z from the pose's|, folded into [0, symmetry / 2] (rad); toward a pose
    with no orientation the farthest, symmetry / 2."""
    obj, pose = args
    if pose not in state.yaws:
        return symmetry / 2 + 0.0 * _object_yaw(state, obj)
    folded = signed_yaw_error(state, args, symmetry)
    return (folded * folded) ** 0.5


def _object_yaw(state: SceneArrays, obj: str) -> Array:
    if obj not in state.yaws:
        raise GroundingError(f"object {obj!r} has no orientation in this scene; an orientation predicate needs one")
    return state.yaws[obj]


def signed_yaw_error(state: SceneArrays, args: tuple[str, ...], symmetry: float) -> Array:
    """The object's turn about z from the pose's, folded into [-symmetry / 2, symmetry / 2) (rad): which
    way to turn it back, as well as how far; 0 toward a pose with no orientation (nothing to turn to)."""
    obj, pose = args
    if pose not in state.yaws:
        return 0.0 * state.position(obj)[..., 0]
    difference = _object_yaw(state, obj) - state.yaws[pose]
    return (difference + symmetry / 2) % symmetry - symmetry / 2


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
    "oriented": (("block", "pose"), oriented_margin, ("tol", "symmetry")),
}

# the predicates that read an orientation (SceneArrays.yaws) rather than positions alone: HER, which
# relabels goal positions, keeps their stored margins (invman.residual.observation)
READS_YAW = frozenset({"oriented"})

# the predicates whose margin is the same with their two arguments swapped: next_to(a, b) and
# next_to(b, a) are one fact, which I(o) lists twice when the demos show both
SYMMETRIC = frozenset({"next_to"})

COMMON_PARAMS = ("temperature", "scale", "tolerance")

# what a user states rather than what demos show: at_pose's tau is the success tolerance itself, as
# oriented's tol is; oriented's symmetry is the objects' shape's (the task's load checks it)
REQUIREMENTS: dict[str, tuple[str, ...]] = {"at_pose": ("tau",), "oriented": ("tol", "symmetry")}


def gripper_width(state: SceneArrays, args: tuple[str, ...]) -> Array:
    """The distance between the fingers."""
    return state.gripper_width


def tcp_distance(state: SceneArrays, args: tuple[str, ...]) -> Array:
    """The TCP's distance to the object's centre."""
    return norm(state.tcp_position - state.position(args[0]))


def xy_offset(state: SceneArrays, args: tuple[str, ...]) -> Array:
    """The distance between two centres in the table's plane."""
    return norm((state.position(args[0]) - state.position(args[1]))[..., :2])


def stacked_gap(state: SceneArrays, args: tuple[str, ...]) -> Array:
    """How far the first object's bottom is from the second's top, up or down."""
    top, bottom = args
    gap = state.position(top)[..., 2] - state.position(bottom)[..., 2]
    gap = gap - (state.sizes[top][..., 2] + state.sizes[bottom][..., 2]) / 2
    return (gap * gap) ** 0.5


def height_offset(state: SceneArrays, args: tuple[str, ...]) -> Array:
    """How far two centres are apart in height."""
    dz = state.position(args[0])[..., 2] - state.position(args[1])[..., 2]
    return (dz * dz) ** 0.5


@dataclass(frozen=True)
class Bound:
    """One threshold of a predicate as ``invman fit`` sees it: the quantity it bounds and on which side
    the predicate holds. Every margin of the repertoire but at_pose's and clear's is the least of its
    bounds' ``threshold - feature`` (``holds_below``) or ``feature - threshold`` (a test checks this).

    ``contact``: the quantity is a distance whose perfect value is 0 (a resting contact, a grasp), so
    an object within the fit's slack of 0 passes it. ``reach``: the predicate says the hand can act on
    the object, which no demo shows ending; with no counter-example its bound takes in every distance
    the demos show instead of the distances where it was seen holding.
    """

    feature: Callable[[SceneArrays, tuple[str, ...]], Array]
    holds_below: bool
    contact: bool = False
    reach: bool = False


BOUNDS: dict[str, dict[str, Bound]] = {
    "gripper_open": {"w_min": Bound(gripper_width, holds_below=False)},
    "tcp_near": {"delta": Bound(tcp_distance, holds_below=True, contact=True, reach=True)},
    "holding": {
        "radius": Bound(tcp_distance, holds_below=True, contact=True),
        "w_lo": Bound(gripper_width, holds_below=False),
        "w_hi": Bound(gripper_width, holds_below=True),
    },
    "on": {
        "tau_xy": Bound(xy_offset, holds_below=True, contact=True),
        "tau_z": Bound(stacked_gap, holds_below=True, contact=True),
    },
    "next_to": {
        "d_max": Bound(xy_offset, holds_below=True, contact=True),
        "tau_z": Bound(height_offset, holds_below=True, contact=True),
    },
}

# clear(o) is "no on(x, o)": its thresholds are on's, fitted on on's examples
FITTED_AS: dict[str, str] = {"clear": "on"}


def check_predicate_tables(config: Mapping[str, Mapping[str, Any]]) -> None:
    """Check ``[predicates.*]`` tables that may leave thresholds out (``invman fit`` supplies them):
    known predicates, known keys, numbers where numbers belong."""
    for name, values in config.items():
        _checked_table(name, values)


def build_repertoire(config: Mapping[str, Mapping[str, Any]]) -> dict[str, SoftPredicate]:
    """Return the predicates named in ``config`` (name -> thresholds), checked and typed.

    ``config[name]`` holds ``temperature``, ``scale``, ``tolerance`` and the predicate's own
    thresholds; an optional ``types`` list overrides the argument types.
    """
    predicates: dict[str, SoftPredicate] = {}
    for name, values in config.items():
        types, params = _checked_table(name, values)
        _, margin_fn, own_params = REPERTOIRE[name]
        missing = [p for p in (*COMMON_PARAMS, *own_params) if p not in values]
        if missing:
            raise GroundingError(f"predicate {name} misses threshold(s) {missing}")
        predicates[name] = SoftPredicate(
            name=name,
            param_types=types,
            margin_fn=margin_fn,
            params={p: params[p] for p in own_params},
            temperature=params["temperature"],
            scale=params["scale"],
            tolerance=params["tolerance"],
        )
    return predicates


def _checked_table(name: str, values: Any) -> tuple[tuple[str, ...], dict[str, float]]:
    """A predicate's table: its argument types and the numbers it gives (not necessarily all)."""
    if name not in REPERTOIRE:
        raise GroundingError(f"unknown predicate {name!r}; the repertoire has {sorted(REPERTOIRE)}")
    if not isinstance(values, Mapping):
        raise GroundingError(f"[predicates.{name}] must be a table of thresholds, got {values!r}")
    default_types, _, own_params = REPERTOIRE[name]
    valid = {*COMMON_PARAMS, *own_params, "types"}
    unknown = sorted(set(values) - valid)
    if unknown:
        raise GroundingError(f"predicate {name} has unknown setting(s) {unknown}; valid are {sorted(valid)}")
    raw_types = values.get("types", default_types)
    if isinstance(raw_types, str) or not isinstance(raw_types, list | tuple):
        raise GroundingError(f"predicate {name}: types must be a list of type names, got {raw_types!r}")
    types = tuple(str(t) for t in raw_types)
    if len(types) != len(default_types):
        raise GroundingError(f"predicate {name} takes {len(default_types)} argument(s), types lists {list(types)}")
    numbers = {key: _threshold(name, key, value) for key, value in values.items() if key != "types"}
    if name in READS_YAW and {"tol", "symmetry"} <= set(numbers):
        if not 0 < numbers["symmetry"] <= 2 * math.pi:
            raise GroundingError(
                f"predicate {name}: symmetry must be a turn in (0, 2 pi] rad (a cube's is pi/2 = 1.5708), "
                f"got {numbers['symmetry']!r}"
            )
        if numbers["tol"] >= numbers["symmetry"] / 2:
            raise GroundingError(
                f"predicate {name}: tol {numbers['tol']:g} rad is at or beyond half its symmetry "
                f"({numbers['symmetry'] / 2:g} rad), so every orientation would hold; give a tol below that"
            )
    return types, numbers


def _threshold(predicate: str, key: str, value: Any) -> float:
    """A threshold: a finite number >= 0 (distances, widths, temperatures); booleans are not numbers."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise GroundingError(f"predicate {predicate}: {key} must be a number, got {value!r}")
    if not math.isfinite(value) or value < 0:
        raise GroundingError(f"predicate {predicate}: {key} must be a finite number >= 0, got {value!r}")
    return float(value)
