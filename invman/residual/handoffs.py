"""Valid handoff states, made once by running the real prefix, then restored in microseconds.

A snapshot is ManiSkill's state dict of the whole scene plus the episode's reference poses and the
literals its I(o) waives, taken after the plan ran and the arm settled in the residual's starting
posture. A pool is made by one worker process per core it is given (``make_pool``), never in the
world that then trains on it.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from invman.errors import ConfigError, InvmanError
from invman.pipeline import cache_dir, forward_operator, run_prefix, target_for
from invman.planners.base import Planner
from invman.planners.builtin import BfsPlanner
from invman.runtime.atomic import write_bytes_via
from invman.sim.forward import run_forward
from invman.sim.primitives import Primitives
from invman.sim.world import World
from invman.symbolic.extraction import Extraction
from invman.symbolic.inverse import episode_target, restored_placements
from invman.symbolic.structs import InverseTarget, Literal
from invman.tasks.config import TaskConfig

TRAIN_SEED_BASE = 1_000_000  # training handoffs come from seeds >= this; evaluation seeds stay below


@dataclass(frozen=True)
class HandoffSnapshot:
    """One valid handoff: the scene state, the reference poses, the seed it came from, what it waives."""

    seed: int
    state: dict[str, Any]
    pose_positions: dict[str, tuple[float, float, float]]
    waived: tuple[Literal, ...] = ()  # the literals of I(o) its episode does not ask for (``episode_target``)
    pose_yaws: dict[str, float] = field(default_factory=dict)  # the poses' turns about z, where they have one


def settle_posture(world: World, height: float, objects: list[str]) -> None:
    """Put the TCP ``height`` above the first of ``objects`` (those the residual restores), open, the
    wrist turned so its fingers point away from their neighbours (``hand_yaw_for``), and hand control
    to the base mode, which keeps the wrist's orientation.

    The wrist is upright unless a perturbed object may lie beyond ``tilt_from_x``: the base mode's IK
    holds the orientation, and upright it cannot reach past x ~ 0.15 m (the hand then stops there), so
    it is pitched as the primitives pitch it for the farthest x the perturbation can carry an object to.
    """
    world.narrate("handoff: the hand settles over the object, open")
    primitives = Primitives(world)
    position = world.position(objects[0])
    reach = max(float(world.position(obj)[0]) for obj in objects) + np.sqrt(2) * world.config.residual.perturbation
    if world.config.residual.action == "position_yaw":
        # a residual that turns the wrist takes the object as it lies: fingers square to its faces, so the
        # grasp turns nothing and what is left to turn is the object's own error
        primitives.arm.yaw = primitives.face_yaw(objects[0])
    else:
        primitives.arm.yaw = primitives.hand_yaw_for(objects)
    primitives.arm.move_to(
        position + [0.0, 0.0, height], gripper=1.0, pitch=primitives.arm.pitch_for(reach), tolerance=0.003
    )
    primitives.arm.release_control()


def snapshot(world: World, target: InverseTarget) -> HandoffSnapshot:
    """Capture the current scene as a handoff snapshot of an episode whose I(o) is ``target``."""
    return HandoffSnapshot(
        int(world.seed or 0), world.state(), dict(world.pose_positions), target.waived, dict(world.pose_yaws)
    )


def restore(world: World, snap: HandoffSnapshot, base_mode: str) -> None:
    """Restore a snapshot and put the arm under the base control mode with a fresh controller."""
    world.restore(snap.state, snap.pose_positions, snap.pose_yaws)
    world.seed = snap.seed
    agent = world.unwrapped.agent
    if agent.control_mode != base_mode:
        agent.set_control_mode(base_mode)
    agent.controller.reset()


def valid_handoff(
    config: TaskConfig, world: World, seed: int, extraction: Extraction | None = None, planner: Planner | None = None
) -> HandoffSnapshot | None:
    """Run the prefix on ``seed`` (retrying invalid handoffs); the settled snapshot, or None if no try was valid.

    ``extraction``: the task's forward operator, read from its demos when not given (a pool reads it once).
    """
    extraction = extraction or forward_operator(config)
    target = target_for(config, extraction)
    # the pool's plans are bfs's: shortest, and the same whatever the hash seed (results/NOTES.md)
    prefix = run_prefix(config, world, seed, planner or BfsPlanner(), extraction, target)
    if not prefix.handoff.valid:
        return None
    settle_posture(world, config.residual.handoff_height, [obj for obj, _ in restored_placements(target)])
    return snapshot(world, prefix.target)


def post_forward_state(
    config: TaskConfig, world: World, seed: int, extraction: Extraction | None = None
) -> HandoffSnapshot:
    """The scene right after the forward skill on ``seed``, no plan: a start of the rl_only baseline."""
    target = target_for(config, extraction or forward_operator(config))
    start = world.reset(seed)
    primitives = Primitives(world)
    run_forward(primitives, config)
    primitives.upright()
    return snapshot(world, episode_target(target, start, config.predicates))


# How a pool's snapshot is made from (config, world, seed, extraction); by name, so that a worker process
# can be told.
MAKERS: dict[str, Callable[[TaskConfig, World, int, Extraction], HandoffSnapshot | None]] = {
    "handoff": valid_handoff,
    "post_forward": post_forward_state,
}

_worker: dict[str, Any] = {}  # a pool worker process's config, world, operator and maker, set once when it starts


def _start_worker(config: TaskConfig, kind: str) -> None:
    from invman.runtime.workers import start_worker

    start_worker()
    _worker.update(config=config, world=World(config), extraction=forward_operator(config), make=MAKERS[kind])


def _worker_snapshot(seed: int) -> HandoffSnapshot | None:
    return _worker["make"](_worker["config"], _worker["world"], seed, _worker["extraction"])


def make_pool(
    config: TaskConfig, kind: str, seeds: Iterable[int], workers: int = 1, progress: bool = True
) -> list[HandoffSnapshot]:
    """The snapshots of ``kind`` for ``seeds``, in seed order, made in worlds of their own.

    Never in the caller's world: restores depend on what a scene simulated before (results/NOTES.md),
    so a world that trains or validates on the pool starts fresh whether the pool was made now or read
    from a cache, and a cached pool gives the run a fresh one would. Each seed starts in a fresh scene
    (``World.reset``), so the snapshots do not depend on how the seeds are spread over ``workers``
    processes.
    """
    if kind not in MAKERS:
        raise ConfigError(f"unknown kind of pool {kind!r}; kinds are {sorted(MAKERS)}")
    seeds = list(seeds)
    with tqdm(total=len(seeds), desc=f"{kind.replace('_', '-')} pool", disable=not progress) as bar:
        if workers <= 1 or len(seeds) <= 1:
            snaps = _made_here(config, kind, seeds, bar.update)
        else:
            snaps = _made_by_workers(config, kind, seeds, min(workers, len(seeds)), bar.update)
    return [snap for snap in snaps if snap is not None]


def _made_here(
    config: TaskConfig, kind: str, seeds: list[int], done: Callable[[], Any]
) -> list[HandoffSnapshot | None]:
    make, extraction = MAKERS[kind], forward_operator(config)
    world = World(config)
    try:
        snaps = []
        for seed in seeds:
            snaps.append(make(config, world, seed, extraction))
            done()
        return snaps
    finally:
        world.close()


def _made_by_workers(
    config: TaskConfig, kind: str, seeds: list[int], workers: int, done: Callable[[], Any]
) -> list[HandoffSnapshot | None]:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # spawn: a fork would copy this process's simulator and tensor threads into the workers
    pool = ProcessPoolExecutor(workers, multiprocessing.get_context("spawn"), _start_worker, (config, kind))
    try:
        futures = [pool.submit(_worker_snapshot, seed) for seed in seeds]
        for future in futures:
            future.add_done_callback(lambda _: done())
        return [future.result() for future in futures]
    finally:
        pool.shutdown(cancel_futures=True)  # on Ctrl-C or a worker's error, the seeds not started are dropped


def cache_key(config: TaskConfig, kind: str) -> dict[str, Any]:
    """What a snapshot pool depends on: the task, the kind of start, the seeds and the settings that shape it."""
    return {
        "task": config.name,
        "directory": str(config.directory),
        "kind": kind,
        "seeds": [TRAIN_SEED_BASE, config.residual.handoff_pool],
        "handoff_height": config.residual.handoff_height,
        # settle_posture's rule, named: a pool made under an earlier rule is remade, not reused
        "posture": "pitched for the perturbed reach beyond tilt_from_x",
        "handoff": [config.handoff.theta, list(config.handoff.check), config.handoff.max_retries],
        "predicates": {k: dict(v) for k, v in config.predicate_config.items()},
        "primitives": repr(config.primitives),
        "forward": {
            k: asdict(v) if is_dataclass(v) and not isinstance(v, type) else dict(v) for k, v in config.forward.items()
        },
        # how a snapshot's I(o) is ground: a pool made before it waived anything is remade
        "grounding": "per episode: not-a waived where a held at the start",
    }


def _cached(
    cache: Path | None, key: dict[str, Any], make: Callable[[], list[HandoffSnapshot]], read_only: bool = False
) -> list[HandoffSnapshot]:
    """Load snapshots from ``cache`` when it was made with ``key``, else make and store them (atomically).

    A cache made with other settings is remade, never reused (``read_only``: refused, the file kept:
    a pool given as an input is not replaced); an empty pool is an error, never cached.
    """
    if read_only and cache is not None and not cache.is_file():
        raise ConfigError(
            f"handoff pool {cache} does not exist; pass a training run's handoffs.pt (invman train writes one)"
        )
    if cache is not None and cache.is_file():
        stored = _stored(cache)
        found = _snapshots(cache, stored, key)
        if found:
            return found
        if read_only:
            made_for = stored.get("key", {}).get("task") if isinstance(stored, dict) else None
            raise ConfigError(
                f"handoff pool {cache} was made for task {made_for!r} or with other settings, not for "
                f"{key['task']!r} as given; pass that task's own training pool (its run's handoffs.pt)"
            )
        print(f"invman: {cache} was made with other settings or seeds; making the pool again")
    snaps = make()
    if not snaps:
        raise ConfigError(
            f"no valid handoff among training seeds {TRAIN_SEED_BASE}..{TRAIN_SEED_BASE + key['seeds'][1] - 1}: "
            "the symbolic prefix never met the [handoff] checks; see invman run --task ... --seed 1000000"
        )
    if cache is not None:
        _store(cache, key, snaps)
    return snaps


def _stored(cache: Path) -> Any:
    """What the pool file ``cache`` holds; a damaged or foreign file is refused, naming it."""
    import torch

    try:
        # weights_only: tensors, numbers, strings and containers only; a pickled object is refused,
        # never run (a pool handed to ``invman select --handoffs`` may come from anyone)
        return torch.load(cache, weights_only=True)
    except Exception as exc:  # torch raises unpickling, zip and EOF errors on a damaged or foreign file
        raise ConfigError(
            f"handoff cache {cache} is damaged or holds objects other than tensors, numbers and strings "
            f"({type(exc).__name__}); delete it to remake it"
        ) from exc


def _snapshots(cache: Path, stored: Any, key: dict[str, Any]) -> list[HandoffSnapshot] | None:
    """The snapshots of a pool file's contents where it was made with ``key``, else None."""
    if isinstance(stored, dict) and stored.get("key") == key and stored.get("snapshots"):
        return [_from_stored(cache, item) for item in stored["snapshots"]]
    return None


