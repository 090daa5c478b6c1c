"""The ``invman`` command line; ``main(argv)`` is testable and returns the exit code.

Exit codes: 0 success, 1 a planning problem without a plan (``plan``), 2 bad input (one line on
stderr), 130 interrupted (Ctrl-C or SIGTERM). Choices come from the registries (rewards, evaluation
methods, planners), never from copied lists.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from invman.errors import USER_ERRORS, ConfigError
from invman.options import MAX_EPISODES, parse_count, parse_number, parse_seed

EXIT_CODES = "exit codes: 0 success, 1 unsolvable (plan), 2 bad input, 130 interrupted"


def _print(data: Any, as_json: bool, table: str) -> None:
    print(json.dumps(data, indent=2, allow_nan=False) if as_json else table)
    sys.stdout.flush()  # a closed pipe shows here, inside main's handler, not at interpreter exit


def _aligned(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in [header, *rows]]
    return "\n".join(lines)


def _task(args: argparse.Namespace, name: str | None = None) -> Any:
    """The task named by ``--task`` (or ``name``), with the command's ``--set`` / ``--config-overlay``."""
    from invman.config import load_task

    return load_task(name or args.task, domains=args.domains or (), overlay=_overlay(args))


def _overlay(args: argparse.Namespace) -> dict[str, Any]:
    from invman.config import merge_overlay, read_overlay, setting_overlay

    overlay: dict[str, Any] = {}
    if getattr(args, "config_overlay", None):
        overlay = read_overlay(args.config_overlay)
    return merge_overlay(overlay, setting_overlay(getattr(args, "set", None) or []))


def cmd_ground(args: argparse.Namespace) -> int:
    from grounding import ground_atoms
    from invman.sim.forward import run_skill
    from invman.sim.primitives import Primitives
    from invman.sim.world import World

    config = _task(args)
    if args.after:
        config.skill(args.after)
    world = World(config)
    try:
        scene = world.reset(args.seed)
        if args.after:
            run_skill(Primitives(world), config, args.after)
            scene = world.scene()
    finally:
        world.close()
    atoms = ground_atoms(scene, config.predicates)
    data = {"atoms": [{"atom": a.atom, "score": round(a.score, 4), "margin": round(a.margin, 6)} for a in atoms]}
    rows = [[a.atom, f"{a.score:.4f}", f"{a.margin:+.4f}"] for a in atoms]
    _print(data, args.json, _aligned(rows, ["atom", "score", "margin"]))
    return 0


def cmd_demos(args: argparse.Namespace) -> int:
    from invman.atomic import check_writable
    from invman.demos import save_demos
    from invman.sim.forward import record_demos

    config = _task(args)
    check_writable(args.out)
    if args.skill:
        config.skill(args.skill)
    demos = record_demos(config, args.n, args.seed, skill=args.skill)
    path = save_demos(args.out, config.name, demos)
    ok = sum(bool(d.success) for d in demos)
    print(f"wrote {len(demos)} demos of {demos[0].skill} to {path} ({ok} successful)")
    return 0


def _extraction(args: argparse.Namespace, demos_file: str | Path, skill: str | None, task_name: str | None) -> Any:
    from invman.demos import load_demos
    from invman.extraction import extract_operator

    task, demos = load_demos(demos_file)
    config = _task(args, task_name or task)
    skill = skill or demos[0].skill
    order = [p.name for p in config.skill(skill)] if skill in config.skills else None
    return config, demos, extract_operator(demos, config.predicates, skill, config.extraction_theta, order)


def cmd_extract(args: argparse.Namespace) -> int:
    _, _, extraction = _extraction(args, args.demos, args.skill, args.task)
    rows = [
        [e.to_dict()["atom"], f"{e.start_mean:.3f} ± {e.start_std:.3f}", f"{e.end_mean:.3f} ± {e.end_std:.3f}", e.role]
        for e in extraction.evidence
    ]
    table = extraction.operator.strips_str() + "\n\n" + _aligned(rows, ["atom", "start score", "end score", "role"])
    _print(extraction.to_dict(), args.json, table)
    return 0


def cmd_emit(args: argparse.Namespace) -> int:
    from invman.inverse import inverse_target
    from invman.pddl.emit import emit, inverse_task
    from invman.pipeline import recorded_demos_path

    task_config = _task(args)
    demos_file = args.demos or recorded_demos_path(task_config)
    config, demos, extraction = _extraction(args, demos_file, task_config.forward_skill, args.task)
    state = demos[0].end  # the post-forward state of the first demo
    target = inverse_target(extraction.operator, dict(extraction.binding), config.predicates)
    task = inverse_task(
        config.name,
        config.primitives_pddl,
        config.predicates,
        extraction.operator,
        dict(extraction.binding),
        state,
        target,
        config.handoff.theta,
    )
    files = emit(
        task,
        state,
        args.out,
        negations=args.negations,
        extra={"task": config.name, "operator": extraction.to_dict(), "inverse_target": target.strs()},
    )
    for kind, path in files.items():
        print(f"{kind:9s} {path}")
    return 0


