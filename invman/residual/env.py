"""The residual env: each episode starts at a snapshotted valid handoff, perturbed, and ends after a fixed budget.

Observation (14 numbers for PushCube; 10 + |I(o)| in general), all predicate-grounded:
  0-1   (x_obj - x_src)_xy / 0.05      where the at_pose(obj, src) literal wants the object
  2-3   unit xy direction of (x_obj - x_src): minus the gradient of that literal's margin, i.e. the
        side a pusher must stand on (0 when the object is on src)
  4-6   (x_tcp - x_obj) / 0.05         the tool relative to the object
  7     gripper width / 0.08           the gripper_open literal's quantity
  8-9   object xy velocity / 0.1
  10-.. sigma_p tanh(m_p / c_p) for every literal of I(o), in I(o) order (Eq. 3)
The paper used 12 dimensions; the two gradient dimensions are ours (see the README).
Action: the 4-D pd_ee_delta_pos action in [-1, 1], unchanged.
Reward: ``ResidualReward`` with F and A split at the perturbed handoff (Eq. 4).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from grounding.predicates import SceneArrays
from invman.config import TaskConfig
from invman.errors import ConfigError
from invman.inverse import InverseTarget
from invman.residual.handoffs import HandoffSnapshot, perturb, restore
from invman.residual.reward import ResidualReward
from invman.sim.world import World


class ResidualEnv(gym.Env):
    """Gymnasium env over a World, a pool of handoff snapshots and the inverse target."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(
        self,
        config: TaskConfig,
        world: World,
        handoffs: list[HandoffSnapshot],
        target: InverseTarget,
        reward: str = "ours",
        radius: float | None = None,
        obj: str = "cube",
        source_pose: str = "src",
    ) -> None:
        if config.residual is None:
            raise ConfigError(f"task {config.name} has no [residual] section in task.toml")
        if not handoffs:
            raise ConfigError("the residual env needs at least one valid handoff snapshot")
        self.config = config
        self.settings = config.residual
        self.world = world
        if world.seed is None:
            world.reset(0)  # gym's order check wants one reset before snapshots are restored
        self.handoffs = handoffs
        self.target = target
        self.obj = obj
        self.obj_actor = next(o.actor for o in config.objects if o.name == obj)
        self.source_pose = source_pose
        self.radius = self.settings.perturbation if radius is None else radius
        # 1.0: start from the real handoff posture; below 1 the arm first moves part of the way toward
        # a pushing posture behind the object (the reverse curriculum of ``curriculum_start_blend``)
        self.start_blend = 1.0
        self.reward_name = reward
        predicates = config.predicates
        self._terms = [(predicates[t.literal.atom.predicate], t.literal.atom.args) for t in target.literals]
        self._signs = np.array([t.literal.sign for t in target.literals], dtype=np.float64)
        self._scales = np.array([t.scale for t in target.literals], dtype=np.float64)
        self._temperatures = np.array([p.temperature for p, _ in self._terms], dtype=np.float64)
        ResidualReward(reward, self._signs, self._scales, np.zeros(len(self._signs), bool))  # validate the name
        n = 10 + len(target.literals)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self._reward: ResidualReward | None = None
        self.active_mask = np.zeros(len(self._signs), dtype=bool)
        self._steps = 0
        self._rng = np.random.default_rng()
        self.offset = np.zeros(2)
        self.handoff_index = 0

    # -- state reading -------------------------------------------------------------------------
    def _arrays(self) -> SceneArrays:
        u = self.world.unwrapped
        positions = {name: np.asarray(p, dtype=np.float64) for name, p in self.world.pose_positions.items()}
        sizes = {p.name: np.array([2 * p.radius, 2 * p.radius, 0.0]) for p in self.config.poses}
        for binding in self.config.objects:
            positions[binding.name] = getattr(u, binding.actor).pose.p[0].numpy().astype(np.float64)
            sizes[binding.name] = np.asarray(binding.size)
        qpos = u.agent.robot.get_qpos()[0].numpy()
        return SceneArrays(
            positions, sizes, u.agent.tcp.pose.p[0].numpy().astype(np.float64), np.float64(qpos[-1] + qpos[-2])
        )

    def margins(self, arrays: SceneArrays | None = None) -> np.ndarray:
        """Raw margins m_p of every literal of I(o) now (sign not applied)."""
        arrays = arrays or self._arrays()
        return np.array([float(p.margin(arrays, args)) for p, args in self._terms])

    def _observe(self, margins: np.ndarray, arrays: SceneArrays) -> np.ndarray:
        obj = arrays.positions[self.obj]
        velocity = getattr(self.world.unwrapped, self.obj_actor).linear_velocity[0].numpy()
        away = (obj - arrays.positions[self.source_pose])[:2]
        norm = float(np.linalg.norm(away))
        parts = [
            away / 0.05,
            away / norm if norm > 1e-4 else np.zeros(2),
            (arrays.tcp_position - obj) / 0.05,
            [float(arrays.gripper_width) / 0.08],
            velocity[:2] / 0.1,
            np.tanh(self._signs * margins / self._scales),
        ]
        return np.concatenate(parts).astype(np.float32)

    # -- gym API -------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = options or {}
        self.handoff_index = int(options.get("handoff", self._rng.integers(len(self.handoffs))))
        offset = options.get("offset")
        self.offset = (
            np.asarray(offset, dtype=np.float64)
            if offset is not None
            else self._rng.uniform(-self.radius, self.radius, 2)
        )
        restore(self.world, self.handoffs[self.handoff_index], self.config.control_mode)
        perturb(self.world, self.obj_actor, self.offset)
        # F and A are split at the perturbed handoff, before any scripted curriculum approach
        arrays = self._arrays()
        margins = self.margins(arrays)
        scores = 1.0 / (1.0 + np.exp(-np.clip(self._signs * margins / self._temperatures, -50, 50)))
        self.active_mask = scores < self.config.handoff.theta
        self._reward = ResidualReward(self.reward_name, self._signs, self._scales, self.active_mask)
        blend = float(options.get("start_blend", self.start_blend))
        if blend < 1.0:
            self._approach(blend)
            arrays = self._arrays()
            margins = self.margins(arrays)
        self._steps = 0
        return self._observe(margins, arrays), self._info(margins, arrays)

    def _approach(self, blend: float) -> None:
        """Move the TCP part of the way from the hover posture to behind the object (seen from the source).

        blend 0: TCP at pushing height right behind the object, fingers closed into a compact pusher;
        0.5: above that point at a safe height; 1: the hover posture itself. Moves go up, sideways,
        then down, so they never touch the object.
        """
        from invman.sim.arm import CLOSED, OPEN, Arm

        arm = Arm(self.world.env, self.config.primitives, base_mode=self.config.control_mode)
        obj = self.world.position(self.obj)
        away = (obj - self.world.position(self.source_pose))[:2]
        if np.linalg.norm(away) < 1e-3:
            return
        half = float(next(o.size for o in self.config.objects if o.name == self.obj)[0]) / 2
        hover = arm.tcp()
        grasp = self.settings.curriculum_posture == "grasp"
        # "push": behind the object, seen from the source; "grasp": around it, fingers open
        contact_xy = obj[:2] if grasp else obj[:2] + away / np.linalg.norm(away) * (half + 0.025)
        lateral = min(1.0, 2.0 * (1.0 - blend))
        drop = max(0.0, 1.0 - 2.0 * blend)
        safe_z = max(hover[2], obj[2] + 0.05)
        gripper = CLOSED if drop > 0 and not grasp else OPEN
        target = np.array([*(hover[:2] + lateral * (contact_xy - hover[:2])), safe_z])
        arm.move_to(target, gripper=gripper, pitch=0.0, tolerance=0.004, max_steps=40)
        if drop > 0:
            target[2] = safe_z + drop * (obj[2] - safe_z)
            arm.move_to(target, gripper=gripper, pitch=0.0, tolerance=0.004, max_steps=40)
        arm.release_control()

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        assert self._reward is not None, "call reset() first"
        self.world.env.step(np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0))
        self._steps += 1
        arrays = self._arrays()
        margins = self.margins(arrays)
        reward = float(self._reward(margins))
        truncated = self._steps >= self.settings.episode_steps
        return self._observe(margins, arrays), reward, False, truncated, self._info(margins, arrays)

    def status(self) -> dict[str, Any]:
        """Success, distance and fence violations of the current state (the ``info`` of a step)."""
        arrays = self._arrays()
        return self._info(self.margins(arrays), arrays)

    def _info(self, margins: np.ndarray, arrays: SceneArrays) -> dict[str, Any]:
        holds = self._signs * margins > 0
        fence = ~self.active_mask
        obj = arrays.positions[self.obj]
        src = arrays.positions[self.source_pose]
        return {
            "success": bool(holds.all()),
            "distance_mm": float(np.linalg.norm((obj - src)[:2]) * 1000.0),
            "fence_violations": int((fence & ~holds).sum()),
            "literals_hold": holds.tolist(),
        }
