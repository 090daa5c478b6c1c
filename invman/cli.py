"""The ``invman`` command line; ``main(argv)`` is testable and returns the exit code."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

from invman.errors import USER_ERRORS, ConfigError


def _print(data: Any, as_json: bool, table: str) -> None:
    print(json.dumps(data, indent=2) if as_json else table)


def _aligned(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in [header, *rows]]
    return "\n".join(lines)


def cmd_ground(args: argparse.Namespace) -> int:
    from grounding import ground_atoms
    from invman.config import load_task
    from invman.sim.forward import run_skill
    from invman.sim.primitives import Primitives
    from invman.sim.world import World

    config = load_task(args.task)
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
    from invman.config import load_task
    from invman.demos import save_demos
    from invman.sim.forward import record_demos

    config = load_task(args.task)
    demos = record_demos(config, args.n, args.seed, skill=args.skill)
    path = save_demos(args.out, config.name, demos)
    ok = sum(bool(d.success) for d in demos)
    print(f"wrote {len(demos)} demos of {demos[0].skill} to {path} ({ok} successful)")
    return 0


def _extraction(demos_file: str, skill: str, task_name: str | None) -> Any:
    from invman.config import load_task
    from invman.demos import load_demos
    from invman.extraction import extract_operator

    task, demos = load_demos(demos_file)
    config = load_task(task_name or task)
    order = [p.name for p in config.skill(skill)] if skill in config.skills else None
    return config, extract_operator(demos, config.predicates, skill, config.extraction_theta, order)


def cmd_extract(args: argparse.Namespace) -> int:
    _, extraction = _extraction(args.demos, args.skill, args.task)
    rows = [
        [e.to_dict()["atom"], f"{e.start_mean:.3f} ± {e.start_std:.3f}", f"{e.end_mean:.3f} ± {e.end_std:.3f}", e.role]
        for e in extraction.evidence
    ]
    table = extraction.operator.strips_str() + "\n\n" + _aligned(rows, ["atom", "start score", "end score", "role"])
    _print(extraction.to_dict(), args.json, table)
    return 0


def cmd_emit(args: argparse.Namespace) -> int:
    from invman.config import load_task
    from invman.demos import load_demos
    from invman.inverse import inverse_target
    from invman.pddl.emit import emit, inverse_task
    from invman.sim.episode import demos_path

    demos_file = args.demos or str(demos_path(load_task(args.task)))
    config, extraction = _extraction(demos_file, load_task(args.task).forward_skill, args.task)
    _, demos = load_demos(demos_file)
    state = demos[0].end  # the post-forward state of the first demo
    target = inverse_target(extraction.operator, dict(extraction.binding), config.predicates)
    task = inverse_task(config, extraction.operator, dict(extraction.binding), state, target, config.handoff.theta)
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
    return 0 if result.status.value == "solved" else 1


def cmd_run(args: argparse.Namespace) -> int:
    from invman.config import load_task
    from invman.sim.episode import forward_operator, prefix_summary, run_prefix, target_for
    from invman.sim.world import World

    config = load_task(args.task)
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    world = World(config)
    try:
        prefix = run_prefix(config, world, args.seed, args.planner, extraction, target, workdir=args.out)
        summary = prefix_summary(config, world, prefix)
    finally:
        world.close()
    rows = [[s["step"], "ok" if s["success"] else "FAILED", str(s["steps"]), s["reason"]] for s in summary["steps"]]
    table = "\n".join(
        [_aligned(rows, ["step", "result", "sim steps", "why it stopped"]), ""]
        + [
            f"{k:22s} {'holds' if v['holds'] else 'FAILS'}  margin {v['margin']:+.4f}"
            for k, v in summary["literals"].items()
        ]
        + [
            f"fence  {summary['fence']}",
            f"active {summary['active']}",
            f"valid {summary['valid']} after {summary['retries']} retries; "
            f"cube {summary['final_distance_mm']:.2f} mm from src; success {summary['success']}",
        ]
    )
    _print(summary, args.json, table)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argparse tree of every subcommand."""
    parser = argparse.ArgumentParser(prog="invman", description="Learn to undo robot skills.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("ground", help="every ground atom with score and margin")
    p.add_argument("--task", required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--after", help="run this scripted skill first (e.g. push)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_ground)

    p = sub.add_parser("demos", help="record forward-skill demonstrations")
    p.add_argument("--task", required=True)
    p.add_argument("-n", type=int, required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--skill", help="default: the task's forward skill")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_demos)

    p = sub.add_parser("extract", help="STRIPS operator + evidence from demos")
    p.add_argument("demos")
    p.add_argument("--skill", required=True)
    p.add_argument("--task", help="default: the task named in the demo file")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_extract)

    p = sub.add_parser("emit", help="write domain.pddl, problem.pddl and bindings.json")
    p.add_argument("--task", required=True)
    p.add_argument("--demos", help="default: the task's domains/<task>/generated/demos.json")
    p.add_argument("--out", required=True)
    p.add_argument("--negations", default="compile", choices=["compile", "keep"])
    p.set_defaults(func=cmd_emit)

    p = sub.add_parser("planners", help="every planner name, available or why not")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_planners)

    p = sub.add_parser("plan", help="validated plan for PDDL files")
    p.add_argument("domain")
    p.add_argument("problem")
    p.add_argument("--planner", default="bfs")
    p.add_argument("--timeout", type=float, default=60.0)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("run", help="one plan-then-refine episode")
    p.add_argument("--task", required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--planner", default="bfs")
    p.add_argument("--out", help="keep the emitted PDDL files here")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; user errors print one line and return 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if getattr(args, "n", 1) is not None and getattr(args, "n", 1) < 1:
            raise ConfigError(f"-n must be >= 1, got {args.n}")
        return int(args.func(args))
    except USER_ERRORS as exc:
        print(f"invman {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"invman {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
