"""The teacher: a demonstrator in the residual's own action space, and the episodes it puts in SAC's replay buffer.

SAC from scratch does not find the residual within the budget: exploring near the object knocks it
away, and the critic learns to keep the hand away from it (results/NOTES.md). The
demonstrator is a function of the observation alone: it grasps the object where it is
(``achieved_goal``), carries it to the goal pose (``desired_goal``) and lets go, all in the unchanged
4-D ``pd_ee_delta_pos`` action. Its episodes seed the replay buffer and are cloned into the actor;
because it needs no memory it also labels the states the learner visits (DAgger, ``learner.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from invman.residual.env import ObservationLayout, ResidualEnv

GAIN = 30.0  # action per metre of TCP error (1.0 = a 10 cm target step)
# the carried object is this close to the goal pose in xy: let go. Tighter, under action noise it never
# comes that close and never lets go
AT_GOAL = 0.001
PLACED = 0.005  # an open hand with the object this close to the goal backs off instead of regrasping
NEAR = 0.006  # the TCP this close to the object's centre: the fingers are around it
HOLD_WIDTH = 0.7  # normalised gripper width below which fingers around the object hold it
LIFT = 0.05  # back off this far above the object once it is released
# in the last fifth of the budget (10 of 50 steps) let go and back off wherever the object is: the fences
# (gripper_open) are judged when the budget ends, and under action noise a late release is what fails
LET_GO = 0.2


def restoring_action(obs: dict[str, np.ndarray]) -> np.ndarray:
    """The demonstrator's action for one observation: grasp the object, carry it to the goal, let go, back off.

    A function of the observation alone (no phase memory), so it can also label the states a learner
    visits (``demo_label_visited``, DAgger). What the fingers do follows from where the hand is:
    around the object and closed: carry it (or open, once it is at the goal); around it and open:
    close; released near the goal: back off upwards; anywhere else: descend onto the object. Near the
    end of the budget (``LET_GO``) it opens and backs off whatever the state.
    """
    obj = ObservationLayout.object_position(obs)
    goal = ObservationLayout.goal_position(obs)
    relative = ObservationLayout.tool_relative(obs)
    tcp = obj + relative
    width = ObservationLayout.gripper_width(obs)
    off = float(np.linalg.norm((goal - obj)[:2]))
    near = float(np.linalg.norm(relative)) < NEAR
    late = ObservationLayout.time_left(obs) < LET_GO
    if near and width < HOLD_WIDTH:  # open in place first: rising while closed would lift and drop the object
        target, gripper = (tcp, 1.0) if late or off < AT_GOAL else (tcp + (goal - obj), -1.0)
    elif late or off < PLACED:
        target, gripper = np.array([tcp[0], tcp[1], obj[2] + LIFT]), 1.0
    elif near:
        target, gripper = tcp, -1.0
    else:
        target, gripper = obj, 1.0
    return np.array([*np.clip((target - tcp) * GAIN, -1.0, 1.0), gripper], dtype=np.float32)


def seed_replay_buffer(
    model: Any, env: ResidualEnv, episodes: int, seed: int
) -> tuple[dict[str, float], dict[str, np.ndarray], np.ndarray]:
    """Run ``episodes`` scripted episodes at the full perturbation and add them to ``model``'s buffer.

    Returns their success rate, mean final distance and the env steps they used (they count
    against the training budget), and their observations and actions for behaviour cloning.
    """
    observations: list[dict[str, np.ndarray]] = []
    actions: list[np.ndarray] = []
    rng = np.random.default_rng(seed)
    radius = env.settings.perturbation
    successes, distances, steps = [], [], 0
    for _ in range(episodes):
        options = {"handoff": int(rng.integers(len(env.handoffs))), "offset": rng.uniform(-radius, radius, 2)}
        obs, info = env.reset(options=options)
        done = False
        while not done:
            action = restoring_action(obs)
            observations.append(obs)
            actions.append(action)
            next_obs, reward, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            stored = dict(info, **({"TimeLimit.truncated": truncated and not terminated} if done else {}))
            model.replay_buffer.add(
                {k: v[None] for k, v in obs.items()},
                {k: v[None] for k, v in next_obs.items()},
                action[None],
                np.array([reward], dtype=np.float32),
                np.array([done]),
                [stored],
            )
            obs = next_obs
            steps += 1
        successes.append(info["success"])
        distances.append(info["distance_mm"])
    summary = {
        "episodes": episodes,
        "steps": steps,
        "success": float(np.mean(successes)) if successes else 0.0,
        "distance_mm": float(np.mean(distances)) if distances else 0.0,
    }
    stacked = {k: np.stack([o[k] for o in observations]) for k in (observations[0] if observations else {})}
    return summary, stacked, np.array(actions, dtype=np.float32).reshape(-1, 4)
