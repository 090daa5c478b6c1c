"""The residual env: each episode starts at a snapshotted valid handoff, perturbed, and ends after a fixed budget.

The env is goal-conditioned on the poses its at_pose literals restore (PushCube: ``src``), so SAC can
relabel episodes with goals they did reach (hindsight experience replay); the reward of a relabelled
transition is the same Eq. 4 with the relabelled poses (``compute_reward``). The observation is laid
out by ``observation.ObservationLayout``; the action is the 4-D pd_ee_delta_pos action in [-1, 1], unchanged;
the reward is ``ResidualReward`` with F and A split at the perturbed handoff (Eq. 4), over the
literals the episode's I(o) asks for (a snapshot names those it waives: ``inverse.episode_target``).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np

from grounding.maniskill import scene_arrays
from grounding.predicates import SceneArrays, sigmoid
from grounding.repertoire import READS_YAW, signed_yaw_error, yaw_error
from invman.errors import ConfigError
from invman.residual.handoffs import HandoffSnapshot, perturb, restore, settle_posture, snapshot
from invman.residual.observation import ObservationLayout, recomputed_from_goals
from invman.residual.reward import ResidualReward, reward_variant
from invman.sim.world import World
from invman.symbolic.inverse import InverseTarget, restatements, restored_placements
from invman.tasks.config import TaskConfig


class ResidualEnv(gym.Env):
    """Gymnasium env over a World, a pool of handoff snapshots and the inverse target."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(
        self,
        config: TaskConfig,
        world: World,
        handoffs: list[HandoffSnapshot],
        target: InverseTarget,
        reward: str = "one_sided",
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
        # the objects the residual restores and the poses it restores them to: I(o)'s at_pose literals
        # the forward skill deleted; each is perturbed at the start of an episode
        placements = restored_placements(target)
        self.objects = [obj for obj, _ in placements]
        self.poses = [pose for _, pose in placements]
        actors = {o.name: o.actor for o in config.objects}
        unknown = [obj for obj in self.objects if obj not in actors]
        if unknown:
            raise ConfigError(
                f"the residual restores object {unknown[0]!r}, which task {config.name} lacks; objects are {sorted(actors)}"
            )
        pose_radii = {p.name: p.radius for p in config.poses}
        unknown = [pose for pose in self.poses if pose not in pose_radii]
        if unknown:
            raise ConfigError(f"unknown pose {unknown[0]!r}; poses are {sorted(pose_radii)}")
        self._actors = [actors[obj] for obj in self.objects]
        self._footprints = {o.name: float(np.hypot(*o.size[:2])) / 2 for o in config.objects}
        self.reward_name = reward_variant(reward)
        predicates = config.predicates
        self.literal_names = [str(t.literal) for t in target.literals]  # I(o) order, as in info["literals_hold"]
        self._terms = [(predicates[t.literal.atom.predicate], t.literal.atom.args) for t in target.literals]
        self._signs = np.array([t.literal.sign for t in target.literals], dtype=np.float64)
        self._scales = np.array([t.scale for t in target.literals], dtype=np.float64)
        self._temperatures = np.array([p.temperature for p, _ in self._terms], dtype=np.float64)
        # the literals over restored objects and goal poses only, one of the poses among them, are
        # recomputed from the goals when a goal is relabelled; the others keep their stored margins
        self._goal_terms = np.array(recomputed_from_goals(target), dtype=bool)
        self._goal_predicates = [t for t, goal in zip(self._terms, self._goal_terms, strict=True) if goal]
        if not self._goal_terms.any():
            raise ConfigError(f"no literal of I(o) mentions the poses {self.poses}; nothing to restore")
        self._pose_sizes = np.array([[2 * pose_radii[p], 2 * pose_radii[p], 0.0] for p in self.poses])
        self._pose_radii = pose_radii
        ResidualReward(reward, self._signs, self._scales, np.zeros(len(self._signs), bool))  # validate the name
        # each orientation literal's signed error, which way to turn as well as how far (its literal term
        # gives only how far)
        self._turns = [
            (predicates[t.literal.atom.predicate].params["symmetry"], t.literal.atom.args)
            for t in target.literals
            if t.literal.atom.predicate in READS_YAW
        ]
        self.layout = ObservationLayout(int((~self._goal_terms).sum()), len(self.objects), len(self._turns))
        self.observation_space = self.layout.space()
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(self.settings.action_size,), dtype=np.float32)
        self._pose_yaws = self.settings.action != "position" or bool(self._turns)
        self.active_mask = np.zeros(len(self._signs), dtype=bool)
        # a literal that restates an earlier one (a symmetric predicate's, swapped) is counted once, by the
        # original: neither a term of the reward nor a fence of its own
        self._counted = ~np.array(restatements(target), dtype=bool)
        self.counted_mask = self._counted.copy()  # False: the episode waives the literal, or it restates one
        self._start = np.zeros((len(self.objects), 3))
        self._frame = np.zeros((len(self.objects), 3))  # goals are relative to where their poses were at the start
        self._steps = 0
        self._rng = np.random.default_rng()
        self.offset = np.zeros((len(self.objects), 2))
        self.turn = np.zeros(len(self.objects))  # each object's turn about z at the handoff (rad)
        self.handoff_index = 0

    # -- state reading -------------------------------------------------------------------------
    def _arrays(self) -> SceneArrays:
        yaws = self.world.pose_yaws if self._pose_yaws else None
        return scene_arrays(self.world.env, self.config.objects, self.world.pose_positions, self._pose_radii, yaws)

    def margins(self, arrays: SceneArrays | None = None) -> np.ndarray:
        """Raw margins m_p of every literal of I(o) now (sign not applied)."""
        arrays = arrays or self._arrays()
        return np.array([float(p.margin(arrays, args)) for p, args in self._terms])

    def _positions(self, arrays: SceneArrays, names: list[str]) -> np.ndarray:
        return np.stack([np.asarray(arrays.positions[name], dtype=np.float64) for name in names])

    def _observe(self, margins: np.ndarray, arrays: SceneArrays) -> dict[str, np.ndarray]:
        objects = self._positions(arrays, self.objects)
        velocity = np.stack([getattr(self.world.unwrapped, a).linear_velocity[0].numpy()[:2] for a in self._actors])
        fixed = ~self._goal_terms
        return self.layout.pack(
            tool_relative=arrays.tcp_position - objects,
            gripper_width=float(arrays.gripper_width),
            velocity_xy=velocity,
            time_left=1.0 - self._steps / self.settings.episode_steps,
            literal_terms=np.tanh(self._signs[fixed] * margins[fixed] / self._scales[fixed]),
            turns=[signed_yaw_error(arrays, args, symmetry) / symmetry * 2 * np.pi for symmetry, args in self._turns],
            objects=objects,
            goals=self._positions(arrays, self.poses),
            frame=self._frame,
        )

    def _goal_margins(self, objects: np.ndarray, poses: np.ndarray) -> np.ndarray:
        """Margins (batch, n_goal) of the goal literals for object and pose positions (batch, k, 3)."""
        batch = objects.shape[0]
        positions = {name: objects[:, i] for i, name in enumerate(self.objects)}
        sizes = {name: np.zeros((batch, 3)) for name in self.objects}
        for i, name in enumerate(self.poses):
            positions[name] = poses[:, i]
            sizes[name] = np.broadcast_to(self._pose_sizes[i], (batch, 3))
        arrays = SceneArrays(positions, sizes, np.zeros((batch, 3)), np.zeros(batch))
        margins = [np.asarray(p.margin(arrays, args), dtype=np.float64) for p, args in self._goal_predicates]
        return np.stack(margins, axis=-1)

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """Eq. 4 for (possibly relabelled) goals: one transition, or a batch with a list of infos.

        The goal literals get their margins from the goals and are active when they did not hold at
        the episode's start (``info["start"]``); the other literals keep the stored ones.
        """
        single = np.ndim(achieved_goal) == 1
        infos = [info] if isinstance(info, dict) else list(info)
        k, scale = len(self.objects), ObservationLayout.GOAL_SCALE
        achieved = np.atleast_2d(np.asarray(achieved_goal, dtype=np.float64)).reshape(-1, k, 3) * scale
        desired = np.atleast_2d(np.asarray(desired_goal, dtype=np.float64)).reshape(-1, k, 3) * scale
        # one stack per field, converted once: a relabelled batch is hundreds of infos per gradient step
        margins = np.stack([i["margins"] for i in infos]).astype(np.float64)
        active = np.stack([i["active"] for i in infos]).astype(bool)
        every = np.ones(len(self._signs), dtype=bool)  # a checkpoint's older transitions waive nothing
        # a transition stored before restatements were left out counts them; they are left out here as well
        counted = np.stack([i.get("counted", every) for i in infos]).astype(bool) & self._counted
        start = np.stack([i["start"] for i in infos]).astype(np.float64).reshape(-1, k, 3)
        goal = self._goal_terms
        margins[:, goal] = self._goal_margins(achieved, desired)
        at_start = self._signs[goal] * self._goal_margins(start, desired) / self._temperatures[goal]
        active[:, goal] = sigmoid(at_start) < self.config.handoff.theta  # a waived one pays nothing either way
        rewards = ResidualReward(self.reward_name, self._signs, self._scales, active, counted)(margins)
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
        k, radius = len(self.objects), self.settings.perturbation
        offset = offset if offset is not None else self._rng.uniform(-radius, radius, 2 * k)
        turn = options.get("turn")
        if turn is None:  # drawn only where turns are perturbed: the other tasks' episodes stay as they were
            bound = self.settings.yaw_perturbation
            turn = self._rng.uniform(-bound, bound, k) if bound > 0 else np.zeros(k)
        snap = self.handoffs[self.handoff_index]
        restore(self.world, snap, self.config.control_mode)
        self.counted_mask = self._counted & [t.literal not in snap.waived for t in self.target.literals]
        self.turn = np.asarray(turn, dtype=np.float64).reshape(k)
        self.offset = self._perturb(np.asarray(offset, dtype=np.float64).reshape(k, 2), self.turn)
        # F and A are split at the perturbed handoff
        arrays = self._arrays()
        margins = self.margins(arrays)
        self.active_mask = (sigmoid(self._signs * margins / self._temperatures) < self.config.handoff.theta) & (
            self.counted_mask
        )
        self._frame = np.stack([np.asarray(self.world.pose_positions[p], dtype=np.float64) for p in self.poses])
        self._start = self._positions(arrays, self.objects) - self._frame
        self._steps = 0
        return self._observe(margins, arrays), self._info(margins, arrays)

    def _perturb(self, offsets: np.ndarray, turns: np.ndarray) -> np.ndarray:
        """Displace each restored object by its offset (and turn it by its turn); an offset that would set
        it into another object is halved until the two stand apart (their footprints' circles), so no
        perturbation starts in contact. Returns the offsets applied."""
        applied = []
        for i, (obj, actor) in enumerate(zip(self.objects, self._actors, strict=True)):
            here = self.world.position(obj)[:2]
            others = [
                (self.world.position(o.name)[:2], self._footprints[o.name])
                for o in self.config.objects
                if o.name != obj
            ]
            offset = offsets[i].copy()
            for _ in range(8):
                moved = here + offset
                if all(np.linalg.norm(moved - at) > self._footprints[obj] + r + CLEARANCE for at, r in others):
                    break
                offset = offset / 2
            perturb(self.world, actor, offset, float(turns[i]))
            applied.append(offset)
        return np.stack(applied)

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        action = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
        if self.settings.action == "position_yaw":
            # ManiSkill's pd_ee_delta_pose: translation, rotation (its z: the turn about world z), fingers;
            # no roll or pitch, so the wrist keeps the tilt it was handed. A base's own action (the
            # scripted method's: four entries) turns nothing.
            dx, dy, dz, gripper, dyaw = action if action.shape == (5,) else (*action, 0.0)
            action = np.array([dx, dy, dz, 0.0, 0.0, dyaw, gripper], dtype=np.float32)
        self.world.step(action)
        self._steps += 1
        arrays = self._arrays()
        margins = self.margins(arrays)
        truncated = self._steps >= self.settings.episode_steps
        obs, info = self._observe(margins, arrays), self._info(margins, arrays)
        reward = float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        return obs, reward, False, truncated, info

    def episode_target(self) -> InverseTarget:
        """I(o) as this episode grounds it: the task's, with the snapshot's waived literals."""
        return replace(self.target, waived=self.handoffs[self.handoff_index].waived)

    def by_object(self) -> dict[str, dict[str, float]]:
        """Each restored object now, by name: its xy distance from its pose (mm; ``distance_mm`` is the
        largest) and whether its at_pose literal holds. Several objects' success needs all of them; this
        says which one a policy leaves."""
        arrays = self._arrays()
        offsets = self._positions(arrays, self.objects) - self._positions(arrays, self.poses)
        holds = dict(zip(self.literal_names, (self._signs * self.margins(arrays) > 0).tolist(), strict=True))
        return {
            obj: {
                "distance_mm": float(np.linalg.norm(offset[:2]) * 1000.0),
                "restored": float(holds.get(f"at_pose({obj},{pose})", False)),
            }
            for obj, pose, offset in zip(self.objects, self.poses, offsets, strict=True)
        }

    def status(self) -> dict[str, Any]:
        """Success, distance and fence violations of the current state (the ``info`` of a step)."""
        arrays = self._arrays()
        return self._info(self.margins(arrays), arrays)

    def _info(self, margins: np.ndarray, arrays: SceneArrays) -> dict[str, Any]:
        holds = self._signs * margins > 0
        counted = self.counted_mask
        fence = ~self.active_mask & counted
        offsets = self._positions(arrays, self.objects) - self._positions(arrays, self.poses)
        turned = [float(np.degrees(yaw_error(arrays, args, symmetry))) for symmetry, args in self._turns]
        return {
            "success": bool(holds[counted].all()),
            # the farthest restored object from its pose, in xy (the one object of single-object tasks)
            "distance_mm": float(np.linalg.norm(offsets[:, :2], axis=1).max() * 1000.0),
            **({"yaw_error_deg": max(turned)} if turned else {}),  # the largest orientation error
            "fence_violations": int((fence & ~holds).sum()),
            "literals_hold": holds.tolist(),  # every literal of I(o), waived or not
            "counted": counted.copy(),
            # what compute_reward needs to recompute this transition's reward for another goal
            "margins": margins.astype(np.float32),
            "active": self.active_mask.copy(),
            "start": self._start.reshape(-1).astype(np.float32),
        }