def _store(cache: Path, key: dict[str, Any], snaps: list[HandoffSnapshot]) -> None:
    import torch

    stored = {"key": key, "snapshots": [_to_stored(snap) for snap in snaps]}
    write_bytes_via(cache, lambda tmp: torch.save(stored, tmp))


def _to_stored(snap: HandoffSnapshot) -> dict[str, Any]:
    """A snapshot as what ``torch.load(weights_only=True)`` reads: tensors, numbers, strings, containers."""
    return {
        "seed": snap.seed,
        "state": snap.state,
        "pose_positions": {name: [float(v) for v in xyz] for name, xyz in snap.pose_positions.items()},
        "waived": [str(literal) for literal in snap.waived],
        **({"pose_yaws": {name: float(yaw) for name, yaw in snap.pose_yaws.items()}} if snap.pose_yaws else {}),
    }


def _from_stored(cache: Path, item: Any) -> HandoffSnapshot:
    try:
        return HandoffSnapshot(
            int(item["seed"]),
            dict(item["state"]),
            {str(name): (float(x), float(y), float(z)) for name, (x, y, z) in item["pose_positions"].items()},
            tuple(Literal.parse(text) for text in item["waived"]),
            {str(name): float(yaw) for name, yaw in item.get("pose_yaws", {}).items()},
        )
    except (KeyError, TypeError, ValueError, AttributeError, InvmanError) as exc:
        raise ConfigError(
            f"handoff cache {cache} holds a snapshot of another shape ({exc}); delete it to remake it"
        ) from exc