def cmd_planners(args: argparse.Namespace) -> int:
    from invman.planners.registry import list_planners

    rows = list_planners()
    table = _aligned(
        [[str(r["name"]), "yes" if r["available"] else "no", str(r["why"])] for r in rows],
        ["planner", "available", "why"],
    )
    _print({"planners": rows}, args.json, table)
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    from invman.planners.registry import get_planner

    result = get_planner(args.planner).solve(args.domain, args.problem, timeout_s=args.timeout)
    data = result.to_dict()
    table = "\n".join(
        [f"planner {data['planner']}: {data['status']} in {data['time_s']:.3f} s"]
        + [f"  {i + 1}. {s}" for i, s in enumerate(data["plan"])]
        + (
            [f"unreachable (left for the residual learner): {', '.join(data['unreachable'])}"]
            if data["unreachable"]
            else []
        )
    )
    _print(data, args.json, table)
    if result.status.value != "solved":
        print(f"invman plan: unsolvable: {args.planner} found no plan for {args.problem}", file=sys.stderr)
        return 1
    return 0


def _refine(config: Any, world: Any, target: Any, model: Any, seed: int, radius: float) -> dict[str, Any]:
    """Perturb the handoff by the episode's offset, run the residual policy, report the end."""
    from invman.evaluation.methods import episode_offset
    from invman.residual.env import episode_from_here
    from invman.residual.policy import acting, rollout

    offset = episode_offset(seed, radius)
    env, obs, info = episode_from_here(config, world, target, offset)
    start_mm = info["distance_mm"]
    split = dict(zip(env.literal_names, env.active_mask.tolist(), strict=True))
    info, steps = rollout(env, obs, acting(model))
    literals = dict(zip(env.literal_names, info["literals_hold"], strict=True))
    return {
        "residual_steps": steps,
        "perturbation_mm": [round(float(v) * 1000, 2) for v in offset],
        "perturbed_distance_mm": round(start_mm, 3),
        "residual_fence": [k for k, active in split.items() if not active],
        "residual_active": [k for k, active in split.items() if active],
        "final_distance_mm": round(info["distance_mm"], 3),
        "success": info["success"],
        "fence_violations": info["fence_violations"],
        "final_literals": literals,
    }


def _run_table(summary: dict[str, Any]) -> str:
    rows = [[s["step"], "ok" if s["success"] else "FAILED", str(s["steps"]), s["reason"]] for s in summary["steps"]]
    lines = [_aligned(rows, ["step", "result", "sim steps", "why it stopped"]), "", "at the handoff:"]
    lines += [
        f"  {k:22s} {'holds' if v['holds'] else 'FAILS'}  margin {v['margin']:+.4f}"
        for k, v in summary["literals"].items()
    ]
    lines += [
        f"  fence  {summary['fence']}",
        f"  active {summary['active']}",
        f"  valid {summary['valid']} after {summary['retries']} retries; "
        f"object {summary['handoff_distance_mm']:.2f} mm from its source pose",
    ]
    if "residual_steps" in summary:
        lines += [
            f"residual: handoff perturbed by {summary['perturbation_mm']} mm "
            f"({summary['perturbed_distance_mm']:.1f} mm from the source pose): active {summary['residual_active']}, "
            f"{summary['residual_steps']} policy steps",
            *(f"  {k:22s} {'holds' if v else 'FAILS'}" for k, v in summary["final_literals"].items()),
        ]
    lines.append(f"final: {summary['final_distance_mm']:.2f} mm from the source pose; success {summary['success']}")
    return "\n".join(lines)


