"""Scene graph: a plain, serialisable snapshot of the continuous world."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

from grounding.errors import GroundingError

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]

POSE_TYPE = "pose"


@dataclass(frozen=True)
class ObjectState:
    """One named thing: a physical object, or a reference pose (type ``pose``).

    ``size`` is the full extent in metres; for a pose, ``size[0] / 2`` is its tolerance radius
    (0 means "use the predicate's own tolerance"). ``has_yaw``: whether its turn about z means anything;
    a pose taken from an actor (a goal marker) has none, so no orientation predicate holds at it.
    """

    name: str
    type: str
    position: Vec3
    orientation: Quat = (1.0, 0.0, 0.0, 0.0)
    size: Vec3 = (0.0, 0.0, 0.0)
    has_yaw: bool = True


@dataclass(frozen=True)
class RobotState:
    """Tool-centre-point pose and the distance between the gripper's fingers (metres)."""

    tcp_position: Vec3
    tcp_orientation: Quat = (1.0, 0.0, 0.0, 0.0)
    gripper_width: float = 0.0


@dataclass(frozen=True)
class SceneGraph:
    """Objects (poses included) and the robot."""

    objects: tuple[ObjectState, ...]
    robot: RobotState
    meta: dict[str, Any] = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        names = [o.name for o in self.objects]
        duplicates = sorted({n for n in names if names.count(n) > 1})
        if duplicates:
            raise GroundingError(f"scene has duplicate object names {duplicates}")

    def get(self, name: str) -> ObjectState:
        """Return the object called ``name``."""
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise GroundingError(f"no object {name!r} in scene; objects are {[o.name for o in self.objects]}")

    def of_type(self, type_name: str) -> list[ObjectState]:
        """Return the objects of one type, in scene order."""
        return [o for o in self.objects if o.type == type_name]

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict; ``from_dict`` inverts it exactly."""
        return {
            "objects": [
                {
                    "name": o.name,
                    "type": o.type,
                    "position": list(o.position),
                    "orientation": list(o.orientation),
                    "size": list(o.size),
                    **({} if o.has_yaw else {"has_yaw": False}),  # written only where false: older files stay the same
                }
                for o in self.objects
            ],
            "robot": {
                "tcp_position": list(self.robot.tcp_position),
                "tcp_orientation": list(self.robot.tcp_orientation),
                "gripper_width": self.robot.gripper_width,
            },
            "meta": dict(self.meta),
        }

    @classmethod
    def from_dict(cls, data: Any) -> SceneGraph:
        """Build a scene from ``to_dict`` output; missing or malformed fields raise GroundingError."""
        try:
            objects = tuple(
                ObjectState(
                    name=str(o["name"]),
                    type=str(o["type"]),
                    position=_vec(o["position"], 3, f"objects[{i}].position"),
                    orientation=_vec(o.get("orientation", [1.0, 0.0, 0.0, 0.0]), 4, f"objects[{i}].orientation"),
                    size=_vec(o.get("size", [0.0, 0.0, 0.0]), 3, f"objects[{i}].size"),
                    has_yaw=_flag(o.get("has_yaw", True), f"objects[{i}].has_yaw"),
                )
                for i, o in enumerate(data["objects"])
            )
            robot_data = data["robot"]
            robot = RobotState(
                tcp_position=_vec(robot_data["tcp_position"], 3, "robot.tcp_position"),
                tcp_orientation=_vec(
                    robot_data.get("tcp_orientation", [1.0, 0.0, 0.0, 0.0]), 4, "robot.tcp_orientation"
                ),
                gripper_width=_number(robot_data["gripper_width"], "robot.gripper_width"),
            )
        except (KeyError, TypeError, AttributeError) as exc:
            raise GroundingError(f"scene graph misses or mistypes field {exc}; expected objects[] and robot") from exc
        return cls(objects=objects, robot=robot, meta=dict(data.get("meta", {})))

    def to_json(self) -> str:
        """Serialise to JSON text (floats round-trip exactly)."""
        return json.dumps(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> SceneGraph:
        """Parse JSON text written by ``to_json``."""
        try:
            return cls.from_dict(json.loads(text))
        except json.JSONDecodeError as exc:
            raise GroundingError(f"scene graph is not valid JSON: {exc}") from exc


def _number(value: Any, where: str) -> float:
    """A finite float: NaN or infinity in a scene would score every predicate as false."""
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise GroundingError(f"{where} must be a number, got {value!r}")
    try:
        number = float(value)
    except ValueError:
        raise GroundingError(f"{where} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise GroundingError(f"{where} must be finite, got {value!r}")
    return number


def _flag(value: Any, where: str) -> bool:
    if not isinstance(value, bool):
        raise GroundingError(f"{where} must be true or false, got {value!r}")
    return value


def _vec(values: Any, length: int, where: str) -> Any:
    if isinstance(values, str | bytes) or not hasattr(values, "__iter__"):
        raise GroundingError(f"{where} must be a list of {length} numbers, got {values!r}")
    items = tuple(_number(v, f"{where}[{i}]") for i, v in enumerate(values))
    if len(items) != length:
        raise GroundingError(f"{where} has {len(items)} numbers, expected {length}")
    return items