# gap kept between a perturbed object's footprint circle and any other object's
CLEARANCE = 0.001


def episode_from_here(
    config: TaskConfig,
    world: World,
    target: InverseTarget,
    offset: np.ndarray,
    settle: bool = True,
    turn: np.ndarray | None = None,
) -> tuple[ResidualEnv, dict[str, np.ndarray], dict[str, Any]]:
    """A residual episode from the world's current state: (settle the posture,) snapshot, perturb by ``offset``
    (and turn each restored object by ``turn``, rad; by default the episode's own: ``episode_turn``).

    ``target`` is the episode's I(o) (``inverse.episode_target``): what it waives goes into the snapshot.
    """
    objects = [obj for obj, _ in restored_placements(target)]
    if settle:
        settle_posture(world, config.residual.handoff_height, objects)
    if turn is None:
        turn = episode_turn(int(world.seed or 0), config.residual.yaw_perturbation, len(objects))
    env = ResidualEnv(config, world, [snapshot(world, target)], target)
    obs, info = env.reset(options={"handoff": 0, "offset": offset, "turn": turn})
    return env, obs, info


def episode_turn(seed: int, bound: float, objects: int) -> np.ndarray:
    """The held-out turn of episode ``seed``'s restored objects, uniform in +-``bound`` (rad): a stream of
    its own, so the xy offsets of ``evaluation.methods.episode_offset`` are those of a task that turns nothing."""
    if bound == 0:
        return np.zeros(objects)
    return np.random.default_rng([seed, TURN_STREAM]).uniform(-bound, bound, objects)


TURN_STREAM = 90  # the second word of the held-out turns' seed
