"""The residual observation: where each number sits (``ObservationLayout``, shared by the env, the base
controller and policy checks), and which literals of I(o) are recomputed from the goals when HER
relabels a goal (``recomputed_from_goals``) and so enter as positions rather than as terms."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np

from grounding.repertoire import READS_YAW
from invman.symbolic.inverse import InverseTarget, restored_placements
from invman.tasks.config import TaskConfig


def recomputed_from_goals(target: InverseTarget) -> list[bool]:
    """Per literal of I(o), in order: whether it is over restored objects and goal poses only, one of the
    poses among them. Such a literal's margin follows from the (relabelled) goal positions; every other
    one keeps the margin stored with its step."""
    placements = restored_placements(target)
    poses = {pose for _, pose in placements}
    restored = {name for placement in placements for name in placement}
    return [
        bool(set(t.literal.atom.args) & poses)
        and set(t.literal.atom.args) <= restored
        and t.literal.atom.predicate not in READS_YAW  # the goals are positions; a turn keeps its stored margin
        for t in target.literals
    ]


def turn_count(target: InverseTarget) -> int:
    """How many literals of I(o) compare an orientation (each adds its signed error to the observation)."""
    return sum(t.literal.atom.predicate in READS_YAW for t in target.literals)


class ObservationLayout:
    """Where each number of the residual observation sits, and in which unit; shared with the base controller.

    With k restored objects (the ``at_pose`` literals of I(o) the forward skill deleted; k = 1 on
    PushCube, PullCube, PickCube and StackCube):

    ``observation``  0 .. 3k-1      (x_tcp - x_obj_i) / TOOL_SCALE   the tool relative to each object
                     3k             gripper width / WIDTH_SCALE      the gripper_open literal's quantity
                     3k+1 .. 5k     each object's xy velocity / VELOCITY_SCALE
                     5k+1           share of the step budget left (1 at the start, 0 at the end): the
                                    fences are judged when the budget ends, so a policy must know when
                                    to let go (without it the return is not a function of the state;
                                    Pardo et al. 2018)
                     5k+2 ..        sigma_p tanh(m_p / c_p) of every literal of I(o) that is not
                                    recomputed from the goals, in I(o) order (Eq. 3)
                     then           sin and cos of each orientation literal's signed error, as a share
                                    of its symmetry's full turn: which way to turn, which the literal's
                                    term (how far only) does not say
    ``achieved_goal``  (x_obj_i - x_pose0_i) / GOAL_SCALE, object after object: what the at_pose
                       literals compare ...
    ``desired_goal``   (x_pose_i - x_pose0_i) / GOAL_SCALE ... with this (x_pose0_i: pose i at the
                       episode's start, so the numbers stay small)
    The paper used 12 numbers; each at_pose literal enters here as its two positions. A reader of an
    observation finds k from the goal's length.
    """

    # units fine enough for millimetre placement: a 2 mm error is 0.2 of a goal unit
    GOAL_SCALE = 0.01
    TOOL_SCALE = 0.02
    WIDTH_SCALE = 0.08
    VELOCITY_SCALE = 0.1

    def __init__(self, literal_count: int, objects: int = 1, turns: int = 0) -> None:
        self.literal_count = literal_count
        self.objects = objects
        self.turns = turns

    @property
    def size(self) -> int:
        """Length of the ``observation`` vector."""
        return self.literals_at(self.objects) + self.literal_count + 2 * self.turns

    @staticmethod
    def width_at(objects: int) -> int:
        """Index of the gripper width."""
        return 3 * objects

    @staticmethod
    def time_left_at(objects: int) -> int:
        """Index of the share of the budget left."""
        return 5 * objects + 1

    @staticmethod
    def literals_at(objects: int) -> int:
        """Index of the first literal term."""
        return 5 * objects + 2

    def space(self) -> gym.spaces.Dict:
        """The gymnasium observation space."""
        goal = gym.spaces.Box(-np.inf, np.inf, shape=(3 * self.objects,), dtype=np.float32)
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
        objects: np.ndarray,
        goals: np.ndarray,
        frame: np.ndarray,
        turns: Sequence[float] = (),
    ) -> dict[str, np.ndarray]:
        """Lay the quantities out as the observation dict (positions (k, 3) in metres, world frame;
        ``turns``: each orientation literal's signed error as an angle of a full turn, rad)."""
        parts: list[Any] = [
            np.reshape(tool_relative, -1) / self.TOOL_SCALE,
            [gripper_width / self.WIDTH_SCALE],
            np.reshape(velocity_xy, -1) / self.VELOCITY_SCALE,
            [time_left],
            literal_terms,
            *([np.sin(angle), np.cos(angle)] for angle in turns),
        ]
        return {
            "observation": np.concatenate(parts).astype(np.float32),
            "achieved_goal": (np.reshape(objects - frame, -1) / self.GOAL_SCALE).astype(np.float32),
            "desired_goal": (np.reshape(goals - frame, -1) / self.GOAL_SCALE).astype(np.float32),
        }

    @staticmethod
    def object_count(obs: dict[str, np.ndarray]) -> int:
        """k, the number of restored objects an observation describes."""
        return int(np.shape(obs["achieved_goal"])[-1]) // 3

    @classmethod
    def object_positions(cls, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Each object's position in the episode frame, metres, (k, 3)."""
        return obs["achieved_goal"].astype(np.float64).reshape(-1, 3) * cls.GOAL_SCALE

    @classmethod
    def goal_positions(cls, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Each goal pose's position in the episode frame, metres, (k, 3)."""
        return obs["desired_goal"].astype(np.float64).reshape(-1, 3) * cls.GOAL_SCALE

    @classmethod
    def tool_relative(cls, obs: dict[str, np.ndarray]) -> np.ndarray:
        """TCP minus each object, metres, (k, 3)."""
        k = cls.object_count(obs)
        return obs["observation"][: 3 * k].astype(np.float64).reshape(k, 3) * cls.TOOL_SCALE

    @classmethod
    def gripper_width(cls, obs: dict[str, np.ndarray]) -> float:
        """The normalised gripper width (1: fully open)."""
        return float(obs["observation"][cls.width_at(cls.object_count(obs))])

    @classmethod
    def time_left(cls, obs: dict[str, np.ndarray]) -> float:
        """The share of the step budget left."""
        return float(obs["observation"][cls.time_left_at(cls.object_count(obs))])


def observation_space_for(config: TaskConfig, target: InverseTarget) -> gym.spaces.Dict:
    """The observation space a residual env of ``target`` has, without a simulator (to check policies early)."""
    recomputed = sum(recomputed_from_goals(target))
    return ObservationLayout(
        len(target.literals) - recomputed, len(restored_placements(target)), turn_count(target)
    ).space()
