"""The base controller the residual is added to, and the env in which SAC acts on the residual alone.

Residual policy learning (Silver et al. 2018, Johannink et al. 2019): the action sent to the arm is
``clip(base(obs) + residual_scale * pi(obs))``; SAC learns ``pi`` on the derived reward and nothing
clones a script. With a base the residual's reach is small (0.1) and the arm
starts from a controller that already restores; without one (``none``) SAC learns the whole action
from the reward, with its own levers (results/NOTES.md, "SAC alone ships without the curriculum"). The residual acts where the base closes the
hand (grasping, carrying); where it opens it (approaching, letting go, backing off) the base acts
alone: a few millimetres of residual there change where the fingers meet or leave the object
(results/NOTES.md, "The several-object base").

The base ``restore`` serves any task whose I(o) restores an ``at_pose(object, pose)`` literal: a
function of the observation alone, it grasps the object where it is (``achieved_goal``), carries it to
the goal pose (``desired_goal``) and lets go, in the unchanged 4-D ``pd_ee_delta_pos`` action. ``none``
is no base: SAC from the reward alone (``residual_scale`` is then the TCP's reach of one step).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np

from invman.errors import ConfigError
from invman.residual.env import ResidualEnv
from invman.residual.observation import ObservationLayout
from invman.sim.arm import finger_entry
from invman.tasks.settings import BASE_ENTRIES, ResidualSettings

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
# in the last fifth of the budget (PushCube: 10 of 50 steps) let go and back off wherever the object is: the fences
# (gripper_open) are judged when the budget ends, and under action noise a late release is what fails
LET_GO = 0.2

# With several objects the hand travels between them, past neighbours its fingers can knock
# (results/NOTES.md, "The several-object base"):
# each object within this of its goal is placed on a first pass: the budget goes to every object first;
# then, every object that close, the hand goes back for those beyond PLACED (as the one-object rules do)
PLACED_SEVERAL = 0.003
HELD = 0.015  # closed fingers within this of an object's centre (xy and z) hold it: a turned cube sits off the TCP
EMPTY = 0.3  # fingers closed below this width hold nothing: open again
OPEN = 0.9  # fingers around a placed object open to this width before the hand rises (rising earlier drags it)
# going to an object the hand stays CONE x its xy distance above it (at most LIFT): it comes down only
# once over it, so overshooting does not sweep the fingers through a neighbour
CONE = 3.0
TRAVEL = 0.3  # the largest xy action going to an object: a saturated step overshoots by 1-2 cm
# ... and no more than the xy distance left (10 per metre: a target step as long as that distance): the
# hand slows as it arrives instead of overshooting and coming down on the object's edge
ARRIVE = 10.0
SETTLE = (
    0.2  # the largest downward action in the last SETTLE_ZONE over an object: the grasp closes at its centre, not below
)
SETTLE_ZONE = 0.03  # the height over an object (within 2 NEAR in xy) where the descent is capped at SETTLE
GRASP_HEIGHT = 0.004  # the TCP this close above the object's centre, and within NEAR of it in xy: close the fingers
# a hand lower than this share of LIFT over another object is low enough to knock it: it rises first
LOW_OVER_OTHER = 0.8


def restoring_action(obs: dict[str, np.ndarray]) -> np.ndarray:
    """The base's action for one observation: grasp an object, carry it to its goal, let go, back off.

    A function of the observation alone (no phase memory), so it acts the same whatever the residual
    did in the steps before. What the fingers do follows from where the hand is: around an object
    and closed: carry it (or open, once it is at its goal); around it and open: close; the object
    released near its goal: back off upwards, never with the fingers shut; anywhere else: descend
    onto it. Near the end of the budget (``LET_GO``) it opens and backs off whatever the state.

    One object and several are two rule sets: the one-object rules are those every shipped
    one-object policy was trained over (its residual is added to them, so changing them changes
    those results; the fingers-shut rule came after and leaves their held-out episodes as they
    were, results/NOTES.md); the several-object rules add the travel between objects.
    """
    if ObservationLayout.object_count(obs) == 1:
        return _restore_one(obs)
    return _restore_several(obs)


def holding_action(obs: dict[str, np.ndarray]) -> np.ndarray:
    """``restore``, but the carried object is held at its goal until the budget's release window
    (``LET_GO``) instead of let go on arrival: a residual that turns what the hand holds (TurnCube's
    wrist) has the budget's middle to turn it in. With several objects it is ``restore`` (each is let go
    before the next is fetched)."""
    if ObservationLayout.object_count(obs) == 1:
        return _restore_one(obs, hold=True)
    return _restore_several(obs)


def _restore_one(obs: dict[str, np.ndarray], hold: bool = False) -> np.ndarray:
    obj = ObservationLayout.object_positions(obs)[0]
    goal = ObservationLayout.goal_positions(obs)[0]
    relative = ObservationLayout.tool_relative(obs)[0]
    tcp = obj + relative
    width = ObservationLayout.gripper_width(obs)
    off = float(np.linalg.norm((goal - obj)[:2]))
    near = float(np.linalg.norm(relative)) < NEAR
    late = ObservationLayout.time_left(obs) < LET_GO
    if near and width < HOLD_WIDTH:  # open in place first: rising while closed would lift and drop it
        release = late or (off < AT_GOAL and not hold)
        target, gripper = (tcp, 1.0) if release else (tcp + (goal - obj), -1.0)
    elif late or off < PLACED:  # back off upwards, once the fingers are open: a cube can slip past NEAR
        # in a closed grasp, and rising with the fingers still shut drags it off (results/NOTES.md)
        target = np.array([tcp[0], tcp[1], obj[2] + LIFT]) if width >= HOLD_WIDTH else tcp
        gripper = 1.0
    elif near:
        target, gripper = tcp, -1.0
    else:
        target, gripper = obj, 1.0
    return np.array([*np.clip((target - tcp) * GAIN, -1.0, 1.0), gripper], dtype=np.float32)


def _restore_several(obs: dict[str, np.ndarray]) -> np.ndarray:
    """Restore each object in turn, the nearest one not yet placed first, never disturbing the others;
    then go back, nearest first, for those left between PLACED and PLACED_SEVERAL.

    Every position is taken relative to the hand (``tool_relative``): each object's goal is in its own
    episode frame, so only the hand-to-object and object-to-goal vectors compare across objects.
    """
    objects = ObservationLayout.object_positions(obs)
    goals = ObservationLayout.goal_positions(obs)
    relative = ObservationLayout.tool_relative(obs)  # TCP minus each object
    width = ObservationLayout.gripper_width(obs)
    late = ObservationLayout.time_left(obs) < LET_GO
    off = np.linalg.norm((goals - objects)[:, :2], axis=1)
    xy = np.linalg.norm(relative[:, :2], axis=1)
    z = relative[:, 2]
    to_restore = off >= PLACED_SEVERAL
    if not to_restore.any():  # the second pass
        to_restore = off >= PLACED
    around = (xy < HELD) & (np.abs(z) < HELD)
    move, gripper = np.zeros(3), 1.0
    if (around & (width < HOLD_WIDTH) & (width > EMPTY)).any():  # holding one
        i = int(np.argmin(np.where(around, xy, np.inf)))
        waiting = bool(np.delete(to_restore, i).any())
        if not (late or off[i] < AT_GOAL or (waiting and off[i] < PLACED)):
            move, gripper = goals[i] - objects[i], -1.0
    elif width <= EMPTY or (width < OPEN and (around & ~to_restore).any()):
        pass  # open in place: closed on nothing, or letting go of a placed object
    elif late or not to_restore.any():
        i = int(np.argmin(xy))
        move = np.array([0.0, 0.0, LIFT - z[i]])
    else:
        pending = np.flatnonzero(to_restore)
        i = int(pending[np.argmin(xy[pending])])
        # low over another object, and nearer to it than to the one it goes to: rise off it first (a
        # neighbour nearer the goal than CLEAR would otherwise send the hand up at every descent)
        over_other = (xy < CLEAR) & (xy < xy[i]) & (z < LIFT * LOW_OVER_OTHER)  # xy < xy[i] leaves out i itself
        if over_other.any():
            move = np.array([0.0, 0.0, LIFT - z[int(np.argmax(over_other))]])
        elif xy[i] < NEAR and z[i] < GRASP_HEIGHT:
            gripper = -1.0
        else:
            return np.array([*_approach(relative[i]), gripper], dtype=np.float32)
    return np.array([*np.clip(move * GAIN, -1.0, 1.0), gripper], dtype=np.float32)


def _approach(relative: np.ndarray) -> np.ndarray:
    """The open hand's xyz action toward an object it is ``relative`` (TCP minus object) to: over it
    along a cone (CONE), no faster than TRAVEL sideways and slowing as it arrives (ARRIVE), slowly
    (SETTLE) down the last centimetres."""
    xy, z = float(np.linalg.norm(relative[:2])), float(relative[2])
    height = min(LIFT, CONE * max(0.0, xy - NEAR / 2))
    action = np.clip(np.array([-relative[0], -relative[1], height - z]) * GAIN, -1.0, 1.0)
    if xy < 2 * NEAR and z < SETTLE_ZONE:
        action[2] = max(action[2], -SETTLE)
    limit = min(TRAVEL, ARRIVE * xy)
    action[:2] *= min(1.0, limit / max(float(np.linalg.norm(action[:2])), 1e-9))
    return action


Observation = dict[str, np.ndarray]
Act = Callable[[Observation], np.ndarray]

BASE_CONTROLLERS: dict[str, Act | None] = {"restore": restoring_action, "restore_hold": holding_action, "none": None}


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


def composed(base: str, scale: float, residual: Act, gripper: str = ResidualSettings.gripper) -> Act:
    """The arm's action: ``clip(base(obs) + scale * residual(obs), -1, 1)``, the base's alone where it
    opens the hand (``composed_action_for``)."""
    controller = base_controller(base)

    def act(obs: dict[str, np.ndarray]) -> np.ndarray:
        return composed_action_for(controller, scale, obs, residual(obs), gripper)

    return act


class ResidualActions(gym.Wrapper):
    """A residual env whose action is the residual: the base's action is added before the arm moves.

    SAC's replay buffer, critic and entropy then all concern the residual. ``compute_reward`` is the
    env's (HER relabels through it); the observation is the env's unchanged.
    """

    def __init__(self, env: ResidualEnv, base: str, scale: float, gripper: str = ResidualSettings.gripper) -> None:
        super().__init__(env)
        self.residual_env = env
        self.controller = base_controller(base)
        self.scale = scale
        self.gripper = gripper
        self._obs: dict[str, np.ndarray] | None = None

    def reset(self, **kwargs: Any) -> tuple[dict[str, np.ndarray], dict]:
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict]:
        if self._obs is None:
            raise RuntimeError("ResidualActions.step before reset")
        composed_action = composed_action_for(self.controller, self.scale, self._obs, action, self.gripper)
        obs, reward, terminated, truncated, info = self.residual_env.step(composed_action)
        self._obs = obs
        return obs, reward, terminated, truncated, info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """The residual env's reward for (possibly relabelled) goals."""
        return self.residual_env.compute_reward(achieved_goal, desired_goal, info)


