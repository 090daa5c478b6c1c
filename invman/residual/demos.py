"""Scripted restorations in the residual's own action space, to seed SAC's replay buffer.

SAC from scratch does not find the residual within the budget: exploring near the object knocks it
away, and the critic learns to keep the hand away from it (measured, see the README). A few
episodes of a scripted restoration in the replay buffer (as in SAC/DDPG from demonstrations) show
the critic what restoring the active at_pose literal is worth; SAC then learns from its own episodes
and from the demonstrations alike, with the same reward. The script reads only the observation:
it grasps the object where it is (``achieved_goal``), carries it to the goal pose (``desired_goal``)
and lets go, all in the unchanged 4-D ``pd_ee_delta_pos`` action.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from invman.residual.env import GOAL_SCALE, TOOL_SCALE, ResidualEnv

GAIN = 30.0  # action per metre of TCP error (1.0 = a 10 cm target step)
GRIP_STEPS = 4  # steps to close or open the fingers
AT_GOAL = 0.0004  # the carried object is this close to the goal pose in xy: let go
LIFT = 0.05  # back off this far above the object once it is released


def grasp_carry_release(env: ResidualEnv) -> Iterator[np.ndarray]:
    """Yield actions for one episode: descend around the object, close, carry it to the goal, open, lift.

    Send each action to ``env.step`` before asking for the next; the script reads the env's last
    observation (``env.last_observation``).
    """
    phase, since = "descend", 0
    while True:
        obs = env.last_observation
        obj = obs["achieved_goal"].astype(np.float64) * GOAL_SCALE
        goal = obs["desired_goal"].astype(np.float64) * GOAL_SCALE
        tcp = obj + obs["observation"][:3].astype(np.float64) * TOOL_SCALE
        target, gripper = tcp, 1.0
        if phase == "descend":
            target = obj
            if np.linalg.norm(tcp - obj) < 0.006:
                phase, since = "close", env.steps
        elif phase == "close":
            gripper = -1.0
            if env.steps - since >= GRIP_STEPS:
                phase = "carry"
        elif phase == "carry":
            target, gripper = tcp + (goal - obj), -1.0
            if np.linalg.norm((goal - obj)[:2]) < AT_GOAL:
                phase, since = "open", env.steps
        elif phase == "open":
            if env.steps - since >= GRIP_STEPS:
                phase = "lift"
        else:
            target = np.array([tcp[0], tcp[1], obj[2] + LIFT])
        yield np.array([*np.clip((target - tcp) * GAIN, -1.0, 1.0), gripper], dtype=np.float32)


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
        script = grasp_carry_release(env)
        done = False
        while not done:
            action = next(script)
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
