"""Train the residual policy: handoffs, then SAC on the residual over the base, with periodic evaluation.

Run folder layout:
  handoffs.pt          the training handoff snapshots (made once; post_forward.pt for rl_only); a copy
                       in a new run folder is used as is, and trains as the run that made it would
  checkpoint/          model.zip + replay_buffer.npz + state.json (``checkpoint.py``; nothing pickled)
  tb/                  TensorBoard logs
  curve.json           periodic evaluation: steps, success rate, mean distance
  best/                the policy of the best periodic evaluation so far (``best/policy-<steps>.zip``)
  policy.zip           the run's policy: the best periodic policy or the last, whichever ranks first
                       on ``choice_episodes`` validation episodes (no replay buffer)
  policy_last.zip      the policy at the last step
  train.json           summary: settings, overlay, steps, wall time, first steps reaching 90 % / 98 %,
                       the chosen evaluation point and the validation that chose it
The run keeps its best periodic policy beside its last because SAC alone can fall from 95 % to 75 %
in its last 10 000 steps; 20 periodic episodes alone do not tell a 97 % policy from a 100 % one, so
the two are judged on more episodes at the end (results/NOTES.md). The periodic and validation
episodes are training handoffs with their own offsets: the held-out seeds play no part in the choice.
``train`` returns the summary and the curve; figures are drawn by whoever reports them.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import sys
import time
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from invman.errors import ConfigError, PolicyError
from invman.pipeline import forward_operator, target_for
from invman.residual.base_controller import ResidualActions, base_controller
from invman.residual.checkpoint import (
    checkpoint_state,
    has_checkpoint,
    load_checkpoint_model,
    resume,
    save_checkpoint,
)
from invman.residual.handoffs import HandoffSnapshot, training_pool
from invman.residual.make import residual_env
from invman.residual.periodic import Evaluator, evaluator
from invman.residual.reward import REWARDS, reward_variant
from invman.residual.selection import rank_key, validate_on
from invman.runtime.atomic import check_folder, run_lock, write_bytes_via, write_json
from invman.tasks.config import TaskConfig
from invman.tasks.settings import ResidualSettings

RECENT_EPISODES = 50  # training episodes the progress line averages over


def sac_arguments(settings: ResidualSettings) -> dict[str, Any]:
    """SAC's keyword arguments: task.toml's ``[residual.sac]``, the first gradient step no earlier than
    the end of the first episode where goals are relabelled (HER samples whole episodes only)."""
    arguments = settings.sac.sb3_kwargs()
    if settings.relabel_goals > 0:
        arguments["learning_starts"] = max(arguments["learning_starts"], settings.episode_steps)
    return arguments


def replay_buffer(relabel_goals: int) -> dict[str, Any]:
    """SAC's replay-buffer arguments: hindsight relabelling with ``relabel_goals`` future goals, or none."""
    if relabel_goals == 0:
        return {}  # ResidualSAC's own buffer
    from invman.residual.her import StoredInfoHerReplayBuffer

    return {
        "replay_buffer_class": StoredInfoHerReplayBuffer,
        "replay_buffer_kwargs": {
            "n_sampled_goal": relabel_goals,
            "goal_selection_strategy": "future",
            "copy_info_dict": True,  # the reward of a relabelled goal needs the stored margins
        },
    }


def build_model(settings: ResidualSettings, env: ResidualActions, seed: int, tensorboard: str | Path | None) -> Any:
    """A fresh learner acting on the residual over ``settings.base`` in ``env`` (``make.residual_env``),
    logging to ``tensorboard`` (a folder; None: no logs)."""
    from invman.residual.learner import ResidualSAC

    return ResidualSAC(
        "MultiInputPolicy",
        env,
        seed=seed,
        device="cpu",
        tensorboard_log=None if tensorboard is None else str(tensorboard),
        verbose=0,
        base=settings.base,
        residual_scale=settings.residual_scale,
        gripper=settings.gripper,
        initial_std=settings.initial_std,
        critic_warmup=settings.critic_warmup,
        residual_penalty=settings.residual_penalty,
        task=env.residual_env.config.name,
        reward=env.residual_env.reward_name,
        settings_digest=env.residual_env.config.settings_digest,
        **sac_arguments(settings),
        **replay_buffer(settings.relabel_goals),
    )


