"""The base controller the residual is added to, and the env in which SAC acts on the residual alone.

Residual policy learning (Silver et al. 2018, Johannink et al. 2019): the action sent to the arm is
``clip(base(obs) + residual_scale * pi(obs))``; SAC learns ``pi`` on the derived reward and nothing
clones a script. SAC from scratch does not find the restoration within the budget: exploring near the
object knocks it away (results/NOTES.md), hence a base.

The base ``restore`` serves any task whose I(o) restores an ``at_pose(object, pose)`` literal: a
function of the observation alone, it grasps the object where it is (``achieved_goal``), carries it to
the goal pose (``desired_goal``) and lets go, in the unchanged 4-D ``pd_ee_delta_pos`` action. ``none``
is no base: SAC from the reward alone (then ``residual_scale`` 1 gives it the whole action box).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from invman.errors import ConfigError
from invman.residual.env import ObservationLayout, ResidualEnv

GAIN = 30.0  # action per metre of TCP error (1.0 = a 10 cm target step)
# the carried object is this close to the goal pose in xy: let go (closer than this, the carry's last
# steps no longer shrink the error before LET_GO ends the episode)
AT_GOAL = 0.0005
# an open hand with the object this close to the goal backs off instead of grasping again; farther, it
# grasps again: an object the perturbation moved a few millimetres is restored too, not left where it is
PLACED = 0.001
NEAR = 0.006  # the TCP this close to the object's centre: the fingers are around it
HOLD_WIDTH = 0.7  # normalised gripper width below which fingers around the object hold it
LIFT = 0.05  # back off this far above the object once it is released
# an open hand within this of a placed object's centre in xy is over it (fingers spread 8 cm apart)
CLEAR = 0.05
# in the last fifth of the budget (10 of 50 steps) let go and back off wherever the object is: the fences
# (gripper_open) are judged when the budget ends, and under action noise a late release is what fails
LET_GO = 0.2


def restoring_action(obs: dict[str, np.ndarray]) -> np.ndarray:
    """The base's action for one observation: grasp an object, carry it to its goal, let go, back off.

    A function of the observation alone (no phase memory), so it acts the same whatever the residual
    did in the steps before. What the fingers do follows from where the hand is:
    around an object and closed: carry it (or open, once it is at its goal); around it and open:
    close; every object released near its goal: back off upwards; anywhere else: descend onto the
    first object not yet at its goal. With several objects it must not disturb the others: an open
    hand low over one already placed first rises off it, and an object within PLACED of its goal is
    let go while another waits. Near the end of the budget (``LET_GO``) it opens and backs off whatever the state.
    """
    objects = ObservationLayout.object_positions(obs)
    goals = ObservationLayout.goal_positions(obs)
    relative = ObservationLayout.tool_relative(obs)
    tcp = objects[0] + relative[0]
    width = ObservationLayout.gripper_width(obs)
    off = np.linalg.norm((goals - objects)[:, :2], axis=1)
    distance = np.linalg.norm(relative, axis=1)
    near = distance < NEAR
    late = ObservationLayout.time_left(obs) < LET_GO
    to_restore = off >= PLACED
    several = len(objects) > 1
    low = relative[:, 2] < LIFT * 0.8
    over_placed = ~to_restore & (np.linalg.norm(relative[:, :2], axis=1) < CLEAR) & low
    if (near & (width < HOLD_WIDTH)).any():  # open in place first: rising while closed would lift and drop it
        i = int(np.argmax(near))
        # with another object waiting, within PLACED is placed: the rest of the budget is the other's
        waiting = several and bool(np.delete(to_restore, i).any())
        release = late or off[i] < AT_GOAL or (waiting and off[i] < PLACED)
        target, gripper = (tcp, 1.0) if release else (tcp + (goals[i] - objects[i]), -1.0)
    elif late or not to_restore.any() or (several and over_placed.any()):
        i = int(np.argmin(distance))
        target, gripper = np.array([tcp[0], tcp[1], objects[i][2] + LIFT]), 1.0
    elif (near & to_restore).any():
        target, gripper = tcp, -1.0
    else:
        target, gripper = objects[int(np.argmax(to_restore))], 1.0
    return np.array([*np.clip((target - tcp) * GAIN, -1.0, 1.0), gripper], dtype=np.float32)


Observation = dict[str, np.ndarray]
Act = Callable[[Observation], np.ndarray]

BASE_CONTROLLERS: dict[str, Act | None] = {"restore": restoring_action, "none": None}


def base_controller(name: str) -> Act | None:
    """The base controller called ``name`` (None: no base)."""
    if name not in BASE_CONTROLLERS:
        raise ConfigError(f"unknown base controller {name!r}; valid are {sorted(BASE_CONTROLLERS)}")
    return BASE_CONTROLLERS[name]


def restores(base: str, env: ResidualEnv) -> set[str]:
    """The literals of ``env``'s I(o) that the base ``base`` drives toward: ``restore`` its at_pose
    placements and, letting go, gripper_open(); ``none`` nothing."""
    if base_controller(base) is None:
        return set()
    return {f"at_pose({obj},{pose})" for obj, pose in zip(env.objects, env.poses, strict=True)} | {"gripper_open()"}


def left_to_the_residual(base: str, env: ResidualEnv) -> dict[str, int]:
    """The literals active at the env's handoffs (unperturbed) that the base does not restore, with the
    number of handoffs at which each is active: only the learned residual can restore those."""
    served = restores(base, env)
    counts: dict[str, int] = {}
    for index in range(len(env.handoffs)):
        env.reset(options={"handoff": index, "offset": np.zeros((len(env.objects), 2))})
        for name, active in zip(env.literal_names, env.active_mask, strict=True):
            if active and name not in served:
                counts[name] = counts.get(name, 0) + 1
    return counts


def composed(base: str, scale: float, residual: Act) -> Act:
    """The arm's action: ``clip(base(obs) + scale * residual(obs), -1, 1)``."""
    controller = base_controller(base)

    def act(obs: dict[str, np.ndarray]) -> np.ndarray:
        return composed_action_for(controller, scale, obs, residual(obs))

    return act


class ResidualActions(gym.Wrapper):
    """A residual env whose action is the residual: the base's action is added before the arm moves.

    SAC's replay buffer, critic and entropy then all concern the residual. ``compute_reward`` is the
    env's (HER relabels through it); the observation is the env's unchanged.
    """

    def __init__(self, env: ResidualEnv, base: str, scale: float) -> None:
        super().__init__(env)
        self.residual_env = env
        self.controller = base_controller(base)
        self.scale = scale
        self._obs: dict[str, np.ndarray] | None = None

    def reset(self, **kwargs: Any) -> tuple[dict[str, np.ndarray], dict]:
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        if self._obs is None:
            raise RuntimeError("ResidualActions.step before reset")
        composed_action = composed_action_for(self.controller, self.scale, self._obs, action)
        obs, reward, terminated, truncated, info = self.residual_env.step(composed_action)
        self._obs = obs
        return obs, reward, terminated, truncated, info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """The residual env's reward for (possibly relabelled) goals."""
        return self.residual_env.compute_reward(achieved_goal, desired_goal, info)


def composed_action_for(controller: Act | None, scale: float, obs: dict[str, np.ndarray], residual: Any) -> np.ndarray:
    """One composed action: the base's for ``obs`` plus ``scale`` x ``residual``, clipped to the box."""
    action = scale * np.asarray(residual, dtype=np.float64).reshape(-1)
    if controller is not None:
        action = action + controller(obs)
    return np.clip(action, -1.0, 1.0).astype(np.float32)
