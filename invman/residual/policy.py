"""A trained residual policy: loaded once and checked against the env, rolled out by the one loop everyone uses."""

from __future__ import annotations

import json
import sys
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from invman.errors import PolicyError
from invman.residual.base_controller import BASE_CONTROLLERS, Act, Observation, composed
from invman.residual.env import ResidualEnv
from invman.residual.observation import observation_space_for
from invman.symbolic.structs import InverseTarget
from invman.tasks.config import TaskConfig
from invman.tasks.settings import ACTIONS, ResidualSettings

# what a policy file says of itself (ResidualSAC's attributes, saved in its data as plain JSON)
RECORD = (
    "task",
    "reward",
    "base",
    "residual_scale",
    "gripper",
    "observation_shapes",
    "settings_digest",
    "action_layout",
)


def _space_shapes(space: Any) -> Any:
    """A space's shape, or for a dict space its key -> shape mapping (what a policy was built for)."""
    spaces = getattr(space, "spaces", None)
    if isinstance(spaces, dict):
        return {key: tuple(sub.shape) for key, sub in spaces.items()}
    return tuple(space.shape)


def stored_data(path: Path) -> dict[str, Any]:
    """The ``data`` entry of an SB3 zip, read as JSON (nothing in it is unpickled here)."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data").decode("utf-8"))
    except (zipfile.BadZipFile, KeyError, UnicodeDecodeError, json.JSONDecodeError, OSError) as exc:
        raise PolicyError(
            f"cannot load policy {str(path)!r}: not a policy.zip that invman train wrote ({exc})"
        ) from exc
    if not isinstance(data, dict):
        raise PolicyError(f"cannot load policy {str(path)!r}: its data is {type(data).__name__}, not a table")
    return data


def unpickled_free(data: dict[str, Any], known: dict[str, Any]) -> dict[str, Any]:
    """``custom_objects`` for SB3's load that leave nothing of ``data`` to unpickle: ``known`` (invman's
    own objects for the entries that matter) and None for every other pickled entry.

    SB3 cloudpickles what JSON cannot hold (the spaces, the policy class, schedules, the last
    observation) and unpickles it on load unless ``custom_objects`` names it; a pickle can run any code.
    """
    pickled = {key for key, value in data.items() if isinstance(value, dict) and ":serialized:" in value}
    if isinstance(data.get("policy_kwargs"), dict) and ":serialized:" in data["policy_kwargs"]:
        raise PolicyError("its policy_kwargs are pickled (a class or function in them); invman writes them as JSON")
    return {**{key: None for key in pickled}, **known}


def _replacements(data: dict[str, Any], observation_space: gym.Space, action_shape: tuple[int, ...]) -> dict[str, Any]:
    """What a policy needs of its pickled entries: its weights are read with ``weights_only``, its spaces
    are the env's; it acts and is not trained further, so no schedule or replay buffer."""
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
    from stable_baselines3.sac.policies import MultiInputPolicy

    known: dict[str, Any] = {
        "policy_class": MultiInputPolicy,
        "observation_space": observation_space,
        "action_space": gym.spaces.Box(-1.0, 1.0, shape=action_shape, dtype=np.float32),
        "lr_schedule": lambda _: 0.0,  # a loaded policy acts; it is not trained further
        "train_freq": TrainFreq(1, TrainFrequencyUnit.STEP),
        # a policy acts without its replay buffer; a HER buffer would insist on an env to load
        "replay_buffer_class": None,
        "replay_buffer_kwargs": {},
        "buffer_size": 1,
    }
    return unpickled_free(data, known)


