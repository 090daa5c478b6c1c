"""SAC on the residual env: curriculum, progress bar, TensorBoard, periodic evaluation, checkpoints, resume.

Run folder layout:
  handoffs.pt          the training handoff snapshots (made once)
  checkpoint/          model.zip + replay_buffer.pkl + state.json, replaced atomically; survives Ctrl-C
  tb/                  TensorBoard logs
  curve.json           periodic evaluation: steps, success rate, mean distance
  policy.zip           the final policy (no replay buffer)
  train.json           summary: settings, steps, wall time, first steps reaching 90 % / 98 %
  learning_curve.png
"""

from __future__ import annotations

import copy
import json
import shutil
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from invman.atomic import write_bytes_via, write_json
from invman.config import TaskConfig
from invman.errors import ConfigError, PolicyError
from invman.residual.env import ResidualEnv
from invman.residual.handoffs import training_handoffs
from invman.sim.episode import forward_operator, target_for
from invman.sim.world import World

SAC_SETTINGS: dict[str, Any] = {
    "learning_rate": 3e-4,
    "buffer_size": 100_000,
    "learning_starts": 1_000,
    "batch_size": 256,
    "tau": 0.005,
    "gamma": 0.98,
    "train_freq": 1,
    "gradient_steps": 1,
    # start with little entropy: a random 10 cm jump knocks the cube away; tuned only where SAC's own
    # actor step runs (DemoSAC's critic-only path holds it: nothing there trains the spread)
    "ent_coef": "auto_0.05",
    "policy_kwargs": {"net_arch": [256, 256]},
}
EVAL_SEED = 7_777  # fixed offsets and handoffs of the periodic evaluation


def _ramp(config: TaskConfig, step: int, total: int, start: float, end: float) -> float:
    """Linear from ``start`` to ``end`` over the first curriculum_fraction of training, then ``end``."""
    assert config.residual is not None
    fraction = min(1.0, step / max(1, int(total * config.residual.curriculum_fraction)))
    return float(start + fraction * (end - start))


def curriculum_radius(config: TaskConfig, step: int, total: int) -> float:
    """Perturbation radius at ``step``: from curriculum_start to the full radius."""
    assert config.residual is not None
    return _ramp(config, step, total, config.residual.curriculum_start, config.residual.perturbation)


def curriculum_blend(config: TaskConfig, step: int, total: int) -> float:
    """Start-posture blend at ``step``: from ``curriculum_start_blend`` up to 1 (the real handoff)."""
    assert config.residual is not None
    return _ramp(config, step, total, config.residual.curriculum_start_blend, 1.0)


def evaluate_policy_on(env: ResidualEnv, model: Any, episodes: int, seed: int) -> dict[str, float]:
    """Deterministic episodes on fixed (handoff, offset) pairs at the full radius."""
    rng = np.random.default_rng(seed)
    successes, distances, violations = [], [], []
    radius = env.settings.perturbation
    for _ in range(episodes):
        options = {"handoff": int(rng.integers(len(env.handoffs))), "offset": rng.uniform(-radius, radius, 2)}
        obs, info = env.reset(options=options)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        successes.append(info["success"])
        distances.append(info["distance_mm"])
        violations.append(info["fence_violations"] > 0)
    return {
        "success": float(np.mean(successes)),
        "distance_mm": float(np.mean(distances)),
        "fence_violation_rate": float(np.mean(violations)),
    }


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


def _seed_demonstrations(model: Any, env: ResidualEnv, seed: int) -> dict[str, Any]:
    """Put the scripted demonstrations in the replay buffer; clone them (and keep them) for a DemoSAC."""
    from invman.residual.demo_sac import DemoSAC
    from invman.residual.demos import seed_replay_buffer

    settings = env.settings
    summary, observations, actions = seed_replay_buffer(model, env, settings.demo_episodes, seed)
    if isinstance(model, DemoSAC):
        model.set_demonstrations(observations, actions)
        summary["pretrain_loss"] = model.pretrain(settings.demo_pretrain_steps, settings.demo_pretrain_lr)
    return summary


