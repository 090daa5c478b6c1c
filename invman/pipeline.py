"""One plan-then-refine episode: forward demos -> operator -> I(o) -> emit -> plan -> execute -> handoff.

This is where the symbolic side (``pddl``, ``planners``) and the physical side (``sim``) meet: they
never import each other, and the pipeline passes plain data between them (the plan's steps, the
bindings sidecar, scene graphs).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from grounding import ObjectState, SceneGraph
from invman.pddl.emit import emit, inverse_task, load_bindings
from invman.pddl.reader import read_operators
from invman.pddl.task import PlanningTask
from invman.planners.base import Planner
from invman.planners.result import PlanResult, PlanStatus
from invman.sim.executor import ExecutedStep, execute_plan
from invman.sim.forward import record_demos, run_forward
from invman.sim.primitives import Primitives
from invman.sim.skills import check_primitives
from invman.sim.world import World
from invman.symbolic.composition import compose
from invman.symbolic.extraction import Extraction, extract_operator
from invman.symbolic.inverse import Handoff, episode_target, inverse_target, restored_placements, split_handoff
from invman.symbolic.structs import InverseTarget
from invman.tasks.config import TaskConfig
from invman.tasks.demos import load_demos, save_demos

DEMO_SEEDS = (10_000, 3)  # first seed, count: never used for training or evaluation
RETRY_SEED_STRIDE = 100_003


def demos_path(config: TaskConfig) -> Path:
    """Where the task's committed forward demos live."""
    return config.directory / "generated" / "demos.json"


def cache_dir() -> Path:
    """The user's invman cache: recorded demos, training pools (never a task folder)."""
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "invman"


def recorded_demos_path(config: TaskConfig, name: str = "demos.json") -> Path:
    """The task's demos (``name``: demos.json, or primitive_demos.json for ``invman fit``): the committed
    ones in generated/, or where invman records them (a user cache, never the task folder).

    Recording into the cache keeps an installed package read-only; the cache key is the task folder's
    path, so two tasks of the same name never share demos.
    """
    committed = demos_path(config).with_name(name)
    if committed.is_file():
        return committed
    key = hashlib.sha256(str(config.directory.resolve()).encode()).hexdigest()[:12]
    return cache_dir() / f"{config.name}-{key}" / name


def forward_operator(config: TaskConfig, demos_file: str | Path | None = None) -> Extraction:
    """Extract the forward operator from the task's demos (recorded once, then read from disk)."""
    path = Path(demos_file) if demos_file else recorded_demos_path(config)
    if not path.is_file():
        save_demos(path, config.name, record_demos(config, DEMO_SEEDS[1], DEMO_SEEDS[0], progress=False))
    _, demos = load_demos(path)
    steps = [
        extract_operator(
            demos, config.predicates, skill, config.extraction_theta, [p.name for p in config.skill(skill)]
        )
        for skill in config.forward_skills
    ]
    return steps[0] if len(steps) == 1 else compose(steps, config.forward_skill)


def target_for(config: TaskConfig, extraction: Extraction) -> InverseTarget:
    """I(o) of the task's forward operator, ground with its demo binding."""
    return inverse_target(extraction.operator, dict(extraction.binding), config.predicates)


def inverse_planning_task(
    config: TaskConfig, extraction: Extraction, target: InverseTarget, state: SceneGraph
) -> PlanningTask:
    """The task's inverse planning task at ``state`` (the primitives, the guarded forward operator, I(o))."""
    return inverse_task(
        config.name,
        config.primitives_pddl,
        config.predicates,
        extraction.operator,
        dict(extraction.binding),
        state,
        target,
        config.handoff.theta,
    )


def plan_and_execute(
    config: TaskConfig,
    extraction: Extraction,
    target: InverseTarget,
    state: SceneGraph,
    planner: Planner,
    primitives: Primitives,
    workdir: str | Path | None = None,
) -> tuple[PlanResult, list[ExecutedStep], dict[str, Path]]:
    """Emit the inverse task at ``state``, plan it from the files, execute a solved plan on the primitives."""
    task = inverse_planning_task(config, extraction, target, state)
    with tempfile.TemporaryDirectory(prefix="invman-run-") as tmp:
        directory = Path(workdir) if workdir else Path(tmp)
        files = emit(task, state, directory)
        plan = planner.solve(files["domain"], files["problem"])
        bindings = load_bindings(files["bindings"])
    executed = execute_plan(list(plan.plan), bindings, primitives) if plan.status is PlanStatus.SOLVED else []
    return plan, executed, files if workdir else {}


