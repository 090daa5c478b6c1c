"""Live ManiSkill env -> scene graph.

Task-agnostic: the caller names which env attributes are objects (``obj``, ``cubeA`` ...) and which
fixed reference poses exist; nothing here knows about PushCube. ManiSkill itself is never imported
here: the env is read through its public attributes only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from grounding.errors import GroundingError
from grounding.predicates import SceneArrays, yaw_of
from grounding.scene import POSE_TYPE, ObjectState, RobotState, SceneGraph, Vec3


@dataclass(frozen=True)
class ObjectBinding:
    """Which env actor (attribute of ``env.unwrapped``) stands for a named scene object, and its shape."""

    name: str
    type: str
    actor: str
    size: Vec3
    shape: str = "box"  # one of SHAPES

    @property
    def yaw_symmetry(self) -> float | None:
        """The smallest turn about z (rad) that leaves the shape as it was: a box with a square footprint a
        quarter turn, another box a half turn; None where a turn shows nothing (a cylinder, a sphere)."""
        if self.shape != "box":
            return None
        return math.pi / 2 if math.isclose(self.size[0], self.size[1], rel_tol=1e-6) else math.pi


SHAPES = ("box", "cylinder", "sphere")


@dataclass(frozen=True)
class PoseBinding:
    """A named reference pose: fixed coordinates, a tolerance radius (0: the predicate's own) and its turn
    about z (rad; None: it has no orientation, as a goal marker)."""

    name: str
    position: Vec3
    radius: float = 0.0
    yaw: float | None = None


def _first_row(tensor: Any) -> list[float]:
    values = tensor.detach().cpu().numpy() if hasattr(tensor, "detach") else tensor
    values = values.reshape(-1, values.shape[-1])[0]
    return [float(v) for v in values]


def actor_pose(env: Any, attribute: str) -> tuple[Vec3, tuple[float, float, float, float]]:
    """Return position and wxyz quaternion of the actor ``env.unwrapped.<attribute>``."""
    unwrapped = env.unwrapped
    actor = getattr(unwrapped, attribute, None)
    if actor is None or not hasattr(actor, "pose"):
        raise GroundingError(f"env {type(unwrapped).__name__} has no actor attribute {attribute!r}")
    p = _first_row(actor.pose.p)
    q = _first_row(actor.pose.q)
    return (p[0], p[1], p[2]), (q[0], q[1], q[2], q[3])


def robot_state(env: Any) -> RobotState:
    """Read TCP pose and finger distance (sum of the two finger joints, as on the Panda)."""
    agent = env.unwrapped.agent
    p = _first_row(agent.tcp.pose.p)
    q = _first_row(agent.tcp.pose.q)
    qpos = _first_row(agent.robot.get_qpos())
    return RobotState(
        tcp_position=(p[0], p[1], p[2]),
        tcp_orientation=(q[0], q[1], q[2], q[3]),
        gripper_width=float(qpos[-1] + qpos[-2]),
    )


def scene_from_env(
    env: Any,
    objects: Sequence[ObjectBinding],
    poses: Sequence[PoseBinding],
    meta: Mapping[str, Any] | None = None,
) -> SceneGraph:
    """Snapshot the env's named actors, the robot and the given reference poses."""
    states = []
    for binding in objects:
        position, orientation = actor_pose(env, binding.actor)
        states.append(ObjectState(binding.name, binding.type, position, orientation, binding.size))
    for pose in poses:
        diameter = 2.0 * pose.radius
        turn = 0.0 if pose.yaw is None else pose.yaw
        orientation = (math.cos(turn / 2), 0.0, 0.0, math.sin(turn / 2))
        states.append(
            ObjectState(
                pose.name,
                POSE_TYPE,
                pose.position,
                orientation,
                (diameter, diameter, 0.0),
                has_yaw=pose.yaw is not None,
            )
        )
    return SceneGraph(objects=tuple(states), robot=robot_state(env), meta=dict(meta or {}))


def scene_arrays(
    env: Any,
    objects: Sequence[ObjectBinding],
    pose_positions: Mapping[str, Vec3],
    pose_radii: Mapping[str, float],
    pose_yaws: Mapping[str, float] | None = None,
) -> SceneArrays:
    """Read the env straight into the arrays margins take, without building a scene graph.

    The residual reward reads the scene every step; this skips the graph's Python objects. Positions
    are the simulator's float32 values widened to float64, the gripper width their float32 sum. Yaws are
    read only where an orientation predicate needs them (``pose_yaws`` given): the poses' and every object's.
    """
    unwrapped = env.unwrapped
    positions = {name: np.asarray(p, dtype=np.float64) for name, p in pose_positions.items()}
    sizes = {name: np.array([2 * radius, 2 * radius, 0.0]) for name, radius in pose_radii.items()}
    yaws = {name: np.float64(yaw) for name, yaw in (pose_yaws or {}).items()}
    for binding in objects:
        actor = getattr(unwrapped, binding.actor, None)
        if actor is None or not hasattr(actor, "pose"):
            raise GroundingError(f"env {type(unwrapped).__name__} has no actor attribute {binding.actor!r}")
        positions[binding.name] = actor.pose.p[0].numpy().astype(np.float64)
        sizes[binding.name] = np.asarray(binding.size)
        if pose_yaws is not None:
            yaws[binding.name] = np.float64(yaw_of(actor.pose.q[0].numpy()))
    agent = unwrapped.agent
    qpos = agent.robot.get_qpos()[0].numpy()
    return SceneArrays(
        positions, sizes, agent.tcp.pose.p[0].numpy().astype(np.float64), np.float64(qpos[-1] + qpos[-2]), yaws
    )