def cmd_run(args: argparse.Namespace) -> int:
    from invman.pipeline import forward_operator, prefix_summary, run_prefix, target_for
    from invman.planners.registry import get_planner
    from invman.residual.env import observation_space_for
    from invman.residual.policy import load_policy
    from invman.sim.world import World

    config = _task(args)
    get_planner(args.planner)
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    # the policy is checked before any simulation
    model = load_policy(args.policy, observation_space_for(config, target)) if args.policy else None
    world = World(config)
    try:
        prefix = run_prefix(config, world, args.seed, args.planner, extraction, target, workdir=args.out)
        summary = prefix_summary(world, prefix)
        summary["handoff_distance_mm"] = summary["final_distance_mm"]
        if model is not None:
            radius = config.residual.perturbation if args.perturbation is None else args.perturbation
            summary.update(_refine(config, world, target, model, args.seed, radius))
    finally:
        world.close()
    _print(summary, args.json, _run_table(summary))
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from invman.evaluation.figures import learning_curve_png
    from invman.residual.train import train

    config = _task(args)
    summary = train(
        config,
        args.steps,
        args.seed,
        args.out,
        reward=args.reward,
        resume_run=args.resume,
        prefix=not args.no_prefix,
        overlay=_overlay(args),
    )
    curve = summary.pop("curve")
    label = args.reward if not args.no_prefix else "rl_only"
    learning_curve_png({label: curve}, Path(args.out) / "learning_curve.png")
    print(
        json.dumps(summary, indent=2, allow_nan=False)
        if args.json
        else f"trained {summary['steps']} steps in {summary['wall_s']} s -> {Path(args.out) / 'policy.zip'}"
    )
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    from invman.atomic import check_writable
    from invman.evaluation.methods import evaluate, summarise, write_evaluation
    from invman.options import parse_seeds

    config = _task(args)
    seeds = parse_seeds(args.seeds)
    if args.out:
        check_writable(args.out)
    results = evaluate(config, args.method, seeds, policy=args.policy, planner=args.planner)
    summary = write_evaluation(args.out, args.method, results) if args.out else summarise(args.method, results)
    table = (
        f"{summary['method']}: n={summary['n']}  distance {summary['distance_mm_mean']:.2f} ± {summary['distance_mm_std']:.2f} mm  "
        f"success@1cm {summary['success_at_1cm'] * 100:.1f} %  fence violations {summary['fence_violations'] * 100:.1f} %  "
        f"wall {summary['wall_s']:.0f} s"
    )
    _print(summary, args.json, table)
    return 0


def cmd_select(args: argparse.Namespace) -> int:
    from invman.residual.selection import copy_best, validate

    results = validate(_task(args), args.policies, args.episodes, handoffs=args.handoffs)
    rows = [
        [
            r["policy"],
            f"{100 * r['success']:.1f} %",
            f"{r['distance_mm']:.2f}",
            f"{100 * r['fence_violation_rate']:.1f} %",
        ]
        for r in results
    ]
    table = _aligned(rows, ["policy", "success @ 1 cm", "distance (mm)", "fence violations"])
    if args.copy_to:
        table += f"\ncopied {results[0]['policy']} -> {copy_best(results, args.copy_to)}"
    _print({"ranked": results, "copied_to": args.copy_to}, args.json, table)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from invman.evaluation.report import write_report

    print(f"wrote {write_report(args.run_dir)}")
    return 0


def cmd_tasks(args: argparse.Namespace) -> int:
    from invman.config import load_task, task_folders

    tasks: list[dict[str, Any]] = []
    for name, folder in task_folders(args.domains or ()).items():
        config = load_task(folder)
        tasks.append(
            {
                "name": name,
                "env_id": config.env_id,
                "objects": [o.name for o in config.objects],
                "skills": sorted(config.skills),
                "path": str(folder),
            }
        )
    rows = [
        [str(t["name"]), str(t["env_id"]), ", ".join(t["objects"]), ", ".join(t["skills"]), str(t["path"])]
        for t in tasks
    ]
    _print({"tasks": tasks}, args.json, _aligned(rows, ["task", "env", "objects", "skills", "folder"]))
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with the house's error shape: one line on stderr, exit 2."""

    def error(self, message: str) -> NoReturn:
        # "argument --steps: --steps must lie in ..." -> "--steps must lie in ..."
        message = re.sub(r"^argument (\S+): \1 ", r"\1 ", message)
        self.exit(2, f"{self.prog}: error: {message}\n")


def _checked(parse: Any, *bounds: Any) -> Any:
    """An argparse ``type`` from an ``invman.options`` parser (its ConfigError becomes argparse's error)."""

    def convert(text: str) -> Any:
        try:
            return parse(text, *bounds)
        except ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    return convert


SEED = _checked(parse_seed)
TIMEOUT = _checked(parse_number, "--timeout", 0.0, 86_400.0, False)
PERTURBATION = _checked(parse_number, "--perturbation", 0.0, 0.2)


def _count(what: str, highest: int = MAX_EPISODES) -> Any:
    return _checked(parse_count, what, 1, highest)


def _add_task_options(p: argparse.ArgumentParser, required: bool = True) -> None:
    p.add_argument("--task", required=required, help="a task name (see invman tasks) or a task folder")
    p.add_argument("--set", action="append", metavar="KEY=VALUE", help="override a task.toml setting (repeatable)")
    p.add_argument("--config-overlay", metavar="FILE", help="a TOML file laid over the task's task.toml")


