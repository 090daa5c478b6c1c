"""Scripted primitives on the real simulator: each ends on its own condition or a step limit.

Every primitive reads the world's scene graph, drives the arm (``invman.sim.arm``) and reports a
PrimitiveResult; success is judged with the task's own soft predicates, so "picked" means
``holding(o)`` holds, and "placed" means ``at_pose(o, p)`` and ``gripper_open()`` hold.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from grounding.atoms import score_atom
from invman.errors import ConfigError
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
        self.unjudged = False  # set by holds() where the task's predicates have no thresholds yet

    def holds(self, atom: str) -> bool:
        """Whether a ground atom holds (margin > 0) now.

        A task folder that leaves its thresholds to ``invman fit`` cannot judge its primitives before the
        fit, and the fit needs their demos first: there every atom counts as holding, the motions run as
        scripted, and ``unjudged`` tells the recorder that no success was measured."""
        try:
            predicates = self.world.config.predicates
        except ConfigError:
            self.unjudged = True
            return True
        return score_atom(self.world.scene(), predicates, atom).margin > 0

    def _result(self, name: str, args: tuple[str, ...], start: int, success: bool, reason: str) -> PrimitiveResult:
        return PrimitiveResult(name, args, success, self.arm.steps - start, reason)

    def _size(self, obj: str) -> np.ndarray:
        return np.asarray(self.world.scene().get(obj).size)

    def pick(self, obj: str, pose: str | None = None, toward: tuple[np.ndarray, ...] = ()) -> PrimitiveResult:
        """Grasp ``obj`` where it lies (``pose`` names the symbolic source; the live position is used),
        the fingers turned to the object's faces (its yaw folded into +-45 degrees: a box's faces repeat
        every quarter turn) when it is turned by more than SQUARES_UP. With other objects within
        CROWDED (or points ``toward`` which it will be set down), of the two pairs of faces it takes the
        one whose fingers point away from them: open fingers span 8 cm and would land on a neighbour."""
        start = self.arm.steps
        s = self.world.config.primitives
        args = (obj,) if pose is None else (obj, pose)
        self.arm.yaw = self._grasp_yaw(obj, toward)
        target = self.world.position(obj)
        above = target + [0.0, 0.0, s.approach_height]
        self.arm.move_to(above, gripper=OPEN, pitch=self.arm.pitch_for(float(target[0])), tolerance=0.01)
        target = self.world.position(obj)
        self._grasp_pitch = self.arm.pitch_for(float(target[0]))
        descent = DOWN_ONTO_SUPPORT if self._rests_on_others(obj) else 0.6
        motion = self.arm.move_to(target, gripper=OPEN, pitch=self._grasp_pitch, speed=s.speed * descent)
        self.arm.hold(s.settle_steps * 2, gripper=CLOSED, pitch=self._grasp_pitch)
        self._grasp_offset = self.arm.tcp() - self.world.position(obj)
        lifted = self.world.position(obj) + [0.0, 0.0, s.lift_height]
        self.arm.move_to(lifted, gripper=CLOSED, pitch=self._grasp_pitch, tolerance=0.01)
        ok = self.holds(f"holding({obj})")
        reason = "holding" if ok else f"not holding after grasp ({motion.reason})"
        return self._result("pick", args, start, ok, reason)

    def _rests_on_others(self, obj: str) -> bool:
        """Whether another object lies under ``obj``: its centre below obj's bottom and within their
        half-widths of obj's in xy."""
        here, size = self.world.position(obj), self._size(obj)
        for other in self.world.config.objects:
            if other.name == obj:
                continue
            there, reach = self.world.position(other.name), (size[:2] + self._size(other.name)[:2]) / 2
            if there[2] < here[2] - size[2] / 2 and bool(np.all(np.abs(there[:2] - here[:2]) < reach)):
                return True
        return False

    def _grasp_yaw(self, obj: str, toward: tuple[np.ndarray, ...]) -> float:
        """The wrist's yaw for grasping ``obj``: its faces' (``_face_yaw``), or the other pair of faces where
        that turns the fingers further from every neighbour's direction (they close along world y at
        yaw 0: their axis is at yaw - 90 degrees)."""
        face = _face_yaw(self.world.yaw(obj))
        here = self.world.position(obj)[:2]
        points = [*(np.asarray(p)[:2] for p in toward)]
        points += [self.world.position(o.name)[:2] for o in self.world.config.objects if o.name != obj]
        directions = _crowding(here, points)
        if not directions:
            return face
        other = face - np.pi / 2 if face >= 0 else face + np.pi / 2
        chosen = other if _alignment(other, directions) < _alignment(face, directions) - 1e-6 else face
        return self._nearest_turn(chosen)

    def face_yaw(self, obj: str) -> float:
        """The wrist yaw whose fingers close square on ``obj``'s faces, however little it is turned (its yaw
        folded into +-45 degrees), as the turn nearest the wrist's present one."""
        quarter = np.pi / 2
        return self._nearest_turn(float((self.world.yaw(obj) + quarter / 2) % quarter - quarter / 2))

    def hand_yaw_for(self, objects: list[str]) -> float:
        """A wrist yaw for grasping each of ``objects`` with the wrist unturned afterwards (the residual's
        4-D action cannot turn it): the one, in steps of 15 degrees, whose fingers point furthest from
        every other object within CROWDED of one of them; 0 where none is (a lone object)."""
        directions = []
        for obj in objects:
            others = [self.world.position(o.name)[:2] for o in self.world.config.objects if o.name != obj]
            directions += _crowding(self.world.position(obj)[:2], others)
        return self._yaw_away_from(directions) if directions else 0.0

    def _yaw_away_from(self, directions: list[np.ndarray]) -> float:
        """The wrist yaw, in steps of 15 degrees, whose fingers point furthest from every one of
        ``directions`` (xy), as the turn nearest the wrist's present one."""
        candidates = [float(np.radians(d)) for d in range(0, 180, 15)]
        return self._nearest_turn(min(candidates, key=lambda yaw: _alignment(yaw, directions)))

    def _square_to(self, line: np.ndarray) -> None:
        """Turn the wrist (and the held box with it) so the fingers close across ``line`` (xy): the box then
        faces along it, and no finger points at what stands on it."""
        self.arm.yaw = self._nearest_turn(float(np.arctan2(line[1], line[0])))  # fingers at yaw - 90: across it

    def _nearest_turn(self, yaw: float) -> float:
        """``yaw`` or the same grasp half a turn round, whichever is nearer the wrist's yaw now (the wrist
        turns slowly, and a motion that has not turned it in time stalls)."""
        now = self.arm.wrist_yaw()
        return min((yaw, yaw + np.pi, yaw - np.pi), key=lambda y: abs(_wrapped(y - now)))

    def place(self, obj: str, pose: str) -> PrimitiveResult:
        """Carry the held ``obj`` over ``pose``, lower it, open the fingers, retreat upright. With other
        objects within CROWDED of ``pose`` the held box is turned on the way so that the fingers open
        away from them: opening, each finger reaches about 3 cm beyond a 4 cm box's face and pushes a
        neighbour standing in line with it (a held box turned about z lands on the same place)."""
        start = self.arm.steps
        goal = self.world.position(pose)
        others = [self.world.position(o.name)[:2] for o in self.world.config.objects if o.name != obj]
        directions = _crowding(goal[:2], others)
        if directions:
            self.arm.yaw = self._yaw_away_from(directions)
        self._release_at(obj, goal)
        ok = self.holds(f"at_pose({obj},{pose})") and self.holds("gripper_open()")
        return self._result("place", (obj, pose), start, ok, "placed" if ok else "object not at pose after release")

    def _release_at(self, obj: str, goal: np.ndarray) -> None:
        """Carry the held ``obj`` until its centre is over ``goal``, lower it there, open, retreat upright."""
        s = self.world.config.primitives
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

    def stack(self, obj: str, source: str, base: str, base_pose: str) -> PrimitiveResult:
        """Pick ``obj`` at ``source`` and set it on top of ``base`` (which stands at ``base_pose``), centred."""
        start = self.arm.steps
        args = (obj, source, base, base_pose)
        picked = self.pick(obj, source)
        if not picked.success:
            return self._result("stack", args, start, False, picked.reason)
        height = (self._size(obj)[2] + self._size(base)[2]) / 2
        self._release_at(obj, self.world.position(base) + [0.0, 0.0, height])
        ok = self.holds(f"on({obj},{base})") and self.holds("gripper_open()")
        return self._result("stack", args, start, ok, "stacked" if ok else f"{obj} not on {base} after release")

    def place_beside(self, obj: str, source: str, base: str, base_pose: str) -> PrimitiveResult:
        """Pick ``obj`` at ``source`` and set it down beside ``base`` (which stands at ``base_pose``): its centre
        ``[forward.place_beside] spacing`` from base's, on the side ``obj`` came from, or the nearest side
        (in steps of 30 degrees) with no third object within that spacing."""
        start = self.arm.steps
        args = (obj, source, base, base_pose)
        spacing = self.world.config.forward_settings("place_beside").spacing
        at = self.world.position(base)
        away = (self.world.position(obj) - at)[:2]
        heading = float(np.arctan2(away[1], away[0]))
        others = [self.world.position(o.name)[:2] for o in self.world.config.objects if o.name not in (obj, base)]
        sides = [heading + np.radians(d) for d in (0, 30, -30, 60, -60, 90, -90, 120, -120, 150, -150, 180)]
        free = [
            s
            for s in sides
            if all(np.linalg.norm(at[:2] + spacing * np.array([np.cos(s), np.sin(s)]) - o) > spacing for o in others)
        ]
        side = free[0] if free else heading
        direction = np.array([np.cos(side), np.sin(side)])
        picked = self.pick(obj, source, toward=(at,))
        if not picked.success:
            return self._result("place_beside", args, start, False, picked.reason)
        self._square_to(direction)
        self._release_at(obj, at + [*(spacing * direction), 0.0])
        ok = self.holds(f"next_to({obj},{base})") and self.holds("gripper_open()")
        return self._result("place_beside", args, start, ok, "beside" if ok else f"{obj} not beside {base}")

    def stack_on_pair(self, obj: str, source: str, left: str, right: str) -> PrimitiveResult:
        """Pick ``obj`` at ``source`` and set it across ``left`` and ``right``, centred between them."""
        start = self.arm.steps
        args = (obj, source, left, right)
        picked = self.pick(obj, source)
        if not picked.success:
            return self._result("stack_on_pair", args, start, False, picked.reason)
        self._square_to((self.world.position(right) - self.world.position(left))[:2])
        under = (self.world.position(left) + self.world.position(right)) / 2
        height = max(self.world.position(left)[2], self.world.position(right)[2]) - under[2]
        height += (self._size(obj)[2] + self._size(left)[2]) / 2
        self._release_at(obj, under + [0.0, 0.0, height])
        ok = all(self.holds(a) for a in (f"on({obj},{left})", f"on({obj},{right})", "gripper_open()"))
        return self._result("stack_on_pair", args, start, ok, "stacked" if ok else f"{obj} not on {left} and {right}")

    def lift_off_pair(self, obj: str, left: str, right: str) -> PrimitiveResult:
        """Grasp ``obj`` where it rests across ``left`` and ``right`` and lift it off both."""
        ended = (f"on({obj},{left})", f"on({obj},{right})")
        return self._pick_off("lift_off_pair", (obj, left, right), ended, f"{obj} still on {left} or {right}")

    def pick_beside(self, obj: str, other: str) -> PrimitiveResult:
        """Grasp ``obj`` where it stands beside ``other`` and lift it away."""
        return self._pick_off("pick_beside", (obj, other), (f"next_to({obj},{other})",), f"{obj} still beside {other}")

    def _pick_off(self, name: str, args: tuple[str, ...], ended: tuple[str, ...], still: str) -> PrimitiveResult:
        """Grasp ``args[0]`` where it lies; it succeeds when holding it and none of ``ended`` holds any more."""
        picked = self.pick(args[0])
        ok = picked.success and not any(self.holds(atom) for atom in ended)
        reason = "holding" if ok else picked.reason if not picked.success else still
        return PrimitiveResult(name, args, ok, picked.steps, reason)

    def unstack(self, obj: str, base: str) -> PrimitiveResult:
        """Grasp ``obj`` where it rests on ``base`` and lift it off."""
        return self._pick_off("unstack", (obj, base), (f"on({obj},{base})",), f"{obj} still on {base}")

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
        """Push ``obj`` from ``source`` toward ``goal`` with closed fingertips until it is ``stop_short`` before
        the goal (PushCube: along +x, away from the robot)."""
        return self._slide("push", obj, source, goal)

    def pull(self, obj: str, source: str, goal: str) -> PrimitiveResult:
        """Reach past ``obj`` and draw it from ``source`` toward ``goal`` until it is ``stop_short`` before the
        goal (PullCube: along -x, toward the robot)."""
        return self._slide("pull", obj, source, goal)

    def _slide(self, skill: str, obj: str, source: str, goal: str) -> PrimitiveResult:
        """Move ``obj`` along the line from pose ``source`` to pose ``goal`` (in xy) with the closed
        fingertips on its trailing face; a push and a pull differ only in where that face is.

        Settings come from ``[forward.<skill>]``: ``stop_short``, ``contact_gap``, ``<skill>_steps``.
        Distances are measured along the line's unit vector ``d``; on an axis (``d`` = (+-1, 0), as in
        PushCube and PullCube, whose goals lie on the cube's x line) every product with ``d`` is exact,
        so the arithmetic is the axis-aligned one unchanged.
        """
        start = self.arm.steps
        s = self.world.config.primitives
        settings = self.world.config.forward_settings(skill)
        stop_short, gap, steps = settings.stop_short, settings.contact_gap, getattr(settings, f"{skill}_steps")
        half = float(self._size(obj)[0]) / 2
        d = _slide_direction(self.world.position(source), self.world.position(goal))
        cube = self.world.position(obj)
        target = float(self.world.position(goal)[:2] @ d) - stop_short  # the stop, as a distance along d
        staging = cube - [*((half + gap + 0.04) * d), 0.0]
        self.arm.move_to(staging + [0.0, 0.0, s.approach_height], gripper=CLOSED, tolerance=0.01)
        self.arm.move_to(staging, gripper=CLOSED, speed=s.speed * 0.6)
        motion = Motion(False, 0, "not started")
        for _ in range(steps):
            cube = self.world.position(obj)
            along = float(cube[:2] @ d)
            if along >= target - 0.002:
                motion = Motion(True, 0, "reached")
                break
            # the trailing face, never past the stopping point; across the line the cube's own offset
            trailing = min(along, target) - half - gap
            across = cube[:2] - along * d
            contact = np.array([*(across + trailing * d), cube[2]])
            lead = np.array([*(0.015 * d), 0.0])  # aim a little ahead so the fingertips keep contact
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
        """PDDL action name -> primitive bound to these primitives, for the executor (the world's task's skills)."""
        from invman.sim.skills import run_named

        skills = self.world.skills
        return {name: (lambda *objects, name=name: run_named(skills, name, self, objects)) for name in skills}


