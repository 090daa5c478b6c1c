"""A training's periodic evaluation: in the learner's process, or in a process of its own beside it.

A training alone steps its simulator and its gradient steps in turn on one core (a second tensor
thread saves little: results/NOTES.md), and every ``eval_every`` steps it stops for ``eval_episodes``
deterministic episodes: at the shipped settings 1 000 env steps every 2 500 it learns from. Where the training
may use two or more cores, those episodes run in a spawned worker on another one while the learner
goes on (``WorkerEvaluator``); with one core they run where the learner is (``LocalEvaluator``).

The episodes are the same either way: both evaluators make their world the same way and run the
same start-up check in it (``prepared_env``: a restored snapshot runs on differently after other
episodes, so the worlds share their history), and the worker evaluates the policy file saved at the
evaluation's step, whose deterministic actions are the live model's (a ``sim`` test compares the
curves). Results come back in the order the evaluations were asked for.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

import numpy as np

from invman.errors import ConfigError, PolicyError
from invman.residual.base_controller import left_to_the_residual
from invman.residual.env import ResidualEnv
from invman.residual.handoffs import HandoffSnapshot
from invman.residual.make import residual_env
from invman.residual.policy import acting, evaluate_policy_on, load_policy
from invman.symbolic.inverse import InverseTarget
from invman.tasks.config import TaskConfig

EVAL_SEED = 7_777  # fixed offsets and handoffs of the periodic evaluation


def prepared_env(
    config: TaskConfig, handoffs: list[HandoffSnapshot], reward: str, target: InverseTarget
) -> tuple[ResidualEnv, dict[str, int]]:
    """The periodic evaluation's env in a world of its own, and the literals no base restores (with the
    handoffs at which each is active); a ConfigError where nothing at all is left to learn."""
    env = residual_env(config, handoffs, reward, target).residual_env
    try:
        _check_something_is_active(env)
        return env, left_to_the_residual(config.residual.base, env)
    except BaseException:
        env.world.close()
        raise


def _check_something_is_active(env: ResidualEnv) -> None:
    """Refuse a problem with nothing to learn: no literal of I(o) active at any handoff, even perturbed
    to the corner of the perturbation's square (the reward is then 0 wherever the fences hold)."""
    radius = env.settings.perturbation
    for index in range(len(env.handoffs)):
        env.reset(options={"handoff": index, "offset": np.full(2 * len(env.objects), radius)})
        if env.active_mask.any():
            return
    raise ConfigError(
        f"nothing is left to the residual: with perturbation {radius} no literal of I(o) is active at any of "
        f"the {len(env.handoffs)} handoffs; widen [residual] perturbation beyond the at_pose tolerance"
    )


class Evaluator(Protocol):
    """Evaluates a training's policy at a step; results come back in the order they were asked for."""

    @property
    def left(self) -> dict[str, int]:
        """prepared_env's literals no base restores, with the handoffs at which each is active."""
        ...

    def submit(self, steps: int, model: Any, file: Path) -> bool:
        """Evaluate ``model`` (or, with ``model`` None, the policy in ``file``) as it is at ``steps``;
        True where it saved the model to ``file`` to do so."""
        ...

    def results(self, wait: bool) -> list[tuple[int, dict[str, float]]]:
        """The (steps, result) of the evaluations finished so far, oldest first; ``wait``: all of them."""
        ...

    def close(self) -> None: ...


class LocalEvaluator:
    """The episodes in the learner's process, at once."""

    def __init__(self, config: TaskConfig, handoffs: list[HandoffSnapshot], reward: str, target: InverseTarget) -> None:
        self.config, self.target = config, target
        self.env, self.left = prepared_env(config, handoffs, reward, target)
        self._done: list[tuple[int, dict[str, float]]] = []

    def submit(self, steps: int, model: Any, file: Path) -> bool:
        model = model if model is not None else load_policy(file, self.config, self.target)
        episodes = self.config.residual.eval_episodes
        self._done.append((steps, evaluate_policy_on(self.env, acting(model), episodes, EVAL_SEED)))
        return False

    def results(self, wait: bool) -> list[tuple[int, dict[str, float]]]:
        done, self._done = self._done, []
        return done

    def close(self) -> None:
        self.env.world.close()


