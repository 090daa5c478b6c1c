"""One function a subcommand: each reads its checked options, calls the library, prints a table or JSON."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def _print(data: Any, as_json: bool, table: str) -> None:
    print(json.dumps(data, indent=2, allow_nan=False) if as_json else table)
    sys.stdout.flush()  # a closed pipe shows here, inside main's handler, not at interpreter exit


def _aligned(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in [header, *rows]]
    return "\n".join(lines)


def _task(args: argparse.Namespace, name: str | None = None) -> Any:
    """The task named by ``--task`` (or ``name``), with the command's ``--set`` / ``--config-overlay``."""
    from invman.tasks.config import load_task

    return load_task(name or args.task, domains=args.domains or (), overlay=_overlay(args))


def _overlay(args: argparse.Namespace) -> dict[str, Any]:
    from invman.tasks.overrides import merge_overlay, read_overlay, setting_overlay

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
    from invman.runtime.atomic import check_writable
    from invman.sim.forward import record_demos
    from invman.tasks.demos import save_demos

    config = _task(args)
    check_writable(args.out)
    if args.skill:
        config.skill(args.skill)
    demos = record_demos(config, args.n, args.seed, skill=args.skill)
    path = save_demos(args.out, config.name, demos)
    ok = sum(bool(d.success) for d in demos)
    skills = "+".join(dict.fromkeys(d.skill for d in demos))
    print(f"wrote {len(demos)} demos of {skills} to {path} ({ok} successful)")
    return 0


def _extraction(args: argparse.Namespace, demos_file: str | Path, skill: str | None, task_name: str | None) -> Any:
    from invman.api import extract
    from invman.tasks.demos import load_demos

    task, _ = load_demos(demos_file)
    return extract(_task(args, task_name or task), demos_file, skill)


def cmd_extract(args: argparse.Namespace) -> int:
    extraction = _extraction(args, args.demos, args.skill, args.task)

    def evidence(step: Any) -> str:
        rows = [
            [
                e.to_dict()["atom"],
                f"{e.start_mean:.3f} ± {e.start_std:.3f}",
                f"{e.end_mean:.3f} ± {e.end_std:.3f}",
                e.role,
            ]
            for e in step.evidence
        ]
        return step.operator.strips_str() + "\n\n" + _aligned(rows, ["atom", "start score", "end score", "role"])

    if extraction.steps:
        parts = [f"step {i + 1}: {evidence(step)}" for i, step in enumerate(extraction.steps)]
        table = "\n\n".join(
            [*parts, "the sequence (STRIPS composition of the steps):\n" + extraction.operator.strips_str()]
        )
    else:
        table = evidence(extraction)
    _print(extraction.to_dict(), args.json, table)
    return 0


def cmd_fit(args: argparse.Namespace) -> int:
    from invman.api import fit
    from invman.runtime.atomic import check_not_an_input, check_writable, write_text

    if args.out:  # refused before any demo is recorded
        check_writable(
            check_not_an_input(args.out, args.demos, args.primitive_demos, args.config_overlay, what="--out")
        )
    report = fit(_task(args), args.demos, args.primitive_demos, args.min_examples, progress=not args.json)
    counts = [
        [name, str(f.positives), str(f.negatives), ", ".join(f"{n} by {why}" for why, n in f.sources.items()) or "-"]
        for name, f in report.fits.items()
    ]
    table = "\n\n".join(
        [
            _aligned(report.rows(), ["predicate", "parameter", "fitted", "hand-set", "evidence"]),
            _aligned(counts, ["predicate", "holds", "does not", "labelled"]),
        ]
    )
    if args.out:
        write_text(args.out, report.overlay())
        table += f"\n\nwrote {args.out}: pass it as --config-overlay {args.out}"
    elif not args.json:
        table += "\n\n" + report.overlay()
    _print(report.to_dict(), args.json, table)
    return 0


def cmd_emit(args: argparse.Namespace) -> int:
    from invman.api import emit

    for kind, path in emit(_task(args), args.out, demos=args.demos, negations=args.negations).items():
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
    from invman.api import plan
    from invman.runtime.atomic import check_not_an_input, check_writable, write_text

    if args.plan_file:
        check_not_an_input(args.plan_file, args.domain, args.problem, what="--plan-file")
        check_writable(args.plan_file)  # before the search, not after it
    result = plan(args.domain, args.problem, args.planner, timeout_s=args.timeout)
    data = result.to_dict()
    if args.plan_file and result.status.value == "solved":
        write_text(args.plan_file, result.ipc_text())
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