# a neighbour's centre within this (m, in xy) of an object's can be hit by the open fingers grasping it
CROWDED = 0.10

# the descent onto an object resting on others, as a fraction of the primitives' speed: at 0.6 the TCP
# overshoots its target by millimetres and the fingertips come down on the supports' top edges, which
# the closing fingers then drag along
DOWN_ONTO_SUPPORT = 0.2

# a box turned less than this about z is squared up by the closing fingers: the wrist stays unturned
# (PushCube's cube after a push, a few degrees at most)
SQUARES_UP = np.radians(10.0)


def _slide_direction(source: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The unit xy vector from ``source`` to ``goal``; snapped onto an axis within 1e-6 rad so an
    axis-aligned slide (float32 poses differ in the other coordinate by rounding) stays exactly on it."""
    offset = np.asarray(goal, dtype=np.float64)[:2] - np.asarray(source, dtype=np.float64)[:2]
    length = float(np.linalg.norm(offset))
    if length < 1e-9:
        raise ConfigError(f"a push or pull needs two distinct poses in xy; {list(source)} and {list(goal)} coincide")
    d = offset / length
    for axis in (np.array([1.0, 0.0]), np.array([-1.0, 0.0]), np.array([0.0, 1.0]), np.array([0.0, -1.0])):
        if float(d @ axis) > np.cos(1e-6):
            return axis
    return d


def _crowding(here: np.ndarray, points: list[np.ndarray]) -> list[np.ndarray]:
    """The xy directions from ``here`` to those of ``points`` within CROWDED of it (one closer than 5 mm
    is the object itself, or the one it stands on)."""
    return [p - here for p in points if 0.005 < float(np.linalg.norm(p - here)) < CROWDED]


def _alignment(yaw: float, directions: list[np.ndarray]) -> float:
    """How closely fingers at wrist ``yaw`` (their axis at yaw - 90 degrees) point at the nearest of
    ``directions`` (xy): 1 straight at one, 0 across all."""
    return max(abs(float(np.sin(yaw - np.arctan2(d[1], d[0])))) for d in directions)


def _wrapped(angle: float) -> float:
    """``angle`` wrapped into [-pi, pi)."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def _face_yaw(yaw: float) -> float:
    """``yaw`` folded into [-pi/4, pi/4) (the same faces of a box, the smallest turn of the wrist), or 0
    below SQUARES_UP."""
    quarter = np.pi / 2
    folded = float((yaw + quarter / 2) % quarter - quarter / 2)
    return folded if abs(folded) > SQUARES_UP else 0.0
