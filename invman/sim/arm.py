"""Closed-loop TCP control for the scripted primitives.

Why pitch: with the gripper pointing straight down, IK on ``pd_ee_delta_pos`` fails beyond
x ~ 0.18 m (it silently holds still), but PushCube's goal region reaches x = 0.3 m. The primitives
therefore drive the arm through ManiSkill's ``pd_ee_delta_pose`` controller (same env, switched per
step with ManiSkill's ``{"control_mode", "action"}`` form) and pitch the wrist forward about the world
y axis in proportion to how far out the target lies (``tilt_per_m`` in task.toml). Fingers still
close along y, so grasps are unchanged. A grasp of an object turned about z (PickCube's cubes are)
turns the wrist to match (``yaw``); it stays until the arm is set upright again. Before handing control to the residual
policy the arm returns upright and the env back to ``pd_ee_delta_pos``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from invman.sim.world import control_step
from invman.tasks.settings import PrimitiveSettings

POSE_MODE = "pd_ee_delta_pose"
OPEN, CLOSED = 1.0, -1.0
_DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # wxyz: gripper pointing straight down
# each finger's joint target at CLOSED and at OPEN: ManiSkill's Panda gripper (pd_joint_pos, its lower
# and upper; a sim test reads them off the live controller), between them linear in the entry
FINGER_TARGETS = (-0.01, 0.04)


def finger_entry(width: float) -> float:
    """The gripper entry whose target is ``width`` between the pads (both fingers' joints summed), as
    ManiSkill's pd_joint_pos maps an entry in [-1, 1] onto [lower, upper]; outside [-1, 1] where the
    width is beyond either end."""
    lower, upper = FINGER_TARGETS
    return 2.0 * (width / 2.0 - lower) / (upper - lower) - 1.0


def _rotation(quat_wxyz: np.ndarray) -> Any:
    from scipy.spatial.transform import Rotation

    w, x, y, z = quat_wxyz
    return Rotation.from_quat([x, y, z, w])


@dataclass(frozen=True)
class Motion:
    """How one motion ended."""

    reached: bool
    steps: int
    reason: str


class Arm:
    """Moves the TCP of a ManiSkill Panda to targets, with a pitch set by the target's reach."""

    def __init__(self, env: Any, settings: PrimitiveSettings, base_mode: str = "pd_ee_delta_pos") -> None:
        self.env = env
        self.settings = settings
        self.base_mode = base_mode
        self.steps = 0
        self.gripper = OPEN
        self.yaw = 0.0  # the wrist's turn about world z (rad) that every motion servoes to
        self.log: list[np.ndarray] | None = None  # set to [] to record every action (trajectory rewind)

    @property
    def agent(self) -> Any:
        return self.env.unwrapped.agent

    def tcp(self) -> np.ndarray:
        """Current TCP position."""
        return np.asarray(self.agent.tcp.pose.p.detach().cpu().numpy()).reshape(-1, 3)[0].astype(np.float64)

    def _orientation(self) -> np.ndarray:
        return np.asarray(self.agent.tcp.pose.q.detach().cpu().numpy()).reshape(-1, 4)[0].astype(np.float64)

    def wrist_yaw(self) -> float:
        """The wrist's turn about world z now, relative to the upright grasp at yaw 0 (rad)."""
        relative = _rotation(self._orientation()) * _rotation(_DOWN).inv()
        return float(relative.as_euler("zyx")[0])

    def pitch_for(self, x: float) -> float:
        """Forward wrist pitch (rad) that lets the TCP reach world x."""
        s = self.settings
        return float(np.clip((x - s.tilt_from_x) * s.tilt_per_m, 0.0, s.max_tilt))

    def _rotation_error(self, pitch: float) -> np.ndarray:
        from scipy.spatial.transform import Rotation

        # the approach axis tilts toward +x under a world rotation about -y
        target = Rotation.from_rotvec([0.0, -pitch, 0.0]) * _rotation(_DOWN)
        if self.yaw != 0.0:  # only then: an unturned wrist keeps the arithmetic of every earlier result
            target = Rotation.from_rotvec([0.0, 0.0, self.yaw]) * target
        return np.asarray((target * _rotation(self._orientation()).inv()).as_rotvec())

    @staticmethod
    def _rotation_action(rot_error: np.ndarray) -> np.ndarray:
        # ManiSkill's delta-pose rotation action +a about an axis turns the TCP by -a in the world frame
        return np.clip(-4.0 * rot_error / 0.1, -1.0, 1.0)

    def step(self, translation: np.ndarray, rotation: np.ndarray, gripper: float) -> None:
        """Send one pd_ee_delta_pose action (translation and rotation in [-1, 1])."""
        import torch

        action = np.concatenate([translation, rotation, [gripper]]).astype(np.float32)[None]
        if self.log is not None:
            self.log.append(action[0].copy())
        control_step(self.env, {"control_mode": POSE_MODE, "action": torch.from_numpy(action)})
        self.steps += 1
        self.gripper = gripper

    def step_toward(self, translation: np.ndarray, pitch: float, gripper: float) -> None:
        """One step with a given translation action while the wrist servoes to ``pitch``."""
        self.step(translation, self._rotation_action(self._rotation_error(pitch)), gripper)

    def move_to(
        self,
        target: np.ndarray,
        gripper: float | None = None,
        pitch: float | None = None,
        tolerance: float | None = None,
        max_steps: int | None = None,
        speed: float | None = None,
    ) -> Motion:
        """Drive the TCP to ``target`` (and the wrist to ``pitch``); stop on arrival, stall or step limit."""
        s = self.settings
        gripper = self.gripper if gripper is None else gripper
        pitch = self.pitch_for(float(target[0])) if pitch is None else pitch
        tolerance = s.position_tolerance if tolerance is None else tolerance
        max_steps = s.motion_steps if max_steps is None else max_steps
        speed = s.speed if speed is None else speed
        best, since_best = np.inf, 0
        for step in range(max_steps):
            error = np.asarray(target, dtype=np.float64) - self.tcp()
            rot_error = self._rotation_error(pitch)
            distance = float(np.linalg.norm(error))
            if distance < tolerance and float(np.linalg.norm(rot_error)) < 0.03:
                return Motion(True, step, "reached")
            if distance < best - 5e-4:
                best, since_best = distance, 0
            else:
                since_best += 1
            if since_best > 25:
                return Motion(False, step, f"stalled {distance * 1000:.1f} mm from target (out of reach?)")
            self.step(np.clip(s.gain * error / 0.1, -speed, speed), self._rotation_action(rot_error), gripper)
        return Motion(False, max_steps, "step limit")

    def hold(self, steps: int, gripper: float | None = None, pitch: float | None = None) -> None:
        """Keep the TCP where it is for ``steps`` steps, e.g. while the fingers open or close."""
        here = self.tcp()
        pitch = self.pitch_for(float(here[0])) if pitch is None else pitch
        gripper = self.gripper if gripper is None else gripper
        for _ in range(steps):
            error = here - self.tcp()
            self.step_toward(np.clip(self.settings.gain * error / 0.1, -1.0, 1.0), pitch, gripper)

    def rewind(self, actions: list[np.ndarray]) -> int:
        """Replay recorded pose-mode actions reversed, deltas negated, the gripper as recorded; return steps."""
        for action in actions[::-1]:
            self.step(-action[:3], -action[3:6], float(action[6]))
        return len(actions)

    def release_control(self) -> None:
        """Switch the env back to its base control mode (what the residual policy acts in)."""
        agent = self.agent
        if agent.control_mode != self.base_mode:
            agent.set_control_mode(self.base_mode)
            agent.controller.reset()
