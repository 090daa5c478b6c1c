"""Scripted primitives on the real simulator: each ends on its own condition or a step limit.

Every primitive reads the world's scene graph, drives the arm (``invman.sim.arm``) and reports a
PrimitiveResult; success is judged with the task's own soft predicates, so "picked" means
``holding(o)`` holds, and "placed" means ``at_pose(o, p)`` and ``gripper_open()`` hold.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from grounding.atoms import score_atom
from invman.sim.arm import CLOSED, OPEN, Arm, Motion
from invman.sim.world import World


@dataclass(frozen=True)
class PrimitiveResult:
    """What one primitive call did."""

    name: str
    args: tuple[str, ...]
    success: bool
    steps: int
    reason: str

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict."""
        return {
            "name": self.name,
            "args": list(self.args),
            "success": self.success,
            "steps": self.steps,
            "reason": self.reason,
        }


class Primitives:
    """The pick / place / push controllers of one world, sharing one arm."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.arm = Arm(world.env, world.config.primitives, base_mode=world.config.control_mode)
        self._grasp_offset: np.ndarray | None = None  # TCP minus object position, measured at grasp
        # The wrist pitch at grasp time: the object is level in the hand only at this pitch, so it is
        # carried and released at it (released at another pitch it lands tilted).
        self._grasp_pitch = 0.0

    def holds(self, atom: str) -> bool:
        """Whether a ground atom holds (margin > 0) now."""
        return score_atom(self.world.scene(), self.world.config.predicates, atom).margin > 0

    def _result(self, name: str, args: tuple[str, ...], start: int, success: bool, reason: str) -> PrimitiveResult:
        return PrimitiveResult(name, args, success, self.arm.steps - start, reason)

    def _size(self, obj: str) -> np.ndarray:
        return np.asarray(self.world.scene().get(obj).size)

    def pick(self, obj: str, pose: str | None = None) -> PrimitiveResult:
        """Grasp ``obj`` where it lies (``pose`` names the symbolic source; the live position is used),
        the fingers turned to the object's faces (its yaw folded into +-45 degrees: a box's faces repeat
        every quarter turn) when it is turned by more than SQUARES_UP."""
        start = self.arm.steps
        s = self.world.config.primitives
        args = (obj,) if pose is None else (obj, pose)
        self.arm.yaw = _face_yaw(self.world.yaw(obj))
        target = self.world.position(obj)
        above = target + [0.0, 0.0, s.approach_height]
        self.arm.move_to(above, gripper=OPEN, pitch=self.arm.pitch_for(float(target[0])), tolerance=0.01)
        target = self.world.position(obj)
        self._grasp_pitch = self.arm.pitch_for(float(target[0]))
        motion = self.arm.move_to(target, gripper=OPEN, pitch=self._grasp_pitch, speed=s.speed * 0.6)
        self.arm.hold(s.settle_steps * 2, gripper=CLOSED, pitch=self._grasp_pitch)
        self._grasp_offset = self.arm.tcp() - self.world.position(obj)
        lifted = self.world.position(obj) + [0.0, 0.0, s.lift_height]
        self.arm.move_to(lifted, gripper=CLOSED, pitch=self._grasp_pitch, tolerance=0.01)
        ok = self.holds(f"holding({obj})")
        reason = "holding" if ok else f"not holding after grasp ({motion.reason})"
        return self._result("pick", args, start, ok, reason)

    def place(self, obj: str, pose: str) -> PrimitiveResult:
        """Carry the held ``obj`` over ``pose``, lower it, open the fingers, retreat upright."""
        start = self.arm.steps
        s = self.world.config.primitives
        goal = self.world.position(pose)
        offset = self._grasp_offset if self._grasp_offset is not None else np.zeros(3)
        carry = goal + offset + [0.0, 0.0, s.lift_height]
        pitch = self._grasp_pitch
        self.arm.move_to(carry, gripper=CLOSED, pitch=pitch, tolerance=0.006)
        # correct the remaining in-hand offset from the live object position, then lower
        for _ in range(2):
            offset = self.arm.tcp() - self.world.position(obj)
            lowered = goal + offset + [0.0, 0.0, 0.003]
            self.arm.move_to(lowered, gripper=CLOSED, pitch=pitch, speed=s.speed * 0.4, tolerance=0.002)
        self.arm.hold(s.settle_steps * 2, gripper=OPEN, pitch=pitch)
        retreat = self.arm.tcp() + [0.0, 0.0, s.approach_height]
        self.arm.move_to(retreat, gripper=OPEN, pitch=0.0, tolerance=0.01, speed=s.speed * 0.6)
        self._grasp_offset = None
        ok = self.holds(f"at_pose({obj},{pose})") and self.holds("gripper_open()")
        return self._result("place", (obj, pose), start, ok, "placed" if ok else "object not at pose after release")

    def put(self, obj: str, source: str, goal: str) -> PrimitiveResult:
        """Put the held ``obj`` down from pose ``source`` (where it is held) at pose ``goal``."""
        result = self.place(obj, goal)
        return PrimitiveResult("put", (obj, source, goal), result.success, result.steps, result.reason)

    def lift_to(self, obj: str, source: str, goal: str) -> PrimitiveResult:
        """Grasp ``obj`` at ``source`` and hold it with its centre at ``goal`` (a point in the air)."""
        start = self.arm.steps
        s = self.world.config.primitives
        picked = self.pick(obj, source)
        if not picked.success:
            return self._result("lift_to", (obj, source, goal), start, False, picked.reason)
        for _ in range(2):  # the grasp offset as it is now: the object settles in the fingers while it rises
            offset = self.arm.tcp() - self.world.position(obj)
            self.arm.move_to(self.world.position(goal) + offset, gripper=CLOSED, pitch=self._grasp_pitch)
        self.arm.hold(s.settle_steps, gripper=CLOSED, pitch=self._grasp_pitch)
        ok = self.holds(f"holding({obj})") and self.holds(f"at_pose({obj},{goal})")
        reason = "held at the goal" if ok else "not held at the goal"
        return self._result("lift_to", (obj, source, goal), start, ok, reason)

    def push(self, obj: str, source: str, goal: str) -> PrimitiveResult:
        """Push ``obj`` along +x with closed fingertips until it is ``stop_short`` before the goal's x."""
        return self._slide("push", obj, source, goal, direction=1.0)

    def pull(self, obj: str, source: str, goal: str) -> PrimitiveResult:
        """Reach past ``obj`` and draw it along -x, toward the robot, until it is ``stop_short`` past the goal's x."""
        return self._slide("pull", obj, source, goal, direction=-1.0)

    def _slide(self, skill: str, obj: str, source: str, goal: str, direction: float) -> PrimitiveResult:
        """Move ``obj`` along x (``direction`` +1 or -1) with the closed fingertips on its trailing face.

        Settings come from ``[forward.<skill>]``: ``stop_short``, ``contact_gap``, ``<skill>_steps``.
        ``direction`` multiplies exactly (it is +-1.0), so push's arithmetic is the +x case unchanged.
        """
        start = self.arm.steps
        s = self.world.config.primitives
        settings = self.world.config.forward.get(skill, {})
        stop_short = float(settings.get("stop_short", 0.05))
        gap = float(settings.get("contact_gap", 0.012))
        steps = int(settings.get(f"{skill}_steps", 300))
        half = float(self._size(obj)[0]) / 2
        cube = self.world.position(obj)
        target_x = float(self.world.position(goal)[0]) - direction * stop_short
        staging = cube + [-direction * (half + gap + 0.04), 0.0, 0.0]
        self.arm.move_to(staging + [0.0, 0.0, s.approach_height], gripper=CLOSED, tolerance=0.01)
        self.arm.move_to(staging, gripper=CLOSED, speed=s.speed * 0.6)
        motion = Motion(False, 0, "not started")
        for _ in range(steps):
            cube = self.world.position(obj)
            if direction * cube[0] >= direction * target_x - 0.002:
                motion = Motion(True, 0, "reached")
                break
            # the trailing face, never past the stopping point
            trailing = direction * min(direction * cube[0], direction * target_x) - direction * half - direction * gap
            contact = np.array([trailing, cube[1], cube[2]])
            lead = np.array([direction * 0.015, 0.0, 0.0])  # aim a little ahead so the fingertips keep contact
            error = contact + lead - self.arm.tcp()
            translation = np.clip(s.gain * error / 0.1, -0.25, 0.25)
            self.arm.step_toward(translation, self.arm.pitch_for(float(contact[0])), CLOSED)
        else:
            motion = Motion(False, steps, "step limit")
        self.arm.hold(s.settle_steps, gripper=OPEN)
        self.arm.hold(s.settle_steps)
        ok = self.holds(f"at_pose({obj},{goal})") and motion.reached
        reason = f"{skill}ed" if ok else f"{skill} ended: {motion.reason}"
        return self._result(skill, (obj, source, goal), start, ok, reason)

    def upright(self) -> None:
        """Return the wrist upright where it stands and give control back to the base mode."""
        self.arm.yaw = 0.0
        self.arm.move_to(self.arm.tcp(), pitch=0.0, tolerance=0.01, max_steps=40)
        self.arm.release_control()

    def registry(self) -> Mapping[str, Callable[..., PrimitiveResult]]:
        """PDDL action name -> primitive bound to these primitives, for the executor (``skills.SKILLS``)."""
        from invman.sim.skills import SKILLS

        return {name: functools.partial(function, self) for name, function in SKILLS.items()}


# a box turned less than this about z is squared up by the closing fingers: the wrist stays unturned
# (PushCube's cube after a push, a few degrees at most)
SQUARES_UP = np.radians(10.0)


def _face_yaw(yaw: float) -> float:
    """``yaw`` folded into [-pi/4, pi/4) (the same faces of a box, the smallest turn of the wrist), or 0
    below SQUARES_UP."""
    quarter = np.pi / 2
    folded = float((yaw + quarter / 2) % quarter - quarter / 2)
    return folded if abs(folded) > SQUARES_UP else 0.0
