"""Train the residual policy: handoffs, the teacher's episodes, cloning, then RL with periodic evaluation.

Run folder layout:
  handoffs.pt          the training handoff snapshots (made once; post_forward.pt for rl_only)
  checkpoint/          model.zip + replay_buffer.pkl + demos.npz + state.json (``checkpoint.py``)
  tb/                  TensorBoard logs
  curve.json           periodic evaluation: steps, success rate, mean distance
  policy.zip           the final policy (no replay buffer)
  train.json           summary: settings, overlay, steps, wall time, first steps reaching 90 % / 98 %
``train`` returns the summary and the curve; figures are drawn by whoever reports them.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from invman.atomic import check_folder, write_bytes_via, write_json
from invman.config import ResidualSettings, TaskConfig
from invman.errors import ConfigError, PolicyError
from invman.pipeline import forward_operator, target_for
from invman.residual.checkpoint import has_checkpoint, load_demonstrations, resume, save_checkpoint
from invman.residual.env import ResidualEnv
from invman.residual.handoffs import post_forward_states, training_handoffs
from invman.residual.policy import evaluate_policy_on
from invman.residual.reward import REWARDS
from invman.residual.teacher import restoring_action, seed_replay_buffer
from invman.sim.world import World

EVAL_SEED = 7_777  # fixed offsets and handoffs of the periodic evaluation
RECENT_EPISODES = 50  # training episodes the progress line averages over


def curriculum_radius(settings: ResidualSettings, step: int, total: int) -> float:
    """Perturbation radius at ``step``: linear from curriculum_start to the full radius, then constant."""
    fraction = min(1.0, step / max(1, int(total * settings.curriculum_fraction)))
    return float(settings.curriculum_start + fraction * (settings.perturbation - settings.curriculum_start))


def uses_teacher(settings: ResidualSettings) -> bool:
    """Whether the learner is DemoSAC (the teacher's episodes are cloned) rather than plain SAC."""
    return settings.demo_episodes > 0 and (settings.demo_bc_weight > 0 or settings.demo_pretrain_steps > 0)


def sac_arguments(settings: ResidualSettings) -> dict[str, Any]:
    """SAC's keyword arguments: task.toml's ``[residual.sac]``, no random warm-up after the teacher's episodes."""
    arguments = settings.sac.sb3_kwargs()
    if settings.demo_episodes:
        arguments["learning_starts"] = 0  # the buffer starts with the teacher's episodes
    return arguments


def replay_buffer(relabel_goals: int) -> dict[str, Any]:
    """SAC's replay-buffer arguments: hindsight relabelling with ``relabel_goals`` future goals, or none."""
    if relabel_goals == 0:
        return {}
    from invman.residual.her import StoredInfoHerReplayBuffer

    return {
        "replay_buffer_class": StoredInfoHerReplayBuffer,
        "replay_buffer_kwargs": {
            "n_sampled_goal": relabel_goals,
            "goal_selection_strategy": "future",
            "copy_info_dict": True,  # the reward of a relabelled goal needs the stored margins
        },
    }


def build_model(settings: ResidualSettings, env: ResidualEnv, seed: int, out_dir: Path) -> Any:
    """A fresh learner on ``env``: DemoSAC where the teacher is cloned, plain SAC otherwise."""
    from stable_baselines3 import SAC

    from invman.residual.learner import DemoSAC

    extra: dict[str, Any] = {}
    algorithm: Any = SAC
    if uses_teacher(settings):
        algorithm = DemoSAC
        extra = {"bc_weight": settings.demo_bc_weight, "q_weight": settings.demo_q_weight}
    return algorithm(
        "MultiInputPolicy",
        env,
        seed=seed,
        device="cpu",
        tensorboard_log=str(out_dir / "tb"),
        verbose=0,
        **sac_arguments(settings),
        **replay_buffer(settings.relabel_goals),
        **extra,
    )


def load_model(settings: ResidualSettings, env: ResidualEnv, folder: Path) -> Any:
    """The learner saved in checkpoint ``folder``, with its replay buffer and cloning pairs."""
    from stable_baselines3 import SAC

    from invman.residual.learner import DemoSAC

    algorithm: Any = DemoSAC if uses_teacher(settings) else SAC
    model = algorithm.load(folder / "model.zip", env=env, device="cpu")
    model.load_replay_buffer(folder / "replay_buffer.pkl")
    pairs = load_demonstrations(folder)
    if isinstance(model, DemoSAC) and pairs is not None:
        model.set_demonstrations(*pairs)
    return model


def seed_with_teacher(model: Any, env: ResidualEnv, seed: int) -> dict[str, Any]:
    """Put the teacher's episodes in the replay buffer; clone them (and keep them) for a DemoSAC."""
    from invman.residual.learner import DemoSAC

    settings = env.settings
    summary, observations, actions = seed_replay_buffer(model, env, settings.demo_episodes, seed)
    if isinstance(model, DemoSAC):
        model.set_demonstrations(observations, actions)
        summary["pretrain_loss"] = model.pretrain(settings.demo_pretrain_steps, settings.demo_pretrain_lr)
    return summary


class TrainingLoop(BaseCallback):
    """Curriculum, DAgger labels, periodic evaluation, checkpoints and the progress bar, once per step."""

    def __init__(self, run: TrainingRun) -> None:
        super().__init__()
        self.run = run

    def _on_training_start(self) -> None:
        self.run.open_bar()
        if self.run.state["demos"] and not self.run.state["curve"]:
            self.run.evaluate(self.model, self.run.demo_steps)  # the cloned policy, before any RL

    def _on_step(self) -> bool:
        self.run.after_step(self.model, int(self.num_timesteps), self.locals)
        return True

    def _on_training_end(self) -> None:
        self.run.close_bar()


class TrainingRun:
    """One training run's mutable state: the envs, the step count, the curve, the progress bar."""

    def __init__(
        self, config: TaskConfig, env: ResidualEnv, eval_env: ResidualEnv, out_dir: Path, total: int, progress: bool
    ) -> None:
        self.config = config
        self.settings = config.residual
        self.env = env
        self.eval_env = eval_env
        self.out_dir = out_dir
        self.checkpoint = out_dir / "checkpoint"
        self.total = total
        self.progress = progress
        # steps: env steps so far, the teacher's episodes included; the learner runs the rest
        self.state: dict[str, Any] = {"steps": 0, "demos": None, "curve": [], "wall_s": 0.0}
        self.recent: list[tuple[bool, float]] = []  # the last training episodes: success, final distance
        self.started = time.monotonic()
        self.bar: Any = None

    @property
    def demo_steps(self) -> int:
        """Env steps the teacher's episodes took."""
        return int(self.state["demos"]["steps"]) if self.state["demos"] else 0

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
        """One point of the learning curve: the policy on the fixed evaluation episodes, and recent training."""
        from invman.residual.policy import acting

        result = evaluate_policy_on(self.eval_env, acting(model), self.settings.eval_episodes, EVAL_SEED)
        recent = self.recent
        point = {
            "steps": done,
            "wall_s": round(time.monotonic() - self.started, 1),
            "radius": self.env.radius,
            **result,
            "train_success": float(np.mean([r[0] for r in recent])) if recent else None,
            "train_distance_mm": float(np.mean([r[1] for r in recent])) if recent else None,
        }
        self.state["curve"].append(point)
        model.logger.record("eval/success", result["success"])
        model.logger.record("eval/distance_mm", result["distance_mm"])
        if self.bar is not None:
            self.bar.set_postfix(success=f"{result['success']:.2f}", mm=f"{result['distance_mm']:.1f}")
        write_json(self.out_dir / "curve.json", self.state["curve"])

    def after_step(self, model: Any, learner_steps: int, step_locals: Mapping[str, Any]) -> None:
        """Bookkeeping after each env step of the learner."""
        from invman.residual.learner import DemoSAC

        done = self.demo_steps + learner_steps
        for info, finished in zip(step_locals.get("infos", []), step_locals.get("dones", []), strict=False):
            if finished:
                self.recent.append((bool(info.get("success")), float(info.get("distance_mm", 0.0))))
                del self.recent[:-RECENT_EPISODES]
        if isinstance(model, DemoSAC) and self.settings.demo_label_visited:
            # DAgger: the state the learner acts in next, with the teacher's action
            visited = step_locals["new_obs"]
            count = len(visited["observation"])
            labels = [restoring_action({k: v[i] for k, v in visited.items()}) for i in range(count)]
            model.add_demonstrations(visited, np.stack(labels))
        self.env.radius = curriculum_radius(self.settings, done, self.total)
        if self.bar is not None:
            self.bar.update(1)
        if done % self.settings.eval_every == 0 or done == self.total:
            self.evaluate(model, done)
        if done % self.settings.checkpoint_every == 0:
            self.save(model, done)

    def save(self, model: Any, done: int) -> None:
        """Checkpoint the run at ``done`` env steps."""
        self.state.update(steps=done, wall_s=time.monotonic() - self.started)
        save_checkpoint(model, self.checkpoint, self.state)


def _check_arguments(config: TaskConfig, steps: int, reward: str) -> None:
    if reward not in REWARDS:
        raise ConfigError(f"unknown reward {reward!r}; valid are {sorted(REWARDS)}")
    if isinstance(steps, bool) or not isinstance(steps, int) or steps <= 0:
        raise ConfigError(f"--steps must be a whole number > 0, got {steps!r}")
    settings = config.residual
    demo_budget = settings.demo_episodes * settings.episode_steps
    if demo_budget >= steps:
        raise ConfigError(
            f"--steps {steps} leaves nothing to learn after {demo_budget} teacher steps "
            f"({settings.demo_episodes} demo_episodes); give more steps or fewer demo_episodes"
        )


def _first_reaching(curve: list[dict[str, Any]], level: float) -> int | None:
    return next((c["steps"] for c in curve if c["success"] >= level), None)


def train(
    config: TaskConfig,
    steps: int,
    seed: int,
    out: str | Path,
    reward: str = "ours",
    resume_run: bool = False,
    progress: bool = True,
    prefix: bool = True,
    overlay: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Train for ``steps`` env steps; ``prefix=False`` starts from the post-forward state (rl_only).

    Returns train.json's summary, whose ``curve`` is the periodic evaluation. ``overlay`` is only
    recorded: it is already part of ``config``. A Ctrl-C (or SIGTERM, turned into one by the CLI)
    after the teacher's phase saves a checkpoint that ``resume_run`` continues from.
    """
    import torch

    _check_arguments(config, steps, reward)
    out_dir = check_folder(out)
    if resume_run and not has_checkpoint(out_dir / "checkpoint"):
        raise PolicyError(f"--resume: no checkpoint in {out_dir}; train without --resume first")
    out_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    world, eval_world = World(config), World(config)
    try:
        cache = out_dir / ("handoffs.pt" if prefix else "post_forward.pt")
        make_pool = training_handoffs if prefix else post_forward_states
        handoffs = make_pool(config, world, cache, progress=progress)
        target = target_for(config, forward_operator(config))
        env = ResidualEnv(config, world, handoffs, target, reward=reward, radius=config.residual.curriculum_start)
        eval_env = ResidualEnv(config, eval_world, handoffs, target, reward=reward)
        run = TrainingRun(config, env, eval_env, out_dir, steps, progress)
        model = _start(run, seed, resume_run)
        remaining = steps - int(run.state["steps"])
        try:
            if remaining > 0:
                model.learn(
                    remaining, callback=TrainingLoop(run), reset_num_timesteps=not resume_run, tb_log_name="sac"
                )
        except KeyboardInterrupt:
            run.save(model, run.demo_steps + int(model.num_timesteps))
            raise
        return _finish(run, model, reward, seed, prefix, len(handoffs), overlay)
    finally:
        world.close()
        eval_world.close()


def _start(run: TrainingRun, seed: int, resume_run: bool) -> Any:
    """The learner: resumed from the newest whole checkpoint, or new and seeded with the teacher's episodes."""
    settings, env = run.settings, run.env
    if resume_run:
        model, found = resume(run.checkpoint, lambda folder: load_model(settings, env, folder))
        run.state = found.state
        for why in found.skipped:
            print(f"invman train: skipped a damaged checkpoint: {why}", file=sys.stderr)
        run.restart_clock()
        return model
    model = build_model(settings, env, seed, run.out_dir)
    run.restart_clock()
    if settings.demo_episodes:
        try:
            run.state["demos"] = seed_with_teacher(model, env, seed)
        except KeyboardInterrupt:
            print(
                "invman train: interrupted during the teacher's episodes and cloning, before the first "
                "checkpoint: nothing to resume; train again without --resume",
                file=sys.stderr,
            )
            raise
        run.state["steps"] = run.demo_steps
        run.save(model, run.demo_steps)  # the teacher's phase is not repeated on --resume
    return model


def _finish(
    run: TrainingRun,
    model: Any,
    reward: str,
    seed: int,
    prefix: bool,
    handoffs: int,
    overlay: Mapping[str, Any] | None,
) -> dict[str, Any]:
    """Write the last checkpoint, policy.zip and train.json; return the summary."""
    done = run.demo_steps + int(model.num_timesteps)
    run.save(model, done)
    write_bytes_via(run.out_dir / "policy.zip", lambda tmp: model.save(tmp))
    curve = run.state["curve"]
    summary = {
        "task": run.config.name,
        "reward": reward,
        "prefix": prefix,
        "seed": seed,
        "steps": done,
        "demos": run.state["demos"],
        "wall_s": round(float(run.state["wall_s"]), 1),
        "first_steps_90": _first_reaching(curve, 0.9),
        "first_steps_98": _first_reaching(curve, 0.98),
        "final_eval": curve[-1] if curve else None,
        "residual": asdict(run.settings),
        "sac": sac_arguments(run.settings),
        "overlay": dict(overlay or {}),
        "handoffs": handoffs,
    }
    write_json(run.out_dir / "train.json", summary)
    return {**summary, "curve": curve}
