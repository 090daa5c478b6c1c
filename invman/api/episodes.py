"""The episode half of invman's Python surface: episodes, evaluations, trainings, selection, sweeps, reports."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from invman.api.symbolic import EMITTED, check_task_outputs, with_fitted_predicates

if TYPE_CHECKING:
    from invman.tasks.config import TaskConfig
    from invman.tasks.outputs import Output


def run_episode(
    task: TaskConfig,
    seed: int,
    planner: str = "bfs",
    policy: str | Path | None = None,
    perturbation: float | None = None,
    workdir: str | Path | None = None,
    video: str | Path | None = None,
    strip: str | Path | None = None,
) -> dict[str, Any]:
    """One episode: the forward skill, emit, plan, execute, hand off (the ``invman run --json`` shape);
    with a ``policy``, the handoff perturbed (``perturbation`` in m, default the task's) and refined;
    with ``video`` (an .mp4 path), every control step rendered and captioned with its phase, and with
    ``strip`` (a .png path, with a video only) the last frame of each phase in one row."""
    from contextlib import nullcontext

    from invman.errors import ConfigError
    from invman.evaluation.video import EpisodeVideo, check_video_path
    from invman.pipeline import forward_operator, prefix_summary, run_prefix, target_for
    from invman.planners.registry import get_planner
    from invman.residual.policy import load_policy
    from invman.runtime.atomic import check_folder
    from invman.sim.world import World
    from invman.tasks.outputs import Output

    chosen = get_planner(planner)  # the name looked up once, here at the edge
    outputs = [Output("--out", workdir, folder=True, writes=EMITTED)] if workdir is not None else []
    outputs += [Output(option, path) for option, path in (("--video", video), ("--strip", strip)) if path is not None]
    task = _ready(task, outputs, policy)
    if workdir is not None:
        check_folder(workdir)
    extraction = forward_operator(task)
    target = target_for(task, extraction)
    model = load_policy(policy, task, target) if policy is not None else None  # checked before any simulation
    if strip is not None and video is None:
        raise ConfigError(f"--strip {str(strip)!r} is drawn from the video's frames; give --video FILE.mp4 too")
    if video is not None:
        check_video_path(video)
    if strip is not None:
        check_video_path(strip, ".png", "--strip")
    world = World(task, render=video is not None)
    try:
        with EpisodeVideo(world, video, strip) if video is not None else nullcontext():
            prefix = run_prefix(task, world, seed, chosen, extraction, target, workdir=workdir)
            summary = prefix_summary(world, prefix, target)
            summary["handoff_distance_mm"] = summary["final_distance_mm"]
            if model is not None:
                radius = task.residual.perturbation if perturbation is None else perturbation
                summary.update(_refine(task, world, prefix.target, model, seed, radius))
    finally:
        world.close()
    return summary


def _refine(config: TaskConfig, world: Any, target: Any, model: Any, seed: int, radius: float) -> dict[str, Any]:
    """Perturb the handoff by the episode's offset, run the residual policy, report the end."""
    import numpy as np

    from invman.evaluation.methods import episode_offset
    from invman.residual.env import episode_from_here
    from invman.residual.policy import acting, rollout

    offset = episode_offset(seed, radius, target)
    env, obs, info = episode_from_here(config, world, target, offset)
    start_mm = info["distance_mm"]
    split = {
        name: active
        for name, active, counted in zip(env.literal_names, env.active_mask, env.counted_mask, strict=True)
        if counted
    }
    moved = ", ".join(f"{v:+.1f}" for v in 1000 * np.ravel(offset))
    world.narrate(f"residual policy ({model.base} base); the handoff moved by ({moved}) mm")
    info, steps = rollout(env, obs, acting(model))
    # what the episode asks for (a waived literal is listed under "waived", not here; a restatement of
    # another, a symmetric literal swapped, is its original)
    asked = zip(env.literal_names, info["literals_hold"], info["counted"], strict=True)
    literals = {name: held for name, held, counted in asked if counted}
    return {
        "residual_steps": steps,
        "perturbation_mm": [round(float(v) * 1000, 2) for v in env.offset.reshape(-1)],  # as applied
        "perturbed_distance_mm": round(start_mm, 3),
        "residual_fence": [k for k, active in split.items() if not active],
        "residual_active": [k for k, active in split.items() if active],  # neither lists a waived literal
        "final_distance_mm": round(info["distance_mm"], 3),
        "success": info["success"],
        "fence_violations": info["fence_violations"],
        "final_literals": literals,
    }


def evaluate(
    task: TaskConfig,
    method: str,
    seeds: Sequence[int],
    policy: str | Path | None = None,
    planner: str = "bfs",
    progress: bool = False,
    out: str | Path | None = None,
    videos: str | Path | None = None,
    video_episodes: int = 1,
    workers: int | None = 1,
    address: str | None = None,
) -> dict[str, Any]:
    """Held-out evaluation of ``method`` (``invman.evaluation.method_names``) on ``seeds``: the
    ``invman eval --json`` shape, every episode included. ``out``: also written there as JSON;
    ``videos``: the first ``video_episodes`` recorded there; ``workers`` > 1 (None: every CPU Ray
    sees) or an ``address``: over Ray, with the same results."""
    from invman.errors import ConfigError
    from invman.evaluation.methods import check_evaluation, summarise, write_evaluation
    from invman.evaluation.methods import evaluate as run
    from invman.planners.registry import get_planner
    from invman.runtime.atomic import check_writable
    from invman.tasks.outputs import Output

    chosen = get_planner(planner)  # the name looked up once, here at the edge
    outputs = [Output("--out", out)] if out is not None else []
    if videos is not None:
        outputs.append(Output("--videos", videos, folder=True, writes=("*.mp4",)))
    task = _ready(task, outputs, policy)
    if out is not None:
        check_writable(out)
    distributed = workers != 1 or address is not None
    if videos is not None and distributed:
        raise ConfigError(f"--videos {str(videos)!r} records in this process; evaluate with --workers 1 to record")
    if not distributed:
        results = run(
            task,
            method,
            seeds,
            policy=policy,
            planner=chosen,
            videos=videos,
            video_episodes=video_episodes,
            progress=progress,
        )
    else:
        from invman.evaluation.distributed import evaluate_distributed, policy_path

        check_evaluation(task, method, seeds, policy)  # before Ray starts
        results = evaluate_distributed(
            str(task.directory), method, seeds, policy_path(policy), planner, workers, address, overlay=task.overlay
        )
    summary = write_evaluation(out, method, results) if out is not None else summarise(method, results)
    return {**summary, "episodes": [r.__dict__ for r in results]}


# a run folder's own layout (``residual/train.py``): what training writes there; what it reads there
# (its handoffs.pt) is its own
RUN_LAYOUT = (
    "policy*.zip",
    "train.json",
    "curve.json",
    "diagnostics.json",
    "learning_curve.png",
    "checkpoint*",
    "best",
    "tb",
    ".lock",
)


def train(
    task: TaskConfig,
    steps: int,
    seed: int,
    out: str | Path,
    reward: str = "one_sided",
    resume: bool = False,
    prefix: bool = True,
    progress: bool = True,
    threads: int | None = None,
) -> dict[str, Any]:
    """Train the residual policy for ``steps`` env steps into the run folder ``out`` (layout:
    ``invman.residual.train``), with the learner invman ships; ``prefix=False`` starts from the state
    the forward skill leaves (RL with no plan). Returns train.json's summary with its ``curve``;
    ``out/learning_curve.png`` is drawn. ``resume``: continue from the run's last checkpoint."""
    from invman.evaluation.figures import learning_curve_png
    from invman.residual.train import train as run
    from invman.tasks.outputs import Output

    check_task_outputs(task, [Output("--out", out, folder=True, writes=RUN_LAYOUT)])
    task = with_fitted_predicates(task)
    summary = run(
        task,
        steps,
        seed,
        out,
        reward=reward,
        resume_run=resume,
        progress=progress,
        prefix=prefix,
        overlay=task.overlay,
        threads=threads,
    )
    learning_curve_png({reward if prefix else "rl_only": summary["curve"]}, Path(out) / "learning_curve.png")
    return summary


def select(
    task: TaskConfig,
    policies: Sequence[str | Path],
    episodes: int = 100,
    handoffs: str | Path | None = None,
    copy_to: str | Path | None = None,
    workers: int | None = None,
) -> list[dict[str, Any]]:
    """Rank ``policies`` on the same ``episodes`` validation episodes from the training handoffs (never
    the held-out seeds), best first; ``copy_to``: the best policy file is copied there. ``workers``:
    policies judged at once, each in a process of its own (None: as many as the cores a training
    alone takes, ``OMP_NUM_THREADS`` where set)."""
    from invman.residual.selection import copy_best, validate
    from invman.residual.train import learner_threads
    from invman.runtime.atomic import check_writable
    from invman.tasks.outputs import Output

    inputs = [*(("a policy", p) for p in policies), ("the handoffs", handoffs)]
    check_task_outputs(task, [Output("--copy-to", copy_to)] if copy_to is not None else [], *inputs)
    policies_act_as_set(task, policies)
    if copy_to is not None:
        check_writable(copy_to)
    ranked = validate(task, policies, episodes, handoffs=handoffs, workers=workers or learner_threads())
    if copy_to is not None:
        copy_best(ranked, copy_to)
    return ranked


def sweep(
    spec: str | Path, workers: int | None = 1, address: str | None = None, domains: Sequence[str | Path] = ()
) -> Path:
    """Every training and evaluation of a sweep spec not yet done (resumable), then its report; the
    report's path. The spec is checked whole before anything runs."""
    from invman.evaluation.sweep import read_spec, run_sweep

    return run_sweep(read_spec(spec, domains=[str(d) for d in domains]), workers, address)


def report(run_dir: str | Path, domains: Sequence[str | Path] = ()) -> Path:
    """Write ``run_dir/REPORT.md`` and ``run_dir/figures/*.png`` from its eval, train and fit files."""
    from invman.evaluation.report import write_report
    from invman.tasks.outputs import Output, check_outputs

    check_outputs([Output("RUN_DIR", run_dir, folder=True, writes=("REPORT.md", "figures"))], domains=domains)
    return write_report(run_dir)


def _ready(task: TaskConfig, outputs: Sequence[Output], policy: str | Path | None) -> TaskConfig:
    """Before an episode's work: the outputs checked, the policy checked against the settings asked,
    the task's missing predicate numbers fitted."""
    check_task_outputs(task, outputs, ("the policy", policy))
    if policy is not None:
        policies_act_as_set(task, [policy])
    return with_fitted_predicates(task)


def policies_act_as_set(task: TaskConfig, policies: Sequence[str | Path]) -> None:
    """A policy acts as its file records (base, scale, gripper): where the task's overlay asks for another base
    or scale, refuse naming both, rather than silently overrule it."""
    from invman.errors import PolicyError
    from invman.residual.policy import stored_data

    asked = task.overlay.get("residual", {})
    for path in policies:
        if not Path(path).is_file():
            continue  # named by the loader
        record = stored_data(Path(path))
        for key in ("base", "residual_scale", "gripper"):
            if key in asked and key in record and asked[key] != record[key]:
                raise PolicyError(
                    f"policy {path} acts with {key} {record[key]!r}, the settings ask for {asked[key]!r}; "
                    f"drop the --set (a policy acts as it was trained) or give a policy trained so"
                )


def make_learner(env: Any, seed: int = 0, tensorboard_log: str | Path | None = None) -> Any:
    """The learner ``invman train`` trains (``ResidualSAC``: its start at the hold, critic warm-up,
    residual penalty, HER), for a residual env from ``make_env`` or ``gymnasium.make``, with the settings
    of the env's task; ``learner.learn(steps)`` then trains as ``invman train`` does, without its
    periodic evaluation, checkpoints and choice of policy."""
    from invman.residual.train import build_model

    acting = env
    while not hasattr(acting, "residual_env") and hasattr(acting, "env"):  # through gymnasium's wrappers
        acting = acting.env
    return build_model(acting.residual_env.config.residual, acting, seed, tensorboard_log)


def reward_names() -> list[str]:
    """The reward variants' names (``REWARDS`` of ``invman.residual.reward``), for ``--reward``."""
    from invman.residual.reward import REWARDS

    return sorted(REWARDS)


def reward_variant(name: str) -> str:
    """A reward variant's name as it is now (an old one read with a notice)."""
    from invman.residual.reward import reward_variant as current

    return current(name)


def make_env(task: str | Path, **kwargs: Any) -> Any:
    """The task's residual env, as ``gymnasium.make("invman/<Task>-Residual-v0", ...)`` gives it
    (``invman.residual.make.make_residual_env``'s keywords)."""
    from invman.residual.make import make_residual_env

    return make_residual_env(task, **kwargs)
