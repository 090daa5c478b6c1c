"""The ``invman`` command line; ``main(argv)`` is testable and returns the exit code."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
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


def _refine(config: Any, world: Any, target: Any, policy: str, seed: int, radius: float) -> dict[str, Any]:
    """Perturb the handoff by the episode's offset, run the residual policy, report the end."""
    from invman.evaluation.methods import episode_offset, load_policy, residual_episode

    offset = episode_offset(seed, radius)
    env, obs, info = residual_episode(config, world, target, offset)
    model = load_policy(policy, env)
    start_mm = info["distance_mm"]
    split = dict(zip(env.literal_names, env.active_mask.tolist(), strict=True))
    for _ in range(config.residual.episode_steps):
        action, _ = model.predict(obs, deterministic=True)
        obs, _, _, _, info = env.step(action)
    literals = dict(zip(env.literal_names, info["literals_hold"], strict=True))
    return {
        "residual_steps": config.residual.episode_steps,
        "perturbation_mm": [round(float(v) * 1000, 2) for v in offset],
        "perturbed_distance_mm": round(start_mm, 3),
        "residual_fence": [k for k, active in split.items() if not active],
        "residual_active": [k for k, active in split.items() if active],
        "final_distance_mm": round(info["distance_mm"], 3),
        "success": info["success"],
        "fence_violations": info["fence_violations"],
        "final_literals": literals,
    }


def cmd_run(args: argparse.Namespace) -> int:
    from invman.config import load_task
    from invman.sim.episode import forward_operator, prefix_summary, run_prefix, target_for
    from invman.sim.world import World

    config = load_task(args.task)
    if args.policy and config.residual is None:
        raise ConfigError(f"task {config.name} has no [residual] section: --policy cannot be used")
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    world = World(config)
    try:
        prefix = run_prefix(config, world, args.seed, args.planner, extraction, target, workdir=args.out)
        summary = prefix_summary(config, world, prefix)
        summary["handoff_distance_mm"] = summary["final_distance_mm"]
        if args.policy and config.residual is not None:
            radius = config.residual.perturbation if args.perturbation is None else args.perturbation
            summary.update(_refine(config, world, target, args.policy, args.seed, radius))
    finally:
        world.close()
    rows = [[s["step"], "ok" if s["success"] else "FAILED", str(s["steps"]), s["reason"]] for s in summary["steps"]]
    lines = [_aligned(rows, ["step", "result", "sim steps", "why it stopped"]), "", "at the handoff:"]
    lines += [
        f"  {k:22s} {'holds' if v['holds'] else 'FAILS'}  margin {v['margin']:+.4f}"
        for k, v in summary["literals"].items()
    ]
    lines += [
        f"  fence  {summary['fence']}",
        f"  active {summary['active']}",
        f"  valid {summary['valid']} after {summary['retries']} retries; cube {summary['handoff_distance_mm']:.2f} mm from src",
    ]
    if "residual_steps" in summary:
        lines += [
            f"residual: handoff perturbed by {summary['perturbation_mm']} mm "
            f"({summary['perturbed_distance_mm']:.1f} mm from src): active {summary['residual_active']}, "
            f"{summary['residual_steps']} policy steps",
            *(f"  {k:22s} {'holds' if v else 'FAILS'}" for k, v in summary["final_literals"].items()),
        ]
    lines.append(f"final: cube {summary['final_distance_mm']:.2f} mm from src; success {summary['success']}")
    table = "\n".join(lines)
    _print(summary, args.json, table)
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    from invman.config import load_task
    from invman.residual.train import train

    config = load_task(args.task)
    summary = train(
        config, args.steps, args.seed, args.out, reward=args.reward, resume=args.resume, prefix=not args.no_prefix
    )
    print(
        json.dumps(summary, indent=2)
        if args.json
        else f"trained {summary['steps']} steps in {summary['wall_s']} s -> {Path(args.out) / 'policy.zip'}"
    )
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    from invman.config import load_task
    from invman.evaluation.methods import evaluate, summarise, write_evaluation
    from invman.seeds import parse_seeds

    config = load_task(args.task)
    results = evaluate(config, args.method, parse_seeds(args.seeds), policy=args.policy, planner=args.planner)
    summary = write_evaluation(args.out, args.method, results) if args.out else summarise(args.method, results)
    table = (
        f"{summary['method']}: n={summary['n']}  distance {summary['distance_mm_mean']:.2f} ± {summary['distance_mm_std']:.2f} mm  "
        f"success@1cm {summary['success_at_1cm'] * 100:.1f} %  fence violations {summary['fence_violations'] * 100:.1f} %  "
        f"wall {summary['wall_s']:.0f} s"
    )
    _print(summary, args.json, table)
    return 0


def cmd_select(args: argparse.Namespace) -> int:
    from invman.config import load_task
    from invman.residual.select import copy_best, validate

    results = validate(load_task(args.task), args.policies, args.episodes, handoffs=args.handoffs)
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
    p.add_argument("--policy", help="residual policy (.zip) to run after the plan")
    p.add_argument("--perturbation", type=float, help="handoff perturbation radius in m (default: the task's)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("train", help="train the residual SAC policy")
    p.add_argument("--task", required=True)
    p.add_argument("--steps", type=int, required=True)
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--reward", default="ours", choices=["ours", "two_sided", "unbounded"])
    p.add_argument("--resume", action="store_true")
    p.add_argument("--no-prefix", action="store_true", help="rl_only baseline: start from the post-forward state")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser("eval", help="evaluate a method on held-out seeds")
    p.add_argument("--task", required=True)
    p.add_argument(
        "--method", required=True, choices=["prefix", "random", "ours", "rewind", "rl_only", "replan", "scripted"]
    )
    p.add_argument("--seeds", required=True, help="A:B means A, A+1, ..., B-1")
    p.add_argument("--policy")
    p.add_argument("--planner", default="bfs")
    p.add_argument("--out", help="also write per-episode results as JSON here")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_eval)

    p = sub.add_parser("select", help="rank trained policies on validation episodes from the training handoffs")
    p.add_argument("--task", required=True)
    p.add_argument("--policies", nargs="+", required=True)
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--handoffs", help="a training run's handoffs.pt (skips making them)")
    p.add_argument("--copy-to", help="copy the best policy here (e.g. domains/pushcube/policy.zip)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_select)

    p = sub.add_parser("report", help="RUN_DIR/REPORT.md + PNG figures from a run folder")
    p.add_argument("run_dir")
    p.set_defaults(func=cmd_report)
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