def load_model(settings: ResidualSettings, acting_env: ResidualActions, folder: Path) -> Any:
    """The learner saved in checkpoint ``folder``, with its replay buffer."""
    from invman.residual.learner import ResidualSAC

    # its task and reward were checked against the call's before the pool (``_check_resumable``)
    model = load_checkpoint_model(ResidualSAC, folder, acting_env, _learner_objects(settings, acting_env))
    acts = (model.base, model.residual_scale, model.gripper)
    if acts != (settings.base, settings.residual_scale, settings.gripper):
        raise PolicyError(
            f"--resume: the checkpoint in {folder} acts over base {model.base!r} with residual_scale "
            f"{model.residual_scale} and gripper {model.gripper!r}, the settings give {settings.base!r}, "
            f"{settings.residual_scale} and {settings.gripper!r}; resume with the settings it was started with"
        )
    return model


def _learner_objects(settings: ResidualSettings, env: ResidualActions) -> dict[str, Any]:
    """What a resumed learner takes of its own instead of its file's pickled entries."""
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
    from stable_baselines3.sac.policies import MultiInputPolicy

    return {
        "policy_class": MultiInputPolicy,
        "observation_space": env.observation_space,
        "action_space": env.action_space,
        "train_freq": TrainFreq(settings.sac.train_freq, TrainFrequencyUnit.STEP),
        **replay_buffer(settings.relabel_goals),
    }


class TrainingLoop(BaseCallback):
    """Periodic evaluation, checkpoints and the progress bar, once per step."""

    def __init__(self, run: TrainingRun) -> None:
        super().__init__()
        self.run = run

    def _on_training_start(self) -> None:
        self.run.open_bar()
        if not self.run.state["curve"]:
            self.run.evaluate(self.model, 0)  # the base with the residual at 0, before any RL

    def _on_step(self) -> bool:
        self.run.after_step(self.model, int(self.num_timesteps), self.locals)
        return True

    def _on_training_end(self) -> None:
        self.run.close_bar()