def composed_action_for(
    controller: Act | None,
    scale: float,
    obs: dict[str, np.ndarray],
    residual: Any,
    gripper: str = ResidualSettings.gripper,
) -> np.ndarray:
    """One composed action: the base's for ``obs`` plus ``scale`` x ``residual``, clipped to the box;
    where the base opens its hand (approaching, letting go, backing off) the base acts alone. With no
    base, ``gripper`` says what the residual's finger entry means (``settings.GRIPPERS``).

    A residual longer than the base's four entries (``[residual] action = "position_yaw"``) turns the
    wrist with its fifth, whole and everywhere: no base turns the wrist, so there is nothing to stay
    near, and ManiSkill's largest turn a step (0.1 rad) is already small."""
    residual = np.asarray(residual, dtype=np.float64).reshape(-1)
    action = scale * residual[:BASE_ENTRIES]
    if controller is None:
        if action.shape == (BASE_ENTRIES,):  # an action of invman's layouts (make_learner takes any env)
            # no base: ``scale`` is the reach of one step of the TCP. As a target the finger entry is
            # whole (scaling it would only narrow the fingers around half shut); as a move, ``scale`` is
            # its reach too, from the target the fingers' width is now
            if gripper == "target":
                action[3] = float(residual[3])
            else:
                width = ObservationLayout.gripper_width(obs) * ObservationLayout.WIDTH_SCALE
                action[3] = finger_entry(width) + scale * float(residual[3])
    else:
        base = controller(obs)
        action = base if base[3] > 0 else action + base
    return np.clip(np.concatenate([action, residual[BASE_ENTRIES:]]), -1.0, 1.0).astype(np.float32)