def load_policy(path: str | Path, config: TaskConfig, target: InverseTarget) -> Any:
    """Load a SAC policy for ``config``'s residual env of ``target``, unpickling nothing, and check it fits.

    The file's own record (``RECORD``: task, reward, base, scale, observation shapes) must agree with
    the task it is used for; a settings digest that differs is said on stderr. The weights are read
    with ``torch.load(weights_only=True)``.
    """
    from stable_baselines3 import SAC

    path = Path(path)
    if not path.is_file():
        what = "is a folder" if path.is_dir() else "does not exist"
        raise PolicyError(f"policy file {str(path)!r} {what}; give a policy.zip that invman train wrote")
    observation_space = observation_space_for(config, target)
    data = stored_data(path)
    try:
        replacements = _replacements(data, observation_space, (config.residual.action_size,))
    except PolicyError as exc:
        raise PolicyError(f"cannot load policy {str(path)!r}: {exc}") from None
    recorded = {key: data.get(key) for key in RECORD if key in data}
    shapes = {key: list(shape) for key, shape in _space_shapes(observation_space).items()}
    if recorded.get("task") not in (None, config.name):
        raise PolicyError(f"policy {path} was trained for task {recorded['task']!r}, not for {config.name!r}")
    layout, trained = config.residual.action, recorded.get("action_layout") or "position"  # older: position only
    if trained != layout:
        raise PolicyError(
            f"policy {path} acts with action layout {trained!r} ({', '.join(ACTIONS.get(str(trained), ()))}), "
            f"task {config.name}'s env takes {layout!r} ({', '.join(ACTIONS[layout])}); train one for it, or set "
            "[residual] action to the policy's"
        )
    if recorded.get("observation_shapes") not in (None, shapes):
        raise PolicyError(
            f"policy {path} expects observations {recorded['observation_shapes']}, task {config.name}'s env gives {shapes}"
        )
    missing = [key for key in ("base", "residual_scale") if key not in data]
    if missing:
        raise PolicyError(
            f"policy {path} does not record its {' and '.join(missing)}: it is not a policy.zip invman train wrote"
        )
    digest = recorded.get("settings_digest")
    if digest not in (None, config.settings_digest):
        # not refused: the same policy under other predicate numbers is a question users ask (invman fit's
        # paired evaluation); it is said, since the fence literals' terms of the observation move with them
        print(
            f"invman: policy {path} was trained with other predicate, handoff or episode settings (digest "
            f"{digest}, these {config.settings_digest}): its observation's literal terms or its episodes may differ",
            file=sys.stderr,
        )
    base = data["base"]
    if base not in BASE_CONTROLLERS:
        raise PolicyError(f"policy {path} was trained over base {base!r}; this invman has {sorted(BASE_CONTROLLERS)}")
    try:
        model = SAC.load(path, device="cpu", custom_objects=replacements)
    except Exception as exc:  # SB3 and torch raise zipfile, shape and value errors
        message = " ".join(str(exc).split())[:300]
        raise PolicyError(
            f"cannot load policy {str(path)!r} for task {config.name} (observations {shapes}): {message}"
        ) from exc
    return model


def acting(model: Any) -> Act:
    """The arm's action of a loaded policy: its base controller's plus its deterministic residual.

    The base, the residual's scale and the finger entry's meaning are the ones the policy was trained
    with (its file's record).
    """
    base, scale = model.base, float(model.residual_scale)
    return composed(base, scale, lambda obs: model.predict(obs, deterministic=True)[0], gripper_of(model))


def gripper_of(model: Any) -> str:
    """What a policy's finger entry means (``settings.GRIPPERS``); a file from before the record: target."""
    return str(getattr(model, "gripper", ResidualSettings.gripper))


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
        info = rollout(env, obs, act)[0]
        infos.append({**info, "by_object": env.by_object()})
    return infos


def evaluate_policy_on(env: ResidualEnv, act: Act, episodes: int, seed: int) -> dict[str, Any]:
    """Success rate, mean distance and fence-violation rate over ``final_infos``' episodes; with several
    restored objects also each one's (``by_object``: its mean distance, the share where it is restored)."""
    infos = final_infos(env, act, episodes, seed)
    result: dict[str, Any] = {
        "success": float(np.mean([i["success"] for i in infos])),
        "distance_mm": float(np.mean([i["distance_mm"] for i in infos])),
        "fence_violation_rate": float(np.mean([i["fence_violations"] > 0 for i in infos])),
    }
    if len(env.objects) > 1:
        result["by_object"] = {
            obj: {key: float(np.mean([i["by_object"][obj][key] for i in infos])) for key in ("distance_mm", "restored")}
            for obj in env.objects
        }
    return result