class TrainingRun:
    """One training run's mutable state: the envs, the step count, the curve, the progress bar."""

    def __init__(
        self,
        config: TaskConfig,
        acting_env: ResidualActions,
        evaluations: Evaluator,
        out_dir: Path,
        total: int,
        progress: bool,
        cores: int = 1,
    ) -> None:
        self.config = config
        self.settings = config.residual
        self.acting_env = acting_env  # what SAC acts in: the residual over the base
        self.env = acting_env.residual_env
        self.evaluations = evaluations
        self.out_dir = out_dir
        self.cores = cores
        self.checkpoint = out_dir / "checkpoint"
        self.total = total
        self.progress = progress
        # steps: env steps so far; warmup_end: steps and wall time when the actor began to train
        self.state: dict[str, Any] = {
            "steps": 0,
            "curve": [],
            "wall_s": 0.0,
            "warmup_end": None,
            "evaluation_s": 0.0,
        }
        self.recent: list[tuple[bool, float]] = []  # the last training episodes: success, final distance
        # the curve points asked of the evaluator and not yet returned, with what was known at their step
        self.asked: dict[int, dict[str, Any]] = {}
        self.started = time.monotonic()
        self.bar: Any = None

    def restart_clock(self) -> None:
        """Count wall time from now, on top of what an earlier (resumed) part of the run took."""
        self.started = time.monotonic() - float(self.state["wall_s"])

    def open_bar(self) -> None:
        """Show progress over the whole budget."""
        from tqdm import tqdm

        self.bar = tqdm(
            total=self.total,
            initial=int(self.state["steps"]),
            desc=f"train {self.env.reward_name}",
            disable=not self.progress,
        )

    def close_bar(self) -> None:
        """Close the progress bar."""
        if self.bar is not None:
            self.bar.close()

    def evaluate(self, model: Any, done: int) -> None:
        """Ask for one point of the learning curve: the policy now on the fixed evaluation episodes (here,
        or beside the learner: ``periodic``), beside the recent training episodes; record what is back."""
        started = time.monotonic()
        recent = self.recent
        self.asked[done] = {
            "steps": done,
            "wall_s": round(time.monotonic() - self.started, 1),
            "train_success": float(np.mean([r[0] for r in recent])) if recent else None,
            "train_distance_mm": float(np.mean([r[1] for r in recent])) if recent else None,
            "saved": self.evaluations.submit(done, model, self.best_file(done)),
        }
        self._count_evaluation(started)
        self.record(model, wait=False)

    def record(self, model: Any, wait: bool) -> None:
        """Add the evaluations that are back to the curve (``wait``: all that were asked for)."""
        if not self.asked:
            return
        started = time.monotonic()
        for steps, result in self.evaluations.results(wait):
            asked = self.asked.pop(steps)
            point = {
                "steps": asked["steps"],
                "wall_s": asked["wall_s"],
                **result,
                "train_success": asked["train_success"],
                "train_distance_mm": asked["train_distance_mm"],
            }
            self._add_point(model, point, asked["saved"])
        self._count_evaluation(started)

    def _count_evaluation(self, started: float) -> None:
        """The learner's time spent on the periodic evaluation: the episodes, or asking and waiting for them."""
        self.state["evaluation_s"] = self.state.get("evaluation_s", 0.0) + time.monotonic() - started

    def _add_point(self, model: Any, point: dict[str, Any], saved: bool) -> None:
        self.state["curve"].append(point)
        model.logger.record("eval/success", point["success"])
        model.logger.record("eval/distance_mm", point["distance_mm"])
        objects = point.get("by_object", {})
        for obj, numbers in objects.items():
            model.logger.record(f"eval/{obj}_distance_mm", numbers["distance_mm"])
            model.logger.record(f"eval/{obj}_restored", numbers["restored"])
        if self.bar is not None:
            each = {obj: f"{numbers['distance_mm']:.1f}" for obj, numbers in objects.items()}
            self.bar.set_postfix(success=f"{point['success']:.2f}", mm=f"{point['distance_mm']:.1f}", **each)
        write_json(self.out_dir / "curve.json", self.state["curve"])
        best = self.state.get("best")
        if best is None or rank_key(point) <= rank_key(best):  # a tie goes to the later, longer trained policy
            if saved:  # the evaluator saved it to evaluate it
                self.state["best"] = point
            else:
                self.keep_best(model, point)
        elif saved:
            self.best_file(point["steps"]).unlink(missing_ok=True)

    def best_file(self, steps: int) -> Path:
        """Where the policy of the periodic evaluation at ``steps`` is kept."""
        return self.out_dir / "best" / f"policy-{steps}.zip"

    def keep_best(self, model: Any, point: dict[str, Any]) -> None:
        """Save ``model`` as the best policy so far, evaluated at ``point``.

        Each best gets its own file: the state that names it reaches disk only with the next
        checkpoint, and a resumed run must find the file its checkpoint names (``save`` prunes)."""
        write_bytes_via(self.best_file(point["steps"]), lambda tmp: model.save(tmp))
        self.state["best"] = point

    def after_step(self, model: Any, done: int, step_locals: Mapping[str, Any]) -> None:
        """Bookkeeping after each env step of the learner."""
        for info, finished in zip(step_locals.get("infos", []), step_locals.get("dones", []), strict=False):
            if finished:
                self.recent.append((bool(info.get("success")), float(info.get("distance_mm", 0.0))))
                del self.recent[:-RECENT_EPISODES]
        if self.state.get("warmup_end") is None and model._n_updates >= self.settings.critic_warmup:
            self.state["warmup_end"] = {"steps": done, "wall_s": round(time.monotonic() - self.started, 1)}
        if self.bar is not None:
            self.bar.update(1)
        if done % self.settings.eval_every == 0 or done == self.total:
            self.evaluate(model, done)
        else:
            self.record(model, wait=False)
        if done % self.settings.checkpoint_every == 0:
            self.save(model, done)

    def save(self, model: Any, done: int) -> None:
        """Checkpoint the run at ``done`` env steps; the evaluations still under way are named, to be
        asked again of the policy files they were saved to when the run resumes."""
        self.state.update(steps=done, wall_s=time.monotonic() - self.started)
        self.state["asked"] = [dict(point) for point in self.asked.values()]
        save_checkpoint(model, self.checkpoint, self.state)
        self._prune_best()

    def _prune_best(self) -> None:
        """Delete the best policies neither checkpoint names: bests come in step order, so every file
        older than the previous checkpoint's best is named by neither."""
        previous = checkpoint_state(self.checkpoint.with_name(self.checkpoint.name + ".prev"))
        oldest = ((previous or {}).get("best") or {}).get("steps")
        if oldest is None:
            return
        for path in (self.out_dir / "best").glob("policy-*.zip"):
            steps = path.stem.removeprefix("policy-")
            if steps.isdigit() and int(steps) < oldest:
                path.unlink(missing_ok=True)

    def resume_best(self, model: Any) -> None:
        """A resumed run's best policy: its checkpoint's, or, for a run older than the choice, the
        checkpoint's own policy where the last curve point evaluated it (else the next point decides)."""
        best = self.state.get("best")
        if best is not None:
            if not self.best_file(best["steps"]).is_file():
                raise PolicyError(
                    f"--resume: the checkpoint names {self.best_file(best['steps'])}, which is missing; "
                    "restore it, or train into another --out"
                )
            return
        curve = self.state["curve"]
        if curve and curve[-1]["steps"] == int(self.state["steps"]):
            self.keep_best(model, curve[-1])

    def ask_again(self) -> None:
        """A resumed run's evaluations that were under way at its checkpoint, asked again of their files."""
        for point in self.state.pop("asked", []):
            file = self.best_file(point["steps"])
            if not file.is_file():
                print(f"invman train: --resume: {file} is missing; its periodic evaluation is skipped", file=sys.stderr)
                continue
            self.asked[point["steps"]] = point
            self.evaluations.submit(point["steps"], None, file)


