"""invman's public Python surface, one function a step of the pipeline; ``invman`` re-exports it and the
command line is a thin layer over it.

Each function takes plain values (a task name or folder, paths, seeds) or what an earlier one returned,
and raises ``invman.errors.InvmanError`` subclasses naming a bad value. Simulation, torch and
stable-baselines3 are imported when a function needs them, never by ``import invman``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # imported where used: ``invman plan`` loads neither numpy nor the task layers
    from invman.planners.base import PlanResult
    from invman.symbolic.extraction import Extraction
    from invman.symbolic.fitting import PredicateFits
    from invman.tasks.config import TaskConfig
    from invman.tasks.demos import Demo


def load_task(
    task: str | Path,
    overrides: Sequence[str] | Mapping[str, Any] = (),
    domains: Sequence[str | Path] = (),
    overlay: Mapping[str, Any] | None = None,
) -> TaskConfig:
    """A task by name (on the search path: ``domains``, ``$INVMAN_DOMAINS``, the shipped ones) or folder.

    ``overrides``: ``--set`` assignments (``["base=none", "predicates.at_pose.tau=0.02"]``) or a nested
    mapping, laid over ``overlay`` (a ``--config-overlay`` file's tables), laid over task.toml.
    """
    from invman.tasks.config import load_task as load
    from invman.tasks.overrides import as_overlay, merge_overlay

    return load(task, domains=domains, overlay=merge_overlay(dict(overlay or {}), as_overlay(overrides)))


def record_demos(
    task: TaskConfig, n: int = 3, seed: int = 10_000, skill: str | None = None, progress: bool = False
) -> list[Demo]:
    """Run the forward execution (or one ``skill``) from ``n`` resets, seeds ``seed`` .. ``seed + n - 1``;
    a skill sequence gives one demo per step and seed."""
    from invman.sim.forward import record_demos as record

    if skill is not None:
        task.skill(skill)
    return record(task, n, seed, skill=skill, progress=progress)


def fit(
    task: TaskConfig,
    demos: str | Path | None = None,
    primitive_demos: str | Path | None = None,
    min_examples: int | None = None,
    progress: bool = False,
) -> PredicateFits:
    """Every predicate parameter of ``task`` that is not the user's requirement, fitted from the forward
    demos (default: the task's committed or recorded ones) and the primitives' own demos (default:
    recorded once, the task's non-forward skills run one after the other, like the forward demos).

    The predicates fitted are those the task's primitives.pddl declares, its [predicates] tables name
    and its handoff check uses. ``invman.symbolic.fitting`` says where the labels and numbers come from."""
    from grounding.repertoire import REPERTOIRE
    from invman.pddl.reader import read_operators
    from invman.pipeline import DEMO_SEEDS, recorded_demos_path
    from invman.sim.forward import record_demos as record
    from invman.symbolic.fitting import FIT_MIN_EXAMPLES, FitError, PredicateFits, fit_predicates
    from invman.tasks.demos import load_demos, save_demos

    forward_file = Path(demos) if demos is not None else recorded_demos_path(task)
    if demos is None and not forward_file.is_file():
        save_demos(forward_file, task.name, record(task, DEMO_SEEDS[1], DEMO_SEEDS[0], progress=progress))
    recorded_for, forward = load_demos(forward_file)
    chain = tuple(name for name in task.skills if name not in task.forward_skills)
    recorded: list[Demo] = []
    given = [recorded_for] if demos is not None else []
    if primitive_demos is not None:
        primitives_for, recorded = load_demos(primitive_demos)
        given.append(primitives_for)
    for recorded_for in given:  # a file the caller names must be this task's (a task folder's own are)
        if recorded_for not in ("", task.name):
            raise FitError(
                f"the demos given record task {recorded_for!r}, not {task.name!r}; give demos of {task.name}"
            )
    if primitive_demos is None and chain:
        primitive_file = recorded_demos_path(task, "primitive_demos.json")
        if not primitive_file.is_file():
            save_demos(
                primitive_file, task.name, record(task, DEMO_SEEDS[1], DEMO_SEEDS[0], chain=chain, progress=progress)
            )
        _, recorded = load_demos(primitive_file)
    domain = read_operators(task.primitives_pddl)
    declared = {name for name, _ in domain.predicates} | set(task.predicate_config)
    declared |= set(task.handoff.checked_predicates)
    names = [name for name in REPERTOIRE if name in declared]
    fits = fit_predicates(
        names,
        [*forward, *recorded],
        task.forward_skills,
        {op.name: op for op in domain.operators},
        task.predicate_config,
        FIT_MIN_EXAMPLES if min_examples is None else min_examples,
    )
    return PredicateFits(
        task.name, fits, {k: dict(v) for k, v in task.predicate_config.items()}, len(forward), len(recorded)
    )


def extract(task: TaskConfig, demos: str | Path | None = None, skill: str | None = None) -> Extraction:
    """The STRIPS operator of ``skill`` (default: the demos' first skill; of a sequence, the composition of
    its steps' operators) from a demo file (default: the task's committed or recorded demos), with the
    per-atom evidence."""
    from invman.pipeline import forward_operator, recorded_demos_path
    from invman.symbolic.extraction import extract_operator
    from invman.tasks.demos import load_demos

    demos_file = Path(demos) if demos is not None else recorded_demos_path(task)
    _, recorded = load_demos(demos_file)
    if len(task.forward_skills) > 1 and skill in (None, task.forward_skill):
        return forward_operator(task, demos_file)
    skill = skill or recorded[0].skill
    order = [p.name for p in task.skill(skill)] if skill in task.skills else None
    return extract_operator(recorded, task.predicates, skill, task.extraction_theta, order)


def emit(
    task: TaskConfig, out: str | Path, demos: str | Path | None = None, negations: str = "compile"
) -> dict[str, Path]:
    """Write ``out/domain.pddl``, ``out/problem.pddl`` and ``out/bindings.json`` for the inverse of the
    task's forward execution, from the state after its first demo; the files' paths by kind."""
    from invman.pddl.emit import emit as write_files
    from invman.pipeline import inverse_planning_task, recorded_demos_path, target_for
    from invman.runtime.atomic import check_folder
    from invman.tasks.demos import load_demos

    check_folder(out)
    demos_file = Path(demos) if demos is not None else recorded_demos_path(task)
    _, recorded = load_demos(demos_file)
    extraction = extract(task, demos_file, task.forward_skill)
    # the post-forward state of the first demo (of a sequence: its last step's)
    state = next((d.end for d in recorded if d.skill == task.forward_skills[-1]), recorded[0].end)
    target = target_for(task, extraction)
    return write_files(
        inverse_planning_task(task, extraction, target, state),
        state,
        out,
        negations=negations,
        extra={"task": task.name, "operator": extraction.to_dict(), "inverse_target": target.strs()},
    )


def plan(domain: str | Path, problem: str | Path, planner: str = "bfs", timeout_s: float = 60.0) -> PlanResult:
    """A validated plan for the PDDL files with the planner of that name (``invman planners``), and the
    goal literals no action reaches."""
    from invman.planners.registry import get_planner

    return get_planner(planner).solve(domain, problem, timeout_s=timeout_s)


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

    chosen = get_planner(planner)  # the name looked up once, here at the edge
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
    # what the episode asks for (a waived literal is listed under "waived", not here)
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
) -> dict[str, Any]:
    """Held-out evaluation of ``method`` (prefix, random, ours, scripted, replan, rewind, rl_only) on
    ``seeds``, in this process: the ``invman eval --json`` shape, every episode included."""
    from invman.evaluation.methods import evaluate as run
    from invman.evaluation.methods import summarise
    from invman.planners.registry import get_planner

    results = run(task, method, seeds, policy=policy, planner=get_planner(planner), progress=progress)
    return {**summarise(method, results), "episodes": [r.__dict__ for r in results]}


def make_env(task: str | Path, **kwargs: Any) -> Any:
    """The task's residual env, as ``gymnasium.make("invman/<Task>-Residual-v0", ...)`` gives it
    (``invman.residual.make.make_residual_env``'s keywords)."""
    from invman.residual.make import make_residual_env

    return make_residual_env(task, **kwargs)