@dataclass
class Prefix:
    """What the symbolic prefix did in one episode."""

    seed: int
    start: SceneGraph
    after_forward: SceneGraph
    plan: PlanResult
    executed: list[ExecutedStep]
    handoff: Handoff
    handoff_scene: SceneGraph
    retries: int
    forward_ok: bool
    target: InverseTarget  # I(o) ground for this episode (``episode_target``)
    files: dict[str, Path] = field(default_factory=dict)


def final_distance_mm(world: World, obj: str, pose: str) -> float:
    """xy distance from an object to a reference pose, in mm."""
    return float(np.linalg.norm((world.position(obj) - world.position(pose))[:2]) * 1000.0)


def run_prefix(
    config: TaskConfig,
    world: World,
    seed: int,
    planner: Planner,
    extraction: Extraction,
    target: InverseTarget,
    workdir: str | Path | None = None,
    on_forward: Callable[[World], None] | None = None,
    on_start: Callable[[World], None] | None = None,
) -> Prefix:
    """Reset, run the forward skill, emit the inverse files, plan, execute; retry invalid handoffs.

    ``target`` is the task's I(o); each try grounds it at its own start (``episode_target``).
    """
    # every action a plan may name has a primitive, before any episode (the sim side reads no PDDL)
    check_primitives(config, world.skills, [op.name for op in read_operators(config.primitives_pddl).operators])
    retries = 0
    while True:
        episode_seed = (seed + retries * RETRY_SEED_STRIDE) % 2**32  # ManiSkill's seeds are 32-bit
        start = world.reset(episode_seed)
        episode = episode_target(target, start, config.predicates)
        if on_start:
            on_start(world)
        primitives = Primitives(world)
        forward = run_forward(primitives, config)
        after = world.scene()
        if on_forward:
            on_forward(world)
        plan, executed, files = plan_and_execute(config, extraction, episode, after, planner, primitives, workdir)
        primitives.upright()
        scene = world.scene()
        handoff = split_handoff(episode, scene, config.predicates, config.handoff.theta, config.handoff.check)
        if handoff.valid or retries >= config.handoff.max_retries:
            return Prefix(
                episode_seed, start, after, plan, executed, handoff, scene, retries, forward.success, episode, files
            )
        retries += 1


def replan(
    config: TaskConfig, world: World, planner: Planner, extraction: Extraction, target: InverseTarget
) -> tuple[int, PlanResult]:
    """Close the loop symbolically: name each restored object's current place as a pose, plan I(o) again, execute.

    Returns the simulator steps the second plan took (the residual step budget does not bind it) and
    the planner's result: unsolved, nothing was executed.
    """
    scene = world.scene()
    objects = [obj for obj, _ in restored_placements(target)]
    names = ["here"] if len(objects) == 1 else [f"here_{obj}" for obj in objects]
    here = tuple(ObjectState(name, "pose", scene.get(obj).position) for name, obj in zip(names, objects, strict=True))
    state = SceneGraph(objects=(*scene.objects, *here), robot=scene.robot, meta=scene.meta)
    primitives = Primitives(world)
    plan, _, _ = plan_and_execute(config, extraction, target, state, planner, primitives)
    primitives.upright()
    return primitives.arm.steps, plan


def prefix_summary(world: World, prefix: Prefix, target: InverseTarget) -> dict[str, Any]:
    """The ``invman run --json`` shape."""
    status = {str(s.literal): s.to_dict() for s in prefix.handoff.statuses}
    waived = [str(lit) for lit in prefix.target.waived]
    distance = max(final_distance_mm(world, obj, pose) for obj, pose in restored_placements(target))
    return {
        "seed": prefix.seed,
        "plan": list(prefix.plan.plan),
        "planner": prefix.plan.planner,
        "unreachable": [str(u) for u in prefix.plan.unreachable],
        "steps": [s.to_dict() for s in prefix.executed],
        "fence": [str(lit) for lit in prefix.handoff.fence],
        "active": [str(lit) for lit in prefix.handoff.active],
        "valid": prefix.handoff.valid,
        "failed_checks": list(prefix.handoff.failed_checks),
        "retries": prefix.retries,
        "forward_success": prefix.forward_ok,
        "final_distance_mm": round(distance, 3),
        "waived": waived,
        "success": bool(all(v["holds"] for k, v in status.items() if k not in waived)),  # all I(o) asks for holds
        "literals": status,
    }