class WorkerEvaluator:
    """The episodes in a spawned process of their own, on the policy file saved at each step."""

    def __init__(self, config: TaskConfig, handoffs: list[HandoffSnapshot], reward: str, target: InverseTarget) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # spawn: a fork would copy this process's simulator and tensor threads into the worker
        self._pool = ProcessPoolExecutor(
            1, multiprocessing.get_context("spawn"), _start_worker, (config, handoffs, reward, target)
        )
        self._futures: list[tuple[int, Any]] = []
        self._ready = self._pool.submit(_worker_left)  # made while the caller makes its own env
        self._left: dict[str, int] | None = None

    @property
    def left(self) -> dict[str, int]:
        """prepared_env's literals no base restores, once the worker's world is made (its ConfigError raised here)."""
        from concurrent.futures.process import BrokenProcessPool

        if self._left is None:
            try:
                self._left = self._ready.result()
            except BrokenProcessPool as exc:
                raise PolicyError(
                    f"the periodic evaluation's worker process ended while making its world ({exc})"
                ) from exc
        return self._left

    def submit(self, steps: int, model: Any, file: Path) -> bool:
        from invman.runtime.atomic import write_bytes_via

        saved = model is not None
        if saved:
            write_bytes_via(file, lambda tmp: model.save(tmp))
        self._futures.append((steps, self._pool.submit(_worker_evaluate, str(file))))
        return saved

    def results(self, wait: bool) -> list[tuple[int, dict[str, float]]]:
        from concurrent.futures.process import BrokenProcessPool

        done = []
        while self._futures and (wait or self._futures[0][1].done()):
            steps, future = self._futures[0]
            try:
                result = future.result()
            except BrokenProcessPool as exc:
                raise PolicyError(
                    f"the periodic evaluation's worker process ended before evaluating step {steps} ({exc}); the "
                    "run's last checkpoint resumes with --resume"
                ) from exc
            self._futures.pop(0)
            done.append((steps, result))
        return done

    def close(self) -> None:
        """End the worker at once, busy or not: it writes nothing, and a worker let go in its own time
        takes seconds to close its simulator (a Ctrl-C's exit must not wait for that). A run stopped
        while an evaluation was under way names it in its checkpoint and asks for it again when resumed."""
        # ProcessPoolExecutor has no public way to end its workers before Python 3.14
        for process in list((getattr(self._pool, "_processes", None) or {}).values()):
            process.terminate()
            process.join()
        self._pool.shutdown(cancel_futures=True)


_worker: dict[str, Any] = {}  # the worker process's config, target, env and its start-up check's result


def _start_worker(config: TaskConfig, handoffs: list[HandoffSnapshot], reward: str, target: InverseTarget) -> None:
    from invman.runtime.workers import start_worker

    start_worker()  # one thread: the learner has the other cores
    try:
        env, left = prepared_env(config, handoffs, reward, target)
    except ConfigError as exc:  # said by the first task: an initializer's error only breaks the pool
        _worker.update(error=exc)
        return
    _worker.update(config=config, target=target, env=env, left=left)


def _worker_left() -> dict[str, int]:
    if "error" in _worker:
        raise _worker["error"]
    return dict(_worker["left"])


def _worker_evaluate(file: str) -> dict[str, float]:
    model = load_policy(file, _worker["config"], _worker["target"])
    episodes = _worker["config"].residual.eval_episodes
    return evaluate_policy_on(_worker["env"], acting(model), episodes, EVAL_SEED)


def evaluator(
    config: TaskConfig, handoffs: list[HandoffSnapshot], reward: str, target: InverseTarget, cores: int
) -> Evaluator:
    """A worker beside the learner where it may use ``cores`` >= 2, else the learner's own process."""
    maker = WorkerEvaluator if cores >= 2 else LocalEvaluator
    return maker(config, handoffs, reward, target)