def _training_seeds(config: TaskConfig) -> range:
    return range(TRAIN_SEED_BASE, TRAIN_SEED_BASE + config.residual.handoff_pool)


def pool_cache(config: TaskConfig, kind: str = "handoff") -> Path:
    """Where a task's training pool is kept between calls: the user's cache, keyed by what the pool depends on."""
    digest = hashlib.sha256(json.dumps(cache_key(config, kind), sort_keys=True).encode()).hexdigest()[:12]
    return cache_dir() / f"{config.name}-{kind}-{digest}.pt"


def training_pool(
    config: TaskConfig, kind: str, cache: Path | None, progress: bool = True, workers: int = 1
) -> list[HandoffSnapshot]:
    """The training starts of ``kind`` (seeds from TRAIN_SEED_BASE), cached in ``cache`` when given
    (``make_pool``): ``handoff`` the valid handoffs, ``post_forward`` the rl_only baseline's starts.

    The seeds are fixed, so a pool is a function of its key: where ``cache`` lacks it, one made before
    with the same key (by another run, or for ``gymnasium.make``) is taken from the user's cache
    (``pool_cache``) instead of made again (StackPyramid's takes minutes), and one made here is kept
    there as well. ``cache`` None: made, kept nowhere."""
    key = cache_key(config, kind)
    shared = pool_cache(config, kind)
    if cache is None or shared == cache:  # kept nowhere, or the shared file is the cache itself
        return _cached(cache, key, lambda: make_pool(config, kind, _training_seeds(config), workers, progress))

    def made() -> list[HandoffSnapshot]:
        kept = _kept(shared, key)
        if kept:
            return kept
        snaps = make_pool(config, kind, _training_seeds(config), workers, progress)
        if snaps:
            shared.parent.mkdir(parents=True, exist_ok=True)
            _store(shared, key, snaps)
        return snaps

    return _cached(cache, key, made)


