"""The residual env: each episode starts at a snapshotted valid handoff, perturbed, and ends after a fixed budget.

The env is goal-conditioned on the pose the active literal restores (PushCube: ``src``), so SAC can
relabel episodes with goals they did reach (hindsight experience replay); the reward of a relabelled
transition is the same Eq. 4 with the relabelled pose (``compute_reward``). The observation is laid
out by ``ObservationLayout``; the action is the 4-D pd_ee_delta_pos action in [-1, 1], unchanged;
the reward is ``ResidualReward`` with F and A split at the perturbed handoff (Eq. 4).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from grounding.maniskill import scene_arrays
from grounding.predicates import SceneArrays, sigmoid
from invman.config import TaskConfig
from invman.errors import ConfigError
from invman.inverse import InverseTarget, restored_placement
from invman.residual.handoffs import HandoffSnapshot, perturb, restore, settle_posture, snapshot
from invman.residual.reward import ResidualReward
from invman.sim.world import World


class ObservationLayout:
    """Where each number of the residual observation sits, and in which unit; shared with the base controller.

    ``observation``  0-2  (x_tcp - x_obj) / TOOL_SCALE   the tool relative to the object
                     3    gripper width / WIDTH_SCALE     the gripper_open literal's quantity
                     4-5  object xy velocity / VELOCITY_SCALE
                     6    share of the step budget left (1 at the start, 0 at the end): the fences are
                          judged when the budget ends, so a policy must know when to let go (without it
                          the return is not a function of the state; Pardo et al. 2018)
                     7..  sigma_p tanh(m_p / c_p) of every literal of I(o) not mentioning the goal pose,
                          in I(o) order (Eq. 3)
    ``achieved_goal``     (x_obj - x_pose0) / GOAL_SCALE  what at_pose(obj, pose) compares ...
    ``desired_goal``      (x_pose - x_pose0) / GOAL_SCALE ... with this (x_pose0: the goal pose at the
                          episode's start, so the numbers stay small)
    The paper used 12 numbers; the at_pose literal enters here as its two positions.
    """

    # units fine enough for millimetre placement: a 2 mm error is 0.2 of a goal unit
    GOAL_SCALE = 0.01
    TOOL_SCALE = 0.02
    WIDTH_SCALE = 0.08
    VELOCITY_SCALE = 0.1
    TOOL = slice(0, 3)
    WIDTH = 3
    TIME_LEFT = 6
    LITERALS = 7

    def __init__(self, literal_count: int) -> None:
        self.literal_count = literal_count

    @property
    def size(self) -> int:
        """Length of the ``observation`` vector."""
        return self.LITERALS + self.literal_count

    def space(self) -> gym.spaces.Dict:
        """The gymnasium observation space."""
        goal = gym.spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float32)
        return gym.spaces.Dict(
            {
                "observation": gym.spaces.Box(-np.inf, np.inf, shape=(self.size,), dtype=np.float32),
                "achieved_goal": goal,
                "desired_goal": goal,
            }
        )

    def pack(
        self,
        tool_relative: np.ndarray,
        gripper_width: float,
        velocity_xy: np.ndarray,
        time_left: float,
        literal_terms: np.ndarray,
        obj: np.ndarray,
        goal: np.ndarray,
        frame: np.ndarray,
    ) -> dict[str, np.ndarray]:
        """Lay the quantities out as the observation dict (positions in metres, world frame)."""
        parts: list[Any] = [
            tool_relative / self.TOOL_SCALE,
            [gripper_width / self.WIDTH_SCALE],
            velocity_xy / self.VELOCITY_SCALE,
            [time_left],
            literal_terms,
        ]
        return {
            "observation": np.concatenate(parts).astype(np.float32),
            "achieved_goal": ((obj - frame) / self.GOAL_SCALE).astype(np.float32),
            "desired_goal": ((goal - frame) / self.GOAL_SCALE).astype(np.float32),
        }

    @classmethod
    def object_position(cls, obs: dict[str, np.ndarray]) -> np.ndarray:
        """The object's position in the episode frame, metres."""
        return obs["achieved_goal"].astype(np.float64) * cls.GOAL_SCALE

    @classmethod
    def goal_position(cls, obs: dict[str, np.ndarray]) -> np.ndarray:
        """The goal pose's position in the episode frame, metres."""
        return obs["desired_goal"].astype(np.float64) * cls.GOAL_SCALE

    @classmethod
    def tool_relative(cls, obs: dict[str, np.ndarray]) -> np.ndarray:
        """TCP minus object, metres."""
        return obs["observation"][cls.TOOL].astype(np.float64) * cls.TOOL_SCALE

    @classmethod
    def gripper_width(cls, obs: dict[str, np.ndarray]) -> float:
        """The normalised gripper width (1: fully open)."""
        return float(obs["observation"][cls.WIDTH])

    @classmethod
    def time_left(cls, obs: dict[str, np.ndarray]) -> float:
        """The share of the step budget left."""
        return float(obs["observation"][cls.TIME_LEFT])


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
    ) -> None:
        if not handoffs:
            raise ConfigError("the residual env needs at least one valid handoff snapshot")
        self.config = config
        self.settings = config.residual
        self.world = world
        if world.seed is None:
            world.reset(0)  # gym's order check wants one reset before snapshots are restored
        self.handoffs = handoffs
        self.target = target
        # the object the residual restores and the pose it restores it to: I(o)'s at_pose literal
        obj, source_pose = restored_placement(target)
        self.obj = obj
        actors = {o.name: o.actor for o in config.objects}
        if obj not in actors:
            raise ConfigError(
                f"the residual restores object {obj!r}, which task {config.name} lacks; objects are {sorted(actors)}"
            )
        self.obj_actor = actors[obj]
        self.source_pose = source_pose
        self.radius = self.settings.perturbation if radius is None else radius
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
        self._pose_radii = {p.name: p.radius for p in config.poses}
        ResidualReward(reward, self._signs, self._scales, np.zeros(len(self._signs), bool))  # validate the name
        self.layout = ObservationLayout(int((~self._goal_terms).sum()))
        self.observation_space = self.layout.space()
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
        return scene_arrays(self.world.env, self.config.objects, self.world.pose_positions, self._pose_radii)

    def margins(self, arrays: SceneArrays | None = None) -> np.ndarray:
        """Raw margins m_p of every literal of I(o) now (sign not applied)."""
        arrays = arrays or self._arrays()
        return np.array([float(p.margin(arrays, args)) for p, args in self._terms])

    def _observe(self, margins: np.ndarray, arrays: SceneArrays) -> dict[str, np.ndarray]:
        obj = arrays.positions[self.obj]
        velocity = getattr(self.world.unwrapped, self.obj_actor).linear_velocity[0].numpy()
        fixed = ~self._goal_terms
        return self.layout.pack(
            tool_relative=arrays.tcp_position - obj,
            gripper_width=float(arrays.gripper_width),
            velocity_xy=velocity[:2],
            time_left=1.0 - self._steps / self.settings.episode_steps,
            literal_terms=np.tanh(self._signs[fixed] * margins[fixed] / self._scales[fixed]),
            obj=obj,
            goal=arrays.positions[self.source_pose],
            frame=self._frame,
        )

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
        scale = ObservationLayout.GOAL_SCALE
        achieved = np.atleast_2d(np.asarray(achieved_goal, dtype=np.float64)) * scale
        desired = np.atleast_2d(np.asarray(desired_goal, dtype=np.float64)) * scale
        margins = np.stack([np.asarray(i["margins"], dtype=np.float64) for i in infos])
        active = np.stack([np.asarray(i["active"], dtype=bool) for i in infos])
        start = np.stack([np.asarray(i["start"], dtype=np.float64) for i in infos])
        goal = self._goal_terms
        margins[:, goal] = self._goal_margins(achieved, desired)
        at_start = self._signs[goal] * self._goal_margins(start, desired) / self._temperatures[goal]
        active[:, goal] = sigmoid(at_start) < self.config.handoff.theta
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
        # F and A are split at the perturbed handoff
        arrays = self._arrays()
        margins = self.margins(arrays)
        self.active_mask = sigmoid(self._signs * margins / self._temperatures) < self.config.handoff.theta
        self._frame = np.asarray(self.world.pose_positions[self.source_pose], dtype=np.float64)
        self._start = arrays.positions[self.obj] - self._frame
        self._steps = 0
        return self._observe(margins, arrays), self._info(margins, arrays)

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


def observation_space_for(config: TaskConfig, target: InverseTarget) -> gym.spaces.Dict:
    """The observation space a residual env of ``target`` has, without a simulator (to check policies early)."""
    _, source_pose = restored_placement(target)
    fixed = sum(source_pose not in t.literal.atom.args for t in target.literals)
    return ObservationLayout(fixed).space()


def episode_from_here(
    config: TaskConfig, world: World, target: InverseTarget, offset: np.ndarray, settle: bool = True
) -> tuple[ResidualEnv, dict[str, np.ndarray], dict[str, Any]]:
    """A residual episode from the world's current state: (settle the posture,) snapshot, perturb by ``offset``."""
    if settle:
        settle_posture(world, config.residual.handoff_height, restored_placement(target)[0])
    env = ResidualEnv(config, world, [snapshot(world)], target)
    obs, info = env.reset(options={"handoff": 0, "offset": offset})
    return env, obs, info
