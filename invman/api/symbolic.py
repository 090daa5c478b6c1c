"""The symbolic half of invman's Python surface: tasks, scenes, demos, operators, PDDL files and plans."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

# what emit writes into its folder
EMITTED = ("domain.pddl", "problem.pddl", "bindings.json")

if TYPE_CHECKING:  # imported where used: ``invman plan`` loads neither numpy nor the task layers
    from invman.planners.result import PlanResult
    from invman.symbolic.extraction import Extraction
    from invman.symbolic.fitting import PredicateFits
    from invman.tasks.config import TaskConfig
    from invman.tasks.demos import Demo
    from invman.tasks.outputs import Output


def load_task(
    task: str | Path,
    overrides: Sequence[str] | Mapping[str, Any] = (),
    domains: Sequence[str | Path] = (),
    overlay: Mapping[str, Any] | None = None,
    config_overlay: str | Path | None = None,
) -> TaskConfig:
    """A task by name (on the search path: ``domains``, ``$INVMAN_DOMAINS``, the shipped ones) or folder.

    ``overrides``: ``--set`` assignments (``["base=none", "predicates.at_pose.tau=0.02"]``) or a nested
    mapping, laid over ``overlay`` (tables), laid over ``config_overlay`` (a TOML file's tables), laid
    over task.toml.
    """
    from invman.tasks.config import load_task as load
    from invman.tasks.overrides import as_overlay, merge_overlay, read_overlay

    layers = read_overlay(config_overlay) if config_overlay is not None else {}
    layers = merge_overlay(merge_overlay(layers, dict(overlay or {})), as_overlay(overrides))
    return load(task, domains=domains, overlay=layers, overlay_file=config_overlay)


def with_fitted_predicates(task: TaskConfig, progress: bool = False) -> TaskConfig:
    """``task`` itself where it has every predicate number; else ``task`` with the missing ones fitted
    from its demos (``fit``), laid under its own overlay. The fit is made once and cached in the user's
    cache beside its recorded demos, keyed by the task.toml it fits; a line on stderr says so."""
    import hashlib
    import sys

    from invman.pipeline import cache_dir
    from invman.runtime.atomic import write_text
    from invman.tasks.config import load_task as load
    from invman.tasks.overrides import merge_overlay, read_overlay

    if not task.missing_predicate_numbers():
        return task  # complete, or invalid: then the task's own error says which number
    toml = task.directory / "task.toml"
    key = hashlib.sha256(str(toml.resolve()).encode() + toml.read_bytes()).hexdigest()[:12]
    cached = cache_dir() / f"{task.name}-fit-{key}" / "fitted.toml"
    if not cached.is_file():
        write_text(cached, fit(task, progress=progress).overlay())
        said = "fitted them from its demos"
    else:
        said = "using the fit made before"
    print(f"invman: task {task.name} gives no predicate numbers: {said} ({cached})", file=sys.stderr)
    overlay_file = next((path for what, path in task.sources if what == "the --config-overlay"), None)
    return load(
        task.directory, task.domains, merge_overlay(read_overlay(cached), task.overlay), overlay_file=overlay_file
    )


def list_tasks(domains: Sequence[str | Path] = ()) -> list[dict[str, Any]]:
    """The task folders found (``domains``, ``$INVMAN_DOMAINS``, the shipped ones): each task's name, env,
    objects, skills and folder (the ``invman tasks --json`` shape)."""
    from invman.tasks.config import load_task as load
    from invman.tasks.search import task_folders

    found = []
    for name, folder in task_folders(domains).items():
        config = load(folder)
        found.append(
            {
                "name": name,
                "env_id": config.env_id,
                "objects": [o.name for o in config.objects],
                "skills": sorted(config.skills),
                "path": str(folder),
            }
        )
    return found


def demos_task(demos: str | Path) -> str:
    """The name of the task a demo file records (``""`` for a task folder's own, which name none)."""
    from invman.tasks.demos import load_demos

    return load_demos(demos)[0]


def ground(task: TaskConfig, seed: int, after: str | None = None) -> list[Any]:
    """Every ground atom of the scene at reset ``seed`` (or after running the skill ``after``), each
    with its soft score V_p and margin m_p (``grounding.ScoredAtom``)."""
    from grounding import ground_atoms
    from invman.sim.forward import run_skill
    from invman.sim.primitives import Primitives
    from invman.sim.world import World

    if after:
        task.skill(after)
    world = World(task)
    try:
        scene = world.reset(seed)
        if after:
            run_skill(Primitives(world), task, after)
            scene = world.scene()
    finally:
        world.close()
    return list(ground_atoms(scene, task.predicates))


def record_demos(
    task: TaskConfig,
    n: int = 3,
    seed: int = 10_000,
    skill: str | None = None,
    progress: bool = False,
    out: str | Path | None = None,
) -> list[Demo]:
    """Run the forward execution (or one ``skill``) from ``n`` resets, seeds ``seed`` .. ``seed + n - 1``;
    a skill sequence gives one demo per step and seed. ``out``: also written there as a demo file."""
    from invman.runtime.atomic import check_writable
    from invman.sim.forward import record_demos as record
    from invman.tasks.demos import save_demos
    from invman.tasks.outputs import Output

    if out is not None:
        check_task_outputs(task, [Output("--out", out)])
        check_writable(out)
    if skill is not None:
        task.skill(skill)
    demos = record(task, n, seed, skill=skill, progress=progress)
    if out is not None:
        save_demos(out, task.name, demos)
    return demos


def fit(
    task: TaskConfig,
    demos: str | Path | None = None,
    primitive_demos: str | Path | None = None,
    min_examples: int | None = None,
    progress: bool = False,
    out: str | Path | None = None,
) -> PredicateFits:
    """Every predicate parameter of ``task`` that is not the user's requirement, fitted from the forward
    demos (default: the task's committed or recorded ones) and the primitives' own demos (default:
    recorded once, the task's non-forward skills run one after the other, like the forward demos).

    The predicates fitted are those the task's primitives.pddl declares, its [predicates] tables name
    and its handoff check uses. ``invman.symbolic.fitting`` says where the labels and numbers come from.
    ``out``: the overlay (for ``config_overlay``) is also written there."""
    from grounding.repertoire import REPERTOIRE
    from invman.pddl.reader import read_operators
    from invman.pipeline import DEMO_SEEDS, recorded_demos_path
    from invman.runtime.atomic import check_writable, write_text
    from invman.sim.forward import record_demos as record
    from invman.symbolic.fitting import FIT_MIN_EXAMPLES, FitError, PredicateFits, fit_predicates
    from invman.tasks.demos import load_demos, save_demos
    from invman.tasks.outputs import Output

    if out is not None:  # refused before any demo is recorded
        check_task_outputs(task, [Output("--out", out)], ("the demos", demos), ("the primitive demos", primitive_demos))
        check_writable(out)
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
    report = PredicateFits(
        task.name, fits, {k: dict(v) for k, v in task.predicate_config.items()}, len(forward), len(recorded)
    )
    if out is not None:
        write_text(out, report.overlay())
    return report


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
    from invman.tasks.outputs import Output

    check_task_outputs(task, [Output("--out", out, folder=True, writes=EMITTED)], ("the demos", demos))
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


def list_planners() -> list[dict[str, object]]:
    """Every planner name this install knows, whether it is available, and why not."""
    from invman.planners.registry import list_planners as listed

    return listed()


def plan(
    domain: str | Path,
    problem: str | Path,
    planner: str = "bfs",
    timeout_s: float = 60.0,
    plan_file: str | Path | None = None,
) -> PlanResult:
    """A validated plan for the PDDL files with the planner of that name (``invman planners``), and the
    goal literals no action reaches; ``plan_file``: a solved plan also written there in IPC format."""
    from invman.planners.registry import get_planner

    if plan_file is not None:  # before the search, not after it
        from invman.runtime.atomic import check_writable
        from invman.tasks.outputs import Output, check_outputs

        check_outputs([Output("--plan-file", plan_file)], [("the domain", domain), ("the problem", problem)])
        check_writable(plan_file)
    result = get_planner(planner).solve(domain, problem, timeout_s=timeout_s)
    if plan_file is not None and result.status.value == "solved":
        from invman.runtime.atomic import write_text

        write_text(plan_file, result.ipc_text())
    return result


def check_task_outputs(task: TaskConfig, outputs: Sequence[Output], *inputs: tuple[str, str | Path | None]) -> None:
    """``check_outputs`` against the task's own files and folder, its search path, and ``inputs``."""
    from invman.tasks.outputs import check_outputs

    check_outputs(outputs, [*task.sources, *inputs], task.directory, task.domains)