def _kept(path: Path, key: dict[str, Any]) -> list[HandoffSnapshot] | None:
    """The pool in invman's own cache file ``path`` where it was made with ``key``; None where it is
    absent, damaged or of other settings (it is remade then: the user's cache is no input)."""
    if not path.is_file():
        return None
    try:
        return _snapshots(path, _stored(path), key)
    except ConfigError:
        return None


def training_handoffs(config: TaskConfig, cache: Path | None, progress: bool = True) -> list[HandoffSnapshot]:
    """The training pool of valid handoffs read from ``cache``, an input (refused, not remade, when it
    was made for another task or other settings); made in the caller's process when ``cache`` is None."""
    key = cache_key(config, "handoff")
    return _cached(
        cache, key, lambda: make_pool(config, "handoff", _training_seeds(config), 1, progress), cache is not None
    )


def perturb(world: World, obj_actor: str, offset_xy: np.ndarray, turn: float = 0.0) -> None:
    """Displace an object by ``offset_xy`` on the table, turn it by ``turn`` (rad) about world z, and
    zero its velocities."""
    import torch

    actor = getattr(world.unwrapped, obj_actor)
    pose = actor.pose
    p = pose.p.clone()
    p[..., 0] += float(offset_xy[0])
    p[..., 1] += float(offset_xy[1])
    from mani_skill.utils.structs.pose import Pose

    q = pose.q
    if turn:
        w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
        c, s = float(np.cos(turn / 2)), float(np.sin(turn / 2))  # (c, 0, 0, s) * q: a turn about world z
        q = torch.stack([c * w - s * z, c * x - s * y, c * y + s * x, c * z + s * w], dim=-1)
    actor.set_pose(Pose.create_from_pq(p, q))
    actor.set_linear_velocity(torch.zeros_like(p))
    actor.set_angular_velocity(torch.zeros_like(p))
