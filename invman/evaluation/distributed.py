"""Held-out episodes spread over Ray workers, each holding a simulator of its own.

Ray is optional (``pip install 'invman[distributed]'``): it is imported only when ``--workers`` is
above 1 or ``--address`` names a cluster. Each worker is a Ray actor that loads the task and the
policy itself and keeps one ManiSkill CPU scene for all its episodes; only seeds go out and plain
episode results come back, so no simulator state crosses a process boundary. Episodes are
independent (a fresh physics scene each, ``World.reset``), so the results equal a serial run's,
wall times aside. One progress bar counts the episodes of all workers.
"""

from __future__ import annotations

import os
import signal
import socket
import threading
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from invman.errors import InvmanError
from invman.evaluation.methods import EpisodeResult

RETRIES = 1  # a crashed worker's episode runs once more, on a fresh worker, before it is reported


class DistributedError(InvmanError):
    """Ray is missing, a cluster is unreachable, or an episode failed on its workers."""


def require_ray() -> Any:
    """The ray module, or one line saying how to install it."""
    try:
        import ray
    except ImportError:
        raise DistributedError(
            "--workers > 1 and --address need Ray: pip install 'invman[distributed]' (or pip install ray)"
        ) from None
    return ray


def _check_reachable(address: str) -> None:
    """Fail within seconds, naming the address, where no Ray head answers."""
    if address in ("auto", "local"):
        return
    target = address.removeprefix("ray://")
    host, _, port = target.rpartition(":")
    if not host or not port.isdigit():
        raise DistributedError(f"--address {address!r}: expected HOST:PORT (a Ray head, as ray start --head prints)")
    try:
        socket.create_connection((host, int(port)), timeout=3).close()
    except OSError as exc:
        raise DistributedError(f"--address {address!r}: no Ray cluster answers there ({exc.strerror or exc})") from None


def start_ray(workers: int | None, address: str | None) -> Any:
    """Connect to ``address`` or start a local Ray with ``workers`` CPUs; return the module."""
    ray = require_ray()
    if ray.is_initialized():
        return ray
    # ray.init makes SIGTERM a sys.exit in the driver; invman's handler (invman.runtime.interrupt) is put back,
    # so that SIGTERM stops the running jobs as Ctrl-C does: trainings save a checkpoint, the exit is 130
    on_sigterm = signal.getsignal(signal.SIGTERM) if threading.current_thread() is threading.main_thread() else None
    try:
        _init(ray, workers, address)
    finally:
        if on_sigterm is not None:
            signal.signal(signal.SIGTERM, on_sigterm)
    return ray


def _init(ray: Any, workers: int | None, address: str | None) -> None:
    if address:
        _check_reachable(address)
        ray.init(address=address, log_to_driver=False)
    else:
        # Ray nices its workers to 15; a local sweep is the job itself, and at 15 it would crawl beside
        # any other process the user starts (the trainings and evaluations are the workers)
        ray.init(
            num_cpus=workers or os.cpu_count(),
            include_dashboard=False,
            log_to_driver=False,
            _system_config={"worker_niceness": 0},
        )


def _worker_class(ray: Any) -> Any:
    @ray.remote(num_cpus=1)
    class EpisodeWorker:
        """One simulator, the task, its I(o) and the policy, kept for every episode sent here."""

        def __init__(
            self,
            task: str,
            domains: Sequence[str],
            overlay: Mapping[str, Any],
            method: str,
            policy: str | None,
            planner: str,
        ) -> None:
            import torch

            from invman.evaluation.methods import Evaluation, get_method
            from invman.pipeline import forward_operator, target_for
            from invman.planners.registry import get_planner
            from invman.residual.policy import acting, load_policy
            from invman.sim.world import World
            from invman.tasks.config import load_task

            torch.set_num_threads(1)
            config = load_task(task, domains=domains, overlay=overlay)
            extraction = forward_operator(config)
            target = target_for(config, extraction)
            act = acting(load_policy(policy, config, target)) if policy else None
            self.method = get_method(method)
            # the planner crosses to the worker by name, looked up once here, at the worker's edge
            self.run_state = Evaluation(config, World(config), extraction, target, get_planner(planner), act)

        def episode(self, seed: int) -> dict[str, Any]:
            from invman.evaluation.methods import run_episode

            return run_episode(self.method, self.run_state, seed).__dict__

    return EpisodeWorker


def evaluate_distributed(
    task: str,
    method: str,
    seeds: Sequence[int],
    policy: str | None,
    planner: str,
    workers: int | None,
    address: str | None = None,
    domains: Sequence[str] = (),
    overlay: Mapping[str, Any] | None = None,
    progress: bool = True,
    on_episode: Callable[[EpisodeResult], None] | None = None,
) -> list[EpisodeResult]:
    """Run ``method`` on every seed across Ray workers; results in seed order."""
    from tqdm import tqdm

    ray = start_ray(workers, address)
    count = workers or int(ray.cluster_resources().get("CPU", 1))
    count = max(1, min(count, len(seeds)))
    worker_class = _worker_class(ray)
    arguments = (task, list(domains), dict(overlay or {}), method, str(policy) if policy else None, planner)
    pool = [worker_class.remote(*arguments) for _ in range(count)]
    pending: dict[Any, tuple[int, int, int]] = {}  # ref -> (seed index, worker index, tries)
    queue = list(range(len(seeds)))
    results: dict[int, EpisodeResult] = {}
    bar = tqdm(total=len(seeds), desc=f"eval {method} ({count} workers)", disable=not progress)

    def submit(index: int, worker: int, tries: int) -> None:
        pending[pool[worker].episode.remote(seeds[index])] = (index, worker, tries)

    try:
        for worker in range(count):
            if queue:
                submit(queue.pop(0), worker, 0)
        while pending:
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            index, worker, tries = pending.pop(ref)
            try:
                result = EpisodeResult(**ray.get(ref))
            except ray.exceptions.RayError as exc:
                if isinstance(exc, ray.exceptions.RayTaskError) and isinstance(exc.cause, InvmanError):
                    raise exc.cause from None  # bad input found in the worker: the user's to fix
                if tries >= RETRIES:
                    raise DistributedError(
                        f"episode seed {seeds[index]} failed on {tries + 1} workers ({type(exc).__name__}: "
                        f"{str(exc).splitlines()[0][:200]}); no output written"
                    ) from None
                pool[worker] = worker_class.remote(*arguments)  # a fresh worker in the crashed one's place
                submit(index, worker, tries + 1)
                continue
            results[index] = result
            bar.update(1)
            if on_episode:
                on_episode(result)
            if queue:
                submit(queue.pop(0), worker, 0)
    finally:
        bar.close()
        for actor in pool:
            ray.kill(actor)
    return [results[i] for i in range(len(seeds))]


def policy_path(policy: str | Path | None) -> str | None:
    """A policy path the workers can open: absolute (they need not share the driver's folder)."""
    return str(Path(policy).resolve()) if policy else None