def _save_checkpoint(model: Any, directory: Path, state: dict[str, Any]) -> None:
    """Write model, replay buffer, cloning pairs and state into a fresh folder, then swap it in."""
    from invman.residual.demo_sac import DemoSAC

    tmp = directory.with_name(directory.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    model.save(tmp / "model.zip")
    model.save_replay_buffer(tmp / "replay_buffer.pkl")
    if isinstance(model, DemoSAC):
        observations, actions = model.demonstrations()
        arrays = {"actions": actions, **{f"obs_{k}": v for k, v in observations.items()}}
        np.savez(tmp / "demos.npz", **arrays)  # type: ignore[arg-type]
    (tmp / "state.json").write_text(json.dumps(state))
    old = directory.with_name(directory.name + ".old")
    shutil.rmtree(old, ignore_errors=True)
    if directory.exists():
        directory.rename(old)
    tmp.rename(directory)
    shutil.rmtree(old, ignore_errors=True)


def train(
    config: TaskConfig,
    steps: int,
    seed: int,
    out: str | Path,
    reward: str = "ours",
    resume: bool = False,
    progress: bool = True,
    prefix: bool = True,
) -> dict[str, Any]:
    """Train SAC for ``steps`` env steps; ``prefix=False`` starts from the post-forward state (rl_only)."""
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from tqdm import tqdm

    from invman.residual.demo_sac import DemoSAC
    from invman.residual.demos import restoring_action

    if config.residual is None:
        raise ConfigError(f"task {config.name} has no [residual] section in task.toml")
    if steps <= 0:
        raise ConfigError(f"--steps must be > 0, got {steps}")
    out_dir = Path(out)
    checkpoint = out_dir / "checkpoint"
    if resume and not (checkpoint / "model.zip").is_file():
        raise PolicyError(f"--resume: no checkpoint in {checkpoint}; train without --resume first")
    demo_budget = config.residual.demo_episodes * config.residual.episode_steps
    if demo_budget >= steps:
        raise ConfigError(
            f"--steps {steps} leaves nothing to learn after {demo_budget} demonstration steps "
            f"({config.residual.demo_episodes} demo_episodes in task.toml); give more steps or fewer demo_episodes"
        )
    out_dir.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)
    settings = config.residual
    world, eval_world = World(config), World(config)
    cache = out_dir / ("handoffs.pt" if prefix else "post_forward.pt")
    if prefix:
        handoffs = training_handoffs(config, world, cache, progress=progress)
    else:
        from invman.residual.handoffs import post_forward_states

        handoffs = post_forward_states(config, world, cache, progress=progress)
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    env = ResidualEnv(config, world, handoffs, target, reward=reward, radius=settings.curriculum_start)
    env.start_blend = settings.curriculum_start_blend
    eval_env = ResidualEnv(config, eval_world, handoffs, target, reward=reward)
    # steps: env steps so far, the scripted demonstrations' included; the learner runs the rest
    state: dict[str, Any] = {"steps": 0, "demos": None, "curve": [], "wall_s": 0.0}
    cloning = settings.demo_episodes > 0 and (settings.demo_bc_weight > 0 or settings.demo_pretrain_steps > 0)
    algorithm = DemoSAC if cloning else SAC
    extra: dict[str, Any] = {}
    if cloning:
        extra = {
            "bc_weight": settings.demo_bc_weight,
            "bc_filter": settings.demo_bc_filter,
            "rl_actor_scale": settings.demo_rl_actor_scale,
            "q_weight": settings.demo_q_weight,
        }
    sac_settings = copy.deepcopy(SAC_SETTINGS)
    if settings.demo_episodes:
        sac_settings["learning_starts"] = 0  # the buffer starts with the demonstrations: no random warm-up
    demos_file = checkpoint / "demos.npz"
    if resume:
        state = json.loads((checkpoint / "state.json").read_text())
        model = algorithm.load(checkpoint / "model.zip", env=env, device="cpu")
        model.load_replay_buffer(checkpoint / "replay_buffer.pkl")
        if isinstance(model, DemoSAC) and demos_file.is_file():
            with np.load(demos_file) as data:
                model.set_demonstrations({k[4:]: data[k] for k in data if k.startswith("obs_")}, data["actions"])
    else:
        model = algorithm(
            "MultiInputPolicy",
            env,
            seed=seed,
            device="cpu",
            tensorboard_log=str(out_dir / "tb"),
            verbose=0,
            **sac_settings,
            **replay_buffer(settings.relabel_goals),
            **extra,
        )
    started = time.monotonic() - float(state["wall_s"])
    if not resume and settings.demo_episodes:
        state["demos"] = _seed_demonstrations(model, env, seed)
        state["steps"] = state["demos"]["steps"]
    demo_steps = int(state["demos"]["steps"]) if state["demos"] else 0

    recent: list[tuple[bool, float]] = []  # the last 50 training episodes: success, final distance
    label_visited = isinstance(model, DemoSAC) and settings.demo_label_visited

    class Loop(BaseCallback):
        """Curriculum, evaluation, checkpoints and the progress bar, in one pass per step."""

        def _on_training_start(self) -> None:
            self.bar = tqdm(total=steps, initial=int(state["steps"]), desc=f"train {reward}", disable=not progress)
            if state["demos"] and not state["curve"]:
                self._evaluate(demo_steps)  # the policy after behaviour cloning, before any RL

        def _evaluate(self, done: int) -> None:
            result = evaluate_policy_on(eval_env, self.model, settings.eval_episodes, EVAL_SEED)
            training = {
                "train_success": float(np.mean([r[0] for r in recent])) if recent else None,
                "train_distance_mm": float(np.mean([r[1] for r in recent])) if recent else None,
            }
            point = {"steps": done, "wall_s": round(time.monotonic() - started, 1), "radius": env.radius}
            state["curve"].append({**point, "blend": env.start_blend, **result, **training})
            self.logger.record("eval/success", result["success"])
            self.logger.record("eval/distance_mm", result["distance_mm"])
            self.bar.set_postfix(success=f"{result['success']:.2f}", mm=f"{result['distance_mm']:.1f}")
            write_json(out_dir / "curve.json", state["curve"])

        def _on_step(self) -> bool:
            done = demo_steps + int(self.num_timesteps)
            for info, finished in zip(self.locals.get("infos", []), self.locals.get("dones", []), strict=False):
                if finished:
                    recent.append((bool(info.get("success")), float(info.get("distance_mm", 0.0))))
                    del recent[:-50]
            if label_visited:  # DAgger: the state the learner acts in next, with the demonstrator's action
                visited = self.locals["new_obs"]
                count = len(visited["observation"])
                labels = [restoring_action({k: v[i] for k, v in visited.items()}) for i in range(count)]
                assert isinstance(model, DemoSAC)
                model.add_demonstrations(visited, np.stack(labels))
            env.radius = curriculum_radius(config, done, steps)
            env.start_blend = curriculum_blend(config, done, steps)
            self.bar.update(1)
            if done % settings.eval_every == 0 or done == steps:
                self._evaluate(done)
            if done % settings.checkpoint_every == 0:
                state.update(steps=done, wall_s=time.monotonic() - started)
                _save_checkpoint(self.model, checkpoint, state)
            return True

        def _on_training_end(self) -> None:
            self.bar.close()

    remaining = steps - int(state["steps"])
    interrupted = False
    try:
        if remaining > 0:
            model.learn(remaining, callback=Loop(), reset_num_timesteps=not resume, tb_log_name="sac")
    except KeyboardInterrupt:
        interrupted = True
    wall = time.monotonic() - started
    state.update(steps=demo_steps + int(model.num_timesteps), wall_s=wall)
    _save_checkpoint(model, checkpoint, state)
    if interrupted:
        world.close()
        eval_world.close()
        raise KeyboardInterrupt
    write_bytes_via(out_dir / "policy.zip", lambda tmp: model.save(tmp))
    curve = state["curve"]

    def first(level: float) -> int | None:
        return next((c["steps"] for c in curve if c["success"] >= level), None)

    summary = {
        "task": config.name,
        "reward": reward,
        "prefix": prefix,
        "seed": seed,
        "steps": demo_steps + int(model.num_timesteps),
        "demos": state["demos"],
        "wall_s": round(wall, 1),
        "first_steps_90": first(0.9),
        "first_steps_98": first(0.98),
        "final_eval": curve[-1] if curve else None,
        "residual": asdict(settings),
        "sac": sac_settings,
        "handoffs": len(handoffs),
    }
    write_json(out_dir / "train.json", summary)
    from invman.evaluation.figures import learning_curve_png

    learning_curve_png({reward if prefix else "rl_only": curve}, out_dir / "learning_curve.png")
    world.close()
    eval_world.close()
    return summary