def acting_threads(cores: int) -> int:
    """The learner's tensor threads in a training on ``cores``: from two cores on, the periodic
    evaluation's worker has one of its own (``periodic.evaluator``) and the learner takes the others."""
    return max(1, cores - 1)


def learner_threads() -> int:
    """The cores a training alone takes: ``OMP_NUM_THREADS`` where set, else every core this process may use.

    The simulator and the gradient steps take turns on one thread; with two or more cores the
    periodic evaluation runs in a worker on one of them (``periodic``) and the gradient steps have
    the others. Two trainings started by hand side by side want ``OMP_NUM_THREADS=1`` each.
    """
    configured = os.environ.get("OMP_NUM_THREADS", "")
    if configured.isdigit() and int(configured) > 0:
        return int(configured)
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _check_arguments(config: TaskConfig, steps: int, reward: str) -> None:
    if reward_variant(reward) not in REWARDS:
        raise ConfigError(f"unknown reward {reward!r}; valid are {sorted(REWARDS)}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
        raise ConfigError(f"--steps must be a whole number > 0, got {steps!r}")
    base_controller(config.residual.base)  # an unknown name fails before any simulation


def settings_notices(settings: ResidualSettings) -> list[str]:
    """What ``invman train`` says at its start about settings that train something other than they seem."""
    notices = []
    if base_controller(settings.base) is None and settings.residual_penalty > 0:
        # with no base the residual is the whole action, and its 0 is no base's action but the arm held
        # still with the gripper half closed (pd_ee_delta_pos maps 0 to the middle of the fingers' range)
        notices.append(
            f"residual_penalty {settings.residual_penalty} pulls the whole action toward 0 (arm still, gripper "
            f"half closed) under base {settings.base!r}; --set residual_penalty=0 trains SAC from the reward alone"
        )
    return notices


def _first_reaching(curve: list[dict[str, Any]], level: float) -> int | None:
    return next((c["steps"] for c in curve if c["success"] >= level), None)


def train(
    config: TaskConfig,
    steps: int,
    seed: int,
    out: str | Path,
    reward: str = "one_sided",
    resume_run: bool = False,
    progress: bool = True,
    prefix: bool = True,
    overlay: Mapping[str, Any] | None = None,
    threads: int | None = None,
) -> dict[str, Any]:
    """Train for ``steps`` env steps; ``prefix=False`` starts from the post-forward state (rl_only).

    ``threads``: the cores the run takes (the handoff pool's worker processes; from 2, one for the
    periodic evaluation's worker and the rest for the learner's tensor threads); None:
    ``learner_threads()``. A sweep running trainings side by side gives 1 each. Workers are spawned,
    so a script that calls ``train`` with more than one needs Python's ``if __name__ == "__main__":``.

    Returns train.json's summary, whose ``curve`` is the periodic evaluation. ``overlay`` is only
    recorded: it is already part of ``config``. A Ctrl-C (or SIGTERM, turned into one by the CLI)
    saves a checkpoint that ``resume_run`` continues from.
    """
    _check_arguments(config, steps, reward)
    reward = reward_variant(reward)
    for notice in settings_notices(config.residual):
        print(f"invman train: {notice}", file=sys.stderr)
    out_dir = check_folder(out)
    if resume_run:
        if not has_checkpoint(out_dir / "checkpoint"):
            raise PolicyError(f"--resume: no checkpoint in {out_dir}; train without --resume first")
        _check_resumable(out_dir, config.name, reward)  # before the pool, which a foreign run's would be remade over
    out_dir.mkdir(parents=True, exist_ok=True)
    with run_lock(out_dir, "invman train"):
        return _train_here(config, steps, seed, out_dir, reward, resume_run, progress, prefix, overlay, threads)


def _check_resumable(out_dir: Path, task: str, reward: str) -> None:
    """Refuse to resume a run of another task or reward, read from the checkpoint's own record."""
    from invman.residual.policy import stored_data

    for folder in ("checkpoint", "checkpoint.prev"):
        model = out_dir / folder / "model.zip"
        if model.is_file():
            data = stored_data(model)
            for what, given in (("task", task), ("reward", reward)):
                stored = data.get(what)
                if stored is not None and (reward_variant(stored) if what == "reward" else stored) != given:
                    raise PolicyError(
                        f"--resume: the run in {out_dir} trains {what} {data[what]!r}, this call gives {given!r}; "
                        f"resume it with its own {what}, or train into another --out"
                    )
            return


def _train_here(
    config: TaskConfig,
    steps: int,
    seed: int,
    out_dir: Path,
    reward: str,
    resume_run: bool,
    progress: bool,
    prefix: bool,
    overlay: Mapping[str, Any] | None,
    threads: int | None,
) -> dict[str, Any]:
    """``train``'s work, in the run folder it holds the lock of."""
    import torch

    threads = threads or learner_threads()
    torch.set_num_threads(threads)
    cache = out_dir / ("handoffs.pt" if prefix else "post_forward.pt")
    started = time.monotonic()
    kind = "handoff" if prefix else "post_forward"
    handoffs = training_pool(config, kind, cache, progress, workers=threads)  # a process per core the learner gets
    handoffs_s = time.monotonic() - started
    with contextlib.ExitStack() as envs:
        # what SAC acts in, made as gymnasium.make makes it, and the periodic evaluation's own world
        target = target_for(config, forward_operator(config))  # I(o), derived once for both envs
        # the evaluator first: a worker makes its world while this process makes the acting env
        evaluations = envs.enter_context(contextlib.closing(evaluator(config, handoffs, reward, target, threads)))
        acting_env = envs.enter_context(contextlib.closing(residual_env(config, handoffs, reward, target)))
        torch.set_num_threads(acting_threads(threads))
        for literal, count in evaluations.left.items():
            print(
                f"invman train: no base restores {literal} (base {config.residual.base!r}; active at {count} of "
                f"{len(handoffs)} handoffs): the residual alone must",
                file=sys.stderr,
            )
        run = TrainingRun(config, acting_env, evaluations, out_dir, steps, progress, threads)
        model = _start(run, seed, resume_run)
        run.state.setdefault("handoffs_s", round(handoffs_s, 1))  # a resumed run keeps the first one's
        remaining = steps - int(run.state["steps"])
        try:
            if remaining > 0:
                model.learn(
                    remaining, callback=TrainingLoop(run), reset_num_timesteps=not resume_run, tb_log_name="sac"
                )
        except KeyboardInterrupt:
            run.save(model, int(model.num_timesteps))
            raise
        return _finish(run, model, reward, seed, prefix, handoffs, overlay)


def _start(run: TrainingRun, seed: int, resume_run: bool) -> Any:
    """The learner: resumed from the newest whole checkpoint, or new."""
    settings, env = run.settings, run.acting_env
    if resume_run:
        model, found = resume(run.checkpoint, lambda folder: load_model(settings, env, folder))
        run.state = found.state
        run.resume_best(model)
        run.ask_again()
        for why in found.skipped:
            print(f"invman train: skipped a damaged checkpoint: {why}", file=sys.stderr)
        run.restart_clock()
        return model
    model = build_model(settings, env, seed, run.out_dir / "tb")
    run.restart_clock()
    return model


def _phases(state: Mapping[str, Any], done: int) -> dict[str, Any]:
    """Wall time per phase: the handoff pool, the critic's warm-up, SAC after it, the periodic evaluation."""
    wall = float(state["wall_s"])
    end = state.get("warmup_end") or {"steps": done, "wall_s": wall}
    rl_steps, rl_s = done - int(end["steps"]), wall - float(end["wall_s"])
    return {
        "handoffs_s": state.get("handoffs_s"),
        "critic_warmup": {"steps": int(end["steps"]), "wall_s": round(float(end["wall_s"]), 1)},
        "sac": {
            "steps": rl_steps,
            "wall_s": round(rl_s, 1),
            "steps_per_s": round(rl_steps / rl_s, 1) if rl_s > 0 else None,
        },
        # the learner's time on it: the episodes themselves, or with a worker asking and waiting for them
        "periodic_evaluation_s": round(float(state.get("evaluation_s", 0.0)), 1),
    }


def _finish(
    run: TrainingRun,
    model: Any,
    reward: str,
    seed: int,
    prefix: bool,
    handoffs: list[HandoffSnapshot],
    overlay: Mapping[str, Any] | None,
) -> dict[str, Any]:
    """Write the last checkpoint, policy_last.zip, policy.zip (the chosen) and train.json; return the summary."""
    done = int(model.num_timesteps)
    run.record(model, wait=True)  # the last evaluation is at ``done``
    run.save(model, done)
    last = run.out_dir / "policy_last.zip"
    write_bytes_via(last, lambda tmp: model.save(tmp))
    best = run.state["best"]  # the evaluation at ``done`` has run, so a best exists
    best_file = run.best_file(best["steps"])
    # the best first: a run stopped while the two are judged still yields a policy
    write_bytes_via(run.out_dir / "policy.zip", lambda tmp: shutil.copyfile(best_file, tmp))
    curve = run.state["curve"]
    chosen_eval, choice = best, None
    if run.settings.choice_episodes:
        choice = _choose(run, last, best_file, handoffs)
        if choice["policy"] == "policy_last.zip":
            write_bytes_via(run.out_dir / "policy.zip", lambda tmp: shutil.copyfile(last, tmp))
            chosen_eval = curve[-1]
    summary = {
        "task": run.config.name,
        "reward": reward,
        "prefix": prefix,
        "seed": seed,
        "steps": done,
        "base": run.settings.base,
        "wall_s": round(float(run.state["wall_s"]), 1),
        "phases": _phases(run.state, done),
        "first_steps_90": _first_reaching(curve, 0.9),
        "first_steps_98": _first_reaching(curve, 0.98),
        "final_eval": curve[-1] if curve else None,
        "chosen_eval": chosen_eval,
        "choice": choice,
        "residual": asdict(run.settings),
        "sac": sac_arguments(run.settings),
        "overlay": dict(overlay or {}),
        "handoffs": len(handoffs),
    }
    write_json(run.out_dir / "train.json", summary)
    return {**summary, "curve": curve}


def _choose(run: TrainingRun, last: Path, best: Path, pool: list[HandoffSnapshot]) -> dict[str, Any]:
    """The last policy and the best periodic one on the same validation episodes, better first; a tie
    goes to the last, the longer trained."""
    episodes = run.settings.choice_episodes
    if run.progress:
        print(
            f"invman train: judging the best periodic policy against the last on {episodes} validation episodes",
            file=sys.stderr,
        )
    started = time.monotonic()
    names = {str(last): "policy_last.zip", str(best): f"best/{best.name}"}
    # a stable sort: ties keep the last first; judged side by side where the run has the cores
    ranked = validate_on(run.config, [last, best], episodes, pool, workers=run.cores)
    for result in ranked:
        result["policy"] = names[result["policy"]]
    wall = round(time.monotonic() - started, 1)
    return {"episodes": episodes, "policy": ranked[0]["policy"], "ranked": ranked, "wall_s": wall}
