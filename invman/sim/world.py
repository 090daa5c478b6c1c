"""A task's live ManiSkill env plus what it must remember: the reference poses of this episode."""

from __future__ import annotations

import logging
import weakref
from typing import Any, Protocol

import numpy as np

from grounding import SceneGraph
from grounding.maniskill import PoseBinding, actor_pose, scene_from_env
from grounding.predicates import yaw_of
from invman.errors import ConfigError
from invman.runtime import interrupt
from invman.sim import ee_control
from invman.tasks.config import TaskConfig


class _QuietActorPoses(logging.Filter):
    """Drop ManiSkill's per-reset warning that an env's own actor or robot builder has no initial pose.

    PullCube-v1 builds its goal marker so, StackPyramid-v1 its robot: the warning repeats on every
    fresh scene (every episode here) and is ManiSkill's to fix, not the user's.
    """

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        return not any(f"No initial pose set for {kind} builder" in message for kind in ("actor", "articulation"))


def make_env(config: TaskConfig, *, render: bool = False, max_episode_steps: int | None = None) -> Any:
    """Create the task's ManiSkill env: one scene on the CPU simulator and the CPU renderer.

    One env per process: ManiSkill's CPU simulator has no batched scenes (that is its GPU backend's).
    """
    import gymnasium as gym
    import mani_skill.envs  # noqa: F401  (registers the envs)
    from mani_skill.utils.logging_utils import logger  # ManiSkill's own (its name ends in a space)

    if not any(isinstance(f, _QuietActorPoses) for f in logger.filters):
        logger.addFilter(_QuietActorPoses())

    try:
        return gym.make(
            config.env_id,
            obs_mode="state",
            control_mode=config.control_mode,
            sim_backend="cpu",
            render_backend="cpu",
            render_mode="rgb_array" if render else None,
            max_episode_steps=max_episode_steps or config.max_episode_steps,
        )
    except gym.error.Error as exc:
        raise ConfigError(f"cannot make env {config.env_id!r}: {exc}") from exc


def control_step(env: Any, action: Any) -> None:
    """Advance ``env`` by one control step under ``action``: its controller and the physics, nothing else.

    ManiSkill's ``env.step`` also builds its observation, its info (the task's ``evaluate``) and its
    dense reward, which invman never reads (it reads the scene itself) and which are a large share of a
    CPU-simulator step (results/NOTES.md). ManiSkill's own ``_step_action`` (mani-skill 3.0.1, pinned)
    is the rest of ``step``; the state it leaves is the same bit for bit (a ``sim`` test compares them).
    The gym wrappers' time limit is not counted: nothing here reads a truncation of the world's env.
    The arm's targets come from ``ee_control`` where it takes the controller over (ManiSkill's numbers,
    sooner); what torch arithmetic is left needs no gradient, and without autograd's bookkeeping it is
    the same numbers, sooner.
    """
    import torch

    interrupt.check()  # a safe point for Ctrl-C and SIGTERM, every control step
    unwrapped = env.unwrapped
    with torch.no_grad():
        if ee_control.set_action(unwrapped, action):
            unwrapped._step_action(None)  # ManiSkill's physics substeps, the action set already
        else:
            unwrapped._step_action(action)
    unwrapped._elapsed_steps += 1
    for observer in _OBSERVERS.get(env, ()):
        observer.stepped()


class StepObserver(Protocol):
    """Something that watches a world's control steps (a video recorder) and is told what happens."""

    def stepped(self) -> None: ...

    def caption(self, text: str) -> None: ...


# env -> its observers: the arm steps the env itself (``control_step(env, ...)``), not the world
_OBSERVERS: weakref.WeakKeyDictionary[Any, list[StepObserver]] = weakref.WeakKeyDictionary()