def build_parser() -> argparse.ArgumentParser:
    """The argparse tree of every subcommand."""
    from invman.evaluation.methods import METHODS
    from invman.planners.registry import NAME_FORMS
    from invman.residual.reward import REWARDS

    parser = _Parser(prog="invman", description="Learn to undo robot skills.", epilog=EXIT_CODES)
    parser.add_argument(
        "--domains", action="append", metavar="DIR", help="a folder of task folders, searched before the shipped ones"
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("ground", help="every ground atom with score and margin")
    _add_task_options(p)
    p.add_argument("--seed", type=SEED, required=True)
    p.add_argument("--after", help="run this skill of the task first (e.g. push)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_ground)

    p = sub.add_parser("demos", help="record forward-skill demonstrations")
    _add_task_options(p)
    p.add_argument("-n", type=_count("-n", 10_000), required=True)
    p.add_argument("--seed", type=SEED, required=True)
    p.add_argument("--skill", help="default: the task's forward skill")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_demos)

    p = sub.add_parser("extract", help="STRIPS operator + evidence from demos")
    p.add_argument("demos")
    p.add_argument("--skill", help="default: the skill the demos record")
    _add_task_options(p, required=False)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_extract)

    p = sub.add_parser("emit", help="write domain.pddl, problem.pddl and bindings.json")
    _add_task_options(p)
    p.add_argument("--demos", help="default: the task's generated/demos.json")
    p.add_argument("--out", required=True)
    p.add_argument("--negations", default="compile", choices=["compile", "keep"])
    p.set_defaults(func=cmd_emit)

    p = sub.add_parser("planners", help="every planner name, available or why not")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_planners)

    p = sub.add_parser("plan", help="validated plan for PDDL files", epilog=EXIT_CODES)
    p.add_argument("domain")
    p.add_argument("problem")
    p.add_argument("--planner", default="bfs", help=f"one of {', '.join(NAME_FORMS)}")
    p.add_argument("--timeout", type=TIMEOUT, default=60.0, help="seconds, > 0")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("run", help="one plan-then-refine episode")
    _add_task_options(p)
    p.add_argument("--seed", type=SEED, required=True)
    p.add_argument("--planner", default="bfs", help=f"one of {', '.join(NAME_FORMS)}")
    p.add_argument("--out", help="keep the emitted PDDL files here")
    p.add_argument("--policy", help="residual policy (.zip) to run after the plan")
    p.add_argument("--perturbation", type=PERTURBATION, help="handoff perturbation radius in m, [0, 0.2]")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("train", help="train the residual policy")
    _add_task_options(p)
    p.add_argument("--steps", type=_count("--steps", 10**8), required=True)
    p.add_argument("--seed", type=SEED, required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--reward", default="ours", choices=sorted(REWARDS))
    p.add_argument("--resume", action="store_true")
    p.add_argument("--no-prefix", action="store_true", help="rl_only baseline: start from the post-forward state")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("eval", help="evaluate a method on held-out seeds")
    _add_task_options(p)
    p.add_argument("--method", required=True, choices=list(METHODS))
    p.add_argument("--seeds", required=True, help="A:B means A, A+1, ..., B-1")
    p.add_argument("--policy")
    p.add_argument("--planner", default="bfs", help=f"one of {', '.join(NAME_FORMS)}")
    p.add_argument("--out", help="also write per-episode results as JSON here")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_eval)

    p = sub.add_parser("select", help="rank trained policies on validation episodes from the training handoffs")
    _add_task_options(p)
    p.add_argument("--policies", nargs="+", required=True)
    p.add_argument("--episodes", type=_count("--episodes", 100_000), default=100)
    p.add_argument("--handoffs", help="a training run's handoffs.pt (skips making them)")
    p.add_argument("--copy-to", help="copy the best policy here (e.g. domains/pushcube/policy.zip)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_select)

    p = sub.add_parser("report", help="RUN_DIR/REPORT.md + PNG figures from a run folder")
    p.add_argument("run_dir")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("tasks", help="the task folders found (shipped and the user's)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_tasks)
    return parser


def _interrupt_on_sigterm() -> None:
    """SIGTERM ends a run as Ctrl-C does: checkpoints and temporary files are handled on the way out."""

    def handler(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    try:
        signal.signal(signal.SIGTERM, handler)
    except ValueError:  # not the main thread (e.g. inside a test runner's worker)
        pass


def _os_error_line(exc: OSError) -> str:
    where = f" {exc.filename!r}" if exc.filename else ""
    return f"cannot use{where}: {exc.strerror or exc}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; user errors print one line and return 2."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a bad option (one line already printed)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    previous = signal.getsignal(signal.SIGTERM)
    _interrupt_on_sigterm()
    try:
        return int(args.func(args))
    except USER_ERRORS as exc:
        print(f"invman {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except UnicodeDecodeError as exc:
        print(f"invman {args.command}: error: an input file is not UTF-8 text ({exc.reason})", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader went away (``invman extract --json | head``): stop quietly, and keep the
        # interpreter's last flush of stdout from failing again
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (lives until exit)
        return 0
    except OSError as exc:
        print(f"invman {args.command}: error: {_os_error_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"invman {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
