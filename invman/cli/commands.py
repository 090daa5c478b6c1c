"""One function a subcommand: its checked options, one call of ``invman.api``, a table or JSON printed."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from invman import api


def _print(data: Any, as_json: bool, table: str) -> None:
    print(json.dumps(data, indent=2, allow_nan=False) if as_json else table)
    sys.stdout.flush()  # a closed pipe shows here, inside main's handler, not at interpreter exit


def _aligned(rows: list[list[str]], header: list[str]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in [header, *rows]]
    return "\n".join(lines)


def _task(args: argparse.Namespace, name: str | None = None) -> Any:
    """The task named by ``--task`` (or ``name``), with the command's ``--set`` / ``--config-overlay``."""
    return api.load_task(
        name or args.task,
        overrides=getattr(args, "set", None) or [],
        domains=args.domains or (),
        config_overlay=getattr(args, "config_overlay", None),
    )


def cmd_ground(args: argparse.Namespace) -> int:
    atoms = api.ground(_task(args), args.seed, after=args.after)
    data = {"atoms": [{"atom": a.atom, "score": round(a.score, 4), "margin": round(a.margin, 6)} for a in atoms]}
    rows = [[a.atom, f"{a.score:.4f}", f"{a.margin:+.4f}"] for a in atoms]
    _print(data, args.json, _aligned(rows, ["atom", "score", "margin"]))
    return 0


def cmd_demos(args: argparse.Namespace) -> int:
    demos = api.record_demos(_task(args), args.n, args.seed, skill=args.skill, out=args.out)
    ok = sum(bool(d.success) for d in demos)
    skills = "+".join(dict.fromkeys(d.skill for d in demos))
    print(f"wrote {len(demos)} demos of {skills} to {args.out} ({ok} successful)")
    return 0


def cmd_extract(args: argparse.Namespace) -> int:
    extraction = api.extract(_task(args, args.task or api.demos_task(args.demos)), args.demos, args.skill)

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
    report = api.fit(
        _task(args), args.demos, args.primitive_demos, args.min_examples, progress=not args.json, out=args.out
    )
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
        table += f"\n\nwrote {args.out}: pass it as --config-overlay {args.out}"
    elif not args.json:
        table += "\n\n" + report.overlay()
    _print(report.to_dict(), args.json, table)
    return 0


def cmd_emit(args: argparse.Namespace) -> int:
    for kind, path in api.emit(_task(args), args.out, demos=args.demos, negations=args.negations).items():
        print(f"{kind:9s} {path}")
    return 0


def cmd_planners(args: argparse.Namespace) -> int:
    rows = api.list_planners()
    table = _aligned(
        [[str(r["name"]), "yes" if r["available"] else "no", str(r["why"])] for r in rows],
        ["planner", "available", "why"],
    )
    _print({"planners": rows}, args.json, table)
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    result = api.plan(args.domain, args.problem, args.planner, timeout_s=args.timeout, plan_file=args.plan_file)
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


def cmd_run(args: argparse.Namespace) -> int:
    summary = api.run_episode(
        _task(args), args.seed, args.planner, args.policy, args.perturbation, args.out, args.video, args.strip
    )
    _print(summary, args.json, _run_table(summary))
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    if args.no_prefix:  # the old spelling, accepted for one release
        print("invman train: --no-prefix is now spelled --rl-only", file=sys.stderr)
    rl_only = args.rl_only or args.no_prefix
    summary = api.train(
        _task(args), args.steps, args.seed, args.out, reward=args.reward, resume=args.resume, prefix=not rl_only
    )
    summary.pop("curve")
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
    from invman.runtime.options import parse_seeds, parse_workers

    summary = api.evaluate(
        _task(args),
        args.method,
        parse_seeds(args.seeds),
        policy=args.policy,
        planner=args.planner,
        progress=True,
        out=args.out,
        videos=args.videos,
        video_episodes=args.video_episodes,
        workers=parse_workers(args.workers),
        address=args.address,
    )
    summary = {k: v for k, v in summary.items() if k != "episodes"}  # they are in --out's file
    table = (
        f"{summary['method']}: n={summary['n']}  distance {summary['distance_mm_mean']:.2f} ± {summary['distance_mm_std']:.2f} mm  "
        f"success@1cm {summary['success_at_1cm'] * 100:.1f} %  fence violations {summary['fence_violations'] * 100:.1f} %  "
        + (
            f"yaw error {summary['yaw_error_deg_mean']:.1f} ± {summary['yaw_error_deg_std']:.1f} deg  "
            if "yaw_error_deg_mean" in summary
            else ""
        )
        + (
            "each object "
            + ", ".join(f"{obj} {mm:.2f}" for obj, mm in summary["distance_mm_by_object"].items())
            + " mm  "
            if "distance_mm_by_object" in summary
            else ""
        )
        + f"wall {summary['wall_s']:.0f} s"
    )
    _print(summary, args.json, table)
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from invman.runtime.options import parse_workers

    print(f"wrote {api.sweep(args.spec, parse_workers(args.workers), args.address, domains=args.domains or ())}")
    return 0


def cmd_select(args: argparse.Namespace) -> int:
    results = api.select(_task(args), args.policies, args.episodes, handoffs=args.handoffs, copy_to=args.copy_to)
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
        table += f"\ncopied {results[0]['policy']} -> {args.copy_to}"
    _print({"ranked": results, "copied_to": args.copy_to}, args.json, table)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    print(f"wrote {api.report(args.run_dir, domains=args.domains or ())}")
    return 0


def cmd_tasks(args: argparse.Namespace) -> int:
    found = api.list_tasks(args.domains or ())
    rows = [
        [str(t["name"]), str(t["env_id"]), ", ".join(t["objects"]), ", ".join(t["skills"]), str(t["path"])]
        for t in found
    ]
    _print({"tasks": found}, args.json, _aligned(rows, ["task", "env", "objects", "skills", "folder"]))
    return 0