class World:
    """One env of one task: reset by seed, read as a scene graph, snapshot and restore."""

    def __init__(self, config: TaskConfig, env: Any | None = None, render: bool = False) -> None:
        from invman.sim.skills import task_skills

        # the task's skills, invman's and its folder's own: one without an implementation fails here,
        # before the env starts
        self.skills = task_skills(config)
        self.config = config
        self.env = env if env is not None else make_env(config, render=render)
        self.pose_positions: dict[str, tuple[float, float, float]] = {}
        self.pose_yaws: dict[str, float] = {}  # the poses taken from an object: its turn about z at reset
        self.seed: int | None = None

    @property
    def unwrapped(self) -> Any:
        """The ManiSkill env under the gym wrappers."""
        return self.env.unwrapped

    def reset(self, seed: int) -> SceneGraph:
        """Reset the env with ``seed`` in a fresh physics scene, record the reference poses, return the start scene.

        A fresh scene (ManiSkill's ``reconfigure``) because a plain reset keeps some solver state: an
        episode's outcome would depend on the episodes simulated before it in the same process.
        """
        self.env.reset(seed=seed, options={"reconfigure": True})
        self.seed = seed
        self.pose_positions = {}
        self.pose_yaws = {}
        for pose in self.config.poses:
            source = pose.actor if pose.actor is not None else self._object(pose.from_object).actor
            position, orientation = actor_pose(self.env, source)
            z = pose.z if pose.z is not None else position[2]
            self.pose_positions[pose.name] = (position[0], position[1], z)
            if pose.from_object is not None:  # an object's pose keeps its turn; a marker's has none
                self.pose_yaws[pose.name] = yaw_of(orientation)
        return self.scene()

    def _object(self, name: str | None) -> Any:
        for obj in self.config.objects:
            if obj.name == name:
                return obj
        raise ConfigError(
            f"pose refers to unknown object {name!r}; objects are {[o.name for o in self.config.objects]}"
        )

    def scene(self) -> SceneGraph:
        """Snapshot the current state as a scene graph."""
        # the task's poses, then any a plan's bindings named (the replanner's "here"), as points
        radii = {p.name: p.radius for p in self.config.poses}
        poses = [
            PoseBinding(name, at, radii.get(name, 0.0), self.pose_yaws.get(name))
            for name, at in self.pose_positions.items()
        ]
        return scene_from_env(self.env, self.config.objects, poses, meta={"task": self.config.name, "seed": self.seed})

    def position(self, name: str) -> np.ndarray:
        """Current position of an object, or the recorded position of a reference pose."""
        if name in self.pose_positions:
            return np.asarray(self.pose_positions[name])
        return np.asarray(actor_pose(self.env, self._object(name).actor)[0])

    def yaw(self, name: str) -> float:
        """An object's rotation about the world z axis (rad), from its live pose."""
        from scipy.spatial.transform import Rotation

        w, x, y, z = actor_pose(self.env, self._object(name).actor)[1]
        return float(Rotation.from_quat([x, y, z, w]).as_euler("zyx")[0])

    def step(self, action: Any) -> None:
        """One control step of the env under ``action`` (``control_step``)."""
        control_step(self.env, action)

    def observe(self, observer: StepObserver) -> None:
        """Tell ``observer`` of every control step from now on, and of what ``narrate`` says."""
        _OBSERVERS.setdefault(self.env, []).append(observer)

    def unobserve(self, observer: StepObserver) -> None:
        """Stop telling ``observer``."""
        observers = _OBSERVERS.get(self.env, [])
        if observer in observers:
            observers.remove(observer)

    def narrate(self, text: str) -> None:
        """Say what the world's steps are about to do (a video's caption); nothing when nobody observes."""
        for observer in _OBSERVERS.get(self.env, ()):
            observer.caption(text)

    def success(self) -> bool:
        """ManiSkill's own success flag for the current state."""
        info = self.unwrapped.evaluate()
        return bool(np.asarray(info["success"]).reshape(-1)[0])

    def state(self) -> dict[str, Any]:
        """ManiSkill's state dict of the whole scene (for snapshots)."""
        return self.unwrapped.get_state_dict()  # type: ignore[no-any-return]

    def restore(
        self,
        state: dict[str, Any],
        pose_positions: dict[str, tuple[float, float, float]],
        pose_yaws: dict[str, float] | None = None,
    ) -> None:
        """Restore a snapshot taken with ``state()`` and the episode's reference poses."""
        self.unwrapped.set_state_dict(state)
        self.pose_positions = dict(pose_positions)
        self.pose_yaws = dict(pose_yaws or {})

    def close(self) -> None:
        """Close the env."""
        self.env.close()