def _run_table(summary: dict[str, Any]) -> str:
    rows = [[s["step"], "ok" if s["success"] else "FAILED", str(s["steps"]), s["reason"]] for s in summary["steps"]]
    lines = [_aligned(rows, ["step", "result", "sim steps", "why it stopped"]), "", "at the handoff:"]
    lines += [
        f"  {k:22s} {'holds' if v['holds'] else 'FAILS'}  margin {v['margin']:+.4f}"
        + ("  (waived: it held before the skill)" if k in summary["waived"] else "")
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


def _policies_act_as_set(args: argparse.Namespace, policies: list[str]) -> None:
    """A policy acts as its file records (base, scale); a --set or overlay that asks for another base or
    scale is refused naming both, rather than silently overruled."""
    from invman.errors import PolicyError
    from invman.residual.policy import stored_data

    asked = _overlay(args).get("residual", {})
    for path in policies:
        if not Path(path).is_file():
            continue  # named by the loader
        record = stored_data(Path(path))
        for key in ("base", "residual_scale"):
            if key in asked and key in record and asked[key] != record[key]:
                raise PolicyError(
                    f"policy {path} acts with {key} {record[key]!r}, the settings ask for {asked[key]!r}; "
                    f"drop the --set (a policy acts as it was trained) or give a policy trained so"
                )


def cmd_run(args: argparse.Namespace) -> int:
    from invman.api import run_episode

    if args.policy:
        _policies_act_as_set(args, [args.policy])
    summary = run_episode(
        _task(args), args.seed, args.planner, args.policy, args.perturbation, args.out, args.video, args.strip
    )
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
    choice, steps = summary.get("choice"), summary["chosen_eval"]["steps"]
    if choice and choice["policy"] == "policy_last.zip":
        chosen = f"the last policy, no worse than the best periodic one on {choice['episodes']} validation episodes"
    else:
        judged = f", better than the last on {choice['episodes']} validation episodes" if choice else ""
        chosen = f"the best periodic policy, at {steps} steps{judged}; the last: policy_last.zip"
    print(
        json.dumps(summary, indent=2, allow_nan=False)
        if args.json
        else f"trained {summary['steps']} steps in {summary['wall_s']} s -> {Path(args.out) / 'policy.zip'} ({chosen})"
    )
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    from invman.evaluation.methods import check_evaluation, evaluate, summarise, write_evaluation
    from invman.planners.registry import get_planner
    from invman.runtime.atomic import check_writable
    from invman.runtime.options import parse_seeds

    config = _task(args)
    seeds = parse_seeds(args.seeds)
    planner = get_planner(args.planner)  # the name looked up once, here at the edge
    if args.policy:
        _policies_act_as_set(args, [args.policy])
    if args.out:
        check_writable(args.out)
    workers = _workers(args)
    from invman.errors import ConfigError

    if args.videos is not None and (workers != 1 or args.address):
        raise ConfigError(f"--videos {args.videos!r} records in this process; evaluate with --workers 1 to record")
    if workers == 1 and not args.address:
        results = evaluate(
            config,
            args.method,
            seeds,
            policy=args.policy,
            planner=planner,
            videos=args.videos,
            video_episodes=args.video_episodes,
        )
    else:
        from invman.evaluation.distributed import evaluate_distributed, policy_path

        check_evaluation(config, args.method, seeds, args.policy)  # before Ray starts
        results = evaluate_distributed(
            str(config.directory),
            args.method,
            seeds,
            policy_path(args.policy),
            args.planner,
            workers,
            args.address,
            overlay=_overlay(args),
        )
    summary = write_evaluation(args.out, args.method, results) if args.out else summarise(args.method, results)
    table = (
        f"{summary['method']}: n={summary['n']}  distance {summary['distance_mm_mean']:.2f} ± {summary['distance_mm_std']:.2f} mm  "
        f"success@1cm {summary['success_at_1cm'] * 100:.1f} %  fence violations {summary['fence_violations'] * 100:.1f} %  "
        f"wall {summary['wall_s']:.0f} s"
    )
    _print(summary, args.json, table)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from invman.evaluation.sweep import read_spec, run_sweep

    spec = read_spec(args.spec, domains=args.domains or ())
    report = run_sweep(spec, _workers(args), args.address)
    print(f"wrote {report}")
    return 0


def _workers(args: argparse.Namespace) -> int | None:
    from invman.evaluation.distributed import parse_workers

    return parse_workers(args.workers)


def cmd_select(args: argparse.Namespace) -> int:
    from invman.residual.selection import copy_best, validate
    from invman.runtime.atomic import check_not_an_input, check_writable

    _policies_act_as_set(args, args.policies)
    if args.copy_to:
        check_not_an_input(args.copy_to, *args.policies, args.handoffs, what="--copy-to")
        check_writable(args.copy_to)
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
    from invman.tasks.config import load_task
    from invman.tasks.search import task_folders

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
