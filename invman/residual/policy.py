"""A trained residual policy: loaded once and checked against the env, rolled out by the one loop everyone uses."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from invman.errors import PolicyError
from invman.residual.base_controller import BASE_CONTROLLERS, Act, Observation, composed
from invman.residual.env import ResidualEnv


def _space_shapes(space: Any) -> Any:
    """A space's shape, or for a dict space its key -> shape mapping (what a policy was built for)."""
    spaces = getattr(space, "spaces", None)
    if isinstance(spaces, dict):
        return {key: tuple(sub.shape) for key, sub in spaces.items()}
    return tuple(space.shape)


def load_policy(path: str | Path, observation_space: gym.Space, action_shape: tuple[int, ...] = (4,)) -> Any:
    """Load a SAC policy and check it fits the residual env's observation and action spaces."""
    from stable_baselines3 import SAC

    path = Path(path)
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "does not exist"
        raise PolicyError(f"policy file {str(path)!r} {what}; give a policy.zip that invman train wrote")
    try:
        # a policy acts without its replay buffer; a HER buffer would insist on an env to load
        no_buffer: dict[str, Any] = {"replay_buffer_class": None, "replay_buffer_kwargs": {}, "buffer_size": 1}
        model = SAC.load(path, device="cpu", custom_objects=no_buffer)
    except Exception as exc:  # SB3 raises zipfile, pickle and value errors
        raise PolicyError(f"cannot load policy {str(path)!r}: {exc}") from exc
    if _space_shapes(model.observation_space) != _space_shapes(observation_space):
        raise PolicyError(
            f"policy {path} expects observations {_space_shapes(model.observation_space)}, "
            f"the env gives {_space_shapes(observation_space)}"
        )
    if tuple(model.action_space.shape or ()) != tuple(action_shape):
        raise PolicyError(f"policy {path} acts in shape {model.action_space.shape}, the env takes {action_shape}")
    base = getattr(model, "base", "none")
    if base not in BASE_CONTROLLERS:
        raise PolicyError(f"policy {path} was trained over base {base!r}; this invman has {sorted(BASE_CONTROLLERS)}")
    return model


def acting(model: Any) -> Act:
    """The arm's action of a loaded policy: its base controller's plus its deterministic residual.

    The base and the residual's scale are the ones the policy was trained with (saved in the file); a
    policy saved without them acts on the whole action box by itself.
    """
    base, scale = getattr(model, "base", "none"), float(getattr(model, "residual_scale", 1.0))
    return composed(base, scale, lambda obs: model.predict(obs, deterministic=True)[0])


def rollout(env: ResidualEnv, obs: Observation, act: Act, steps: int | None = None) -> tuple[dict[str, Any], int]:
    """Step ``act`` from ``obs`` for ``steps`` (default: until the env's budget ends); the last info, the steps."""
    info = env.status()
    taken = 0
    budget = env.settings.episode_steps if steps is None else steps
    while taken < budget:
        obs, _, terminated, truncated, info = env.step(act(obs))
        taken += 1
        if terminated or truncated:
            break
    return info, taken


def final_infos(env: ResidualEnv, act: Act, episodes: int, seed: int) -> list[dict[str, Any]]:
    """The last info of each deterministic episode on fixed (handoff, offset) pairs drawn from ``seed``,
    at the full radius."""
    rng = np.random.default_rng(seed)
    radius = env.settings.perturbation
    infos = []
    for _ in range(episodes):
        options = {
            "handoff": int(rng.integers(len(env.handoffs))),
            "offset": rng.uniform(-radius, radius, 2 * len(env.objects)),
        }
        obs, _ = env.reset(options=options)
        infos.append(rollout(env, obs, act)[0])
    return infos


def evaluate_policy_on(env: ResidualEnv, act: Act, episodes: int, seed: int) -> dict[str, float]:
    """Success rate, mean distance and fence-violation rate over ``final_infos``' episodes."""
    infos = final_infos(env, act, episodes, seed)
    return {
        "success": float(np.mean([i["success"] for i in infos])),
        "distance_mm": float(np.mean([i["distance_mm"] for i in infos])),
        "fence_violation_rate": float(np.mean([i["fence_violations"] > 0 for i in infos])),
    }
