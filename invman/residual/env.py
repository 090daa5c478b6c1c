"""The residual env: each episode starts at a snapshotted valid handoff, perturbed, and ends after a fixed budget.

The env is goal-conditioned on the pose the active literal restores (PushCube: ``src``), so SAC can
relabel episodes with goals they did reach (hindsight experience replay); the reward of a relabelled
transition is the same Eq. 4 with the relabelled pose (``compute_reward``).

Observation, a dict (7 + the literals of I(o) that do not mention the goal pose, 10 for PushCube, plus
3 + 3 goal numbers), all predicate-grounded:
  observation   0-2  (x_tcp - x_obj) / 0.02      the tool relative to the object
                3    gripper width / 0.08         the gripper_open literal's quantity
                4-5  object xy velocity / 0.1
                6    share of the step budget left (1 at the start, 0 at the end): the fences are judged
                     when the budget ends, so a policy must know when to let go (without it the return is
                     not a function of the state; Pardo et al. 2018, "Time limits in RL")
                7..  sigma_p tanh(m_p / c_p) of every literal of I(o) not mentioning the goal pose,
                     in I(o) order (Eq. 3): for PushCube not at_pose(cube,goal), gripper_open, tcp_near
  achieved_goal      (x_obj - x_pose0) / 0.01     what at_pose(obj, pose) compares ...
  desired_goal       (x_pose - x_pose0) / 0.01    ... with this: the goal pose (0 unless relabelled)
                     (x_pose0: the goal pose at the episode's start, so the numbers stay small)
The paper used 12 numbers; ours carry the at_pose literal as its two positions (see the README).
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

# Units fine enough for millimetre placement: a 2 mm error is 0.2 of a unit, not 0.04 (3 000 cloning steps
# of the same demonstrations, 20 training episodes: 22.4 mm mean with 5 cm units, 2.6 mm with these)
GOAL_SCALE = 0.01  # goals are positions in units of 1 cm (at_pose's tolerance)
TOOL_SCALE = 0.02  # the TCP relative to the object, in units of 2 cm
TIME_LEFT = 6  # index of the share of the step budget left in the "observation" vector


def _soft_score(signed_margin_over_temperature: np.ndarray) -> np.ndarray:
    """Eq. 1: the soft truth of a literal from its signed margin divided by the temperature."""
    return 1.0 / (1.0 + np.exp(-np.clip(signed_margin_over_temperature, -50, 50)))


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
        self.literal_names = [str(t.literal) for t in target.literals]  # I(o) order, as in info["literals_hold"]
        self._terms = [(predicates[t.literal.atom.predicate], t.literal.atom.args) for t in target.literals]
        self._signs = np.array([t.literal.sign for t in target.literals], dtype=np.float64)
        self._scales = np.array([t.scale for t in target.literals], dtype=np.float64)
        self._temperatures = np.array([p.temperature for p, _ in self._terms], dtype=np.float64)
        # the literals that mention the goal pose are recomputed when a goal is relabelled
        self._goal_terms = np.array([source_pose in args for _, args in self._terms], dtype=bool)
        self._goal_predicates = [t for t, goal in zip(self._terms, self._goal_terms, strict=True) if goal]
        if not self._goal_terms.any():
            raise ConfigError(f"no literal of I(o) mentions the pose {source_pose!r}; nothing to restore")
        radius = next((p.radius for p in config.poses if p.name == source_pose), None)
        if radius is None:
            raise ConfigError(f"unknown pose {source_pose!r}; poses are {[p.name for p in config.poses]}")
        self._pose_size = np.array([2 * radius, 2 * radius, 0.0])
        ResidualReward(reward, self._signs, self._scales, np.zeros(len(self._signs), bool))  # validate the name
        n = TIME_LEFT + 1 + int((~self._goal_terms).sum())
        goal = gym.spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float32)
        self.observation_space = gym.spaces.Dict(
            {
                "observation": gym.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float32),
                "achieved_goal": goal,
                "desired_goal": goal,
            }
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.active_mask = np.zeros(len(self._signs), dtype=bool)
        self._start = np.zeros(3)
        self._frame = np.zeros(3)  # goals are relative to where the goal pose was at the episode's start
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

    def _observe(self, margins: np.ndarray, arrays: SceneArrays) -> dict[str, np.ndarray]:
        obj = arrays.positions[self.obj]
        velocity = getattr(self.world.unwrapped, self.obj_actor).linear_velocity[0].numpy()
        fixed = ~self._goal_terms
        parts = [
            (arrays.tcp_position - obj) / TOOL_SCALE,
            [float(arrays.gripper_width) / 0.08],
            velocity[:2] / 0.1,
            [1.0 - self._steps / self.settings.episode_steps],
            np.tanh(self._signs[fixed] * margins[fixed] / self._scales[fixed]),
        ]
        return {
            "observation": np.concatenate(parts).astype(np.float32),
            "achieved_goal": ((obj - self._frame) / GOAL_SCALE).astype(np.float32),
            "desired_goal": ((arrays.positions[self.source_pose] - self._frame) / GOAL_SCALE).astype(np.float32),
        }

    def _goal_margins(self, obj: np.ndarray, pose: np.ndarray) -> np.ndarray:
        """Margins (batch, n_goal) of the goal-pose literals for object and pose positions (batch, 3)."""
        batch = obj.shape[0]
        arrays = SceneArrays(
            {self.obj: obj, self.source_pose: pose},
            {self.obj: np.zeros((batch, 3)), self.source_pose: np.broadcast_to(self._pose_size, (batch, 3))},
            np.zeros((batch, 3)),
            np.zeros(batch),
        )
        margins = [np.asarray(p.margin(arrays, args), dtype=np.float64) for p, args in self._goal_predicates]
        return np.stack(margins, axis=-1)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """Eq. 4 for (possibly relabelled) goals: one transition, or a batch with a list of infos.

        The goal-pose literals get their margins from the goals and are active when they did not
        hold at the episode's start (``info["start"]``); the other literals keep the stored ones.
        """
        single = np.ndim(achieved_goal) == 1
        infos = [info] if isinstance(info, dict) else list(info)
        achieved = np.atleast_2d(np.asarray(achieved_goal, dtype=np.float64)) * GOAL_SCALE
        desired = np.atleast_2d(np.asarray(desired_goal, dtype=np.float64)) * GOAL_SCALE
        margins = np.stack([np.asarray(i["margins"], dtype=np.float64) for i in infos])
        active = np.stack([np.asarray(i["active"], dtype=bool) for i in infos])
        start = np.stack([np.asarray(i["start"], dtype=np.float64) for i in infos])
        goal = self._goal_terms
        margins[:, goal] = self._goal_margins(achieved, desired)
        at_start = self._signs[goal] * self._goal_margins(start, desired) / self._temperatures[goal]
        active[:, goal] = _soft_score(at_start) < self.config.handoff.theta
        rewards = ResidualReward(self.reward_name, self._signs, self._scales, active)(margins)
        return np.asarray(rewards[0] if single else rewards, dtype=np.float32)

    # -- gym API -------------------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict]:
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
        self.active_mask = _soft_score(self._signs * margins / self._temperatures) < self.config.handoff.theta
        self._frame = np.asarray(self.world.pose_positions[self.source_pose], dtype=np.float64)
        self._start = arrays.positions[self.obj] - self._frame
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

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        self.world.env.step(np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0))
        self._steps += 1
        arrays = self._arrays()
        margins = self.margins(arrays)
        truncated = self._steps >= self.settings.episode_steps
        obs, info = self._observe(margins, arrays), self._info(margins, arrays)
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        return obs, reward, False, truncated, info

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
            # what compute_reward needs to recompute this transition's reward for another goal
            "margins": margins.astype(np.float32),
            "active": self.active_mask.copy(),
            "start": self._start.astype(np.float32),
        }
