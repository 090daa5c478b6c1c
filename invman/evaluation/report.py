"""One command writes the report of a run folder: Markdown tables beside PNG figures.

A run folder holds ``eval/<label>.json`` files written by ``invman eval --out`` (label ``METHOD`` or
``METHOD-seedK`` for a trained method's training seed K) and ``train/<label>/`` folders written by
``invman train`` (train.json, curve.json). Everything in the report is read from those files.
Table 2 reads the reward variants trained like ours from RUN/eval. "Learned vs base" pairs every
trained method over a base with ``scripted`` (the base controller alone) episode by episode: the same
seed is the same forward run, plan and perturbation for both.
"""

from __future__ import annotations

import json
import os
import platform
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from invman.errors import ConfigError
from invman.evaluation.figures import (
    distance_histogram_png,
    learning_curve_png,
    method_of,
    paired_scatter_png,
    reward_shape_png,
    seed_curves_png,
    success_by_perturbation_png,
    yaw_error_histogram_png,
)
from invman.evaluation.fit_report import fitted_section
from invman.evaluation.run_files import read_json
from invman.evaluation.training_logs import training_diagnostics
from invman.runtime.atomic import write_text

# the paper's numbers, as data beside this module (its RL row is SAC from the reward alone)
_PAPER = json.loads((Path(__file__).with_name("paper.json")).read_text(encoding="utf-8"))
PAPER_TABLE1: dict[str, tuple[str, str]] = {label: (d, s) for label, (d, s) in _PAPER["table1"].items()}
PAPER_TABLE2: dict[str, str] = dict(_PAPER["table2"])
ABLATION_ROWS = ("two_sided", "unbounded", "ours")
PAIRED_ROWS = ("ours", "two_sided", "unbounded")  # trained over the base controller
NAMES = {
    "prefix": "Symbolic prefix (no RL)",
    "random": "Symbolic + random action",
    "ours": "**Symbolic + SAC residual over the restore base (shipped)**",
    "rewind": "Trajectory rewind",
    "rl_only": "RL only (no plan: SAC alone from where the forward skill leaves the scene)",
    "replan": "Symbolic + replan (invman, beyond the paper)",
    "scripted": "Symbolic + the base controller alone (ours without its residual)",
    "two_sided": "Fences with tanh (two-sided)",
    "unbounded": "Unbounded margin (no tanh)",
    "reward_alone": "**Symbolic + SAC alone (the paper's method: the reward alone, no base)**",
    "two_sided_alone": "Fences with tanh (two-sided), SAC alone",
    "unbounded_alone": "Unbounded margin (no tanh), SAC alone",
    "reward_alone_100k": "**Symbolic + SAC alone (the paper's method), at the variants' budget**",
}
# Table 2 as the paper ran it: each reward variant trained by SAC alone at one budget, ours at the
# variants' (sweeps/pushcube.toml: 100 000 steps; reward_alone has the whole 200 000) (row label ->
# the paper's row)
ALONE_ROWS = {"two_sided_alone": "two_sided", "unbounded_alone": "unbounded", "reward_alone_100k": "ours"}
# the training runs whose curves a row's "on the way" reads where the row has none of its own: the
# committed reward_alone_100k row is the shipped 200 000-step SAC-alone runs at the variants' budget
# (their 100 000-step checkpoints evaluated), the same learner trained the same way up to there
ALONE_RUNS = {"reward_alone_100k": "reward_alone"}


EVAL_FIELDS: dict[str, type] = {
    "n": int,
    "distance_mm_mean": float,
    "distance_mm_std": float,
    "success_at_1cm": float,
    "fence_violations": float,
}
EPISODE_FIELDS: dict[str, type] = {
    "distance_mm": float
}  # what every table reads; seed and success where a figure needs them


def _fields(path: Path, data: dict[str, Any], fields: dict[str, type], what: str) -> None:
    for name, kind in fields.items():
        value = data.get(name)
        numeric = kind in (int, float) and isinstance(value, int | float) and not isinstance(value, bool)
        if not (numeric or (kind is bool and isinstance(value, bool))):
            raise ConfigError(f"{path} is not {what}: {name} is {value!r}, a {kind.__name__} belongs there")


def _load_evals(run: Path) -> dict[str, list[dict[str, Any]]]:
    grouped: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for path in sorted((run / "eval").glob("*.json")):
        data = read_json(path, dict, "an evaluation (invman eval --out)")
        _fields(path, data, EVAL_FIELDS, "an evaluation (invman eval --out)")
        episodes = data.get("episodes", [])
        if not isinstance(episodes, list) or not all(isinstance(e, dict) for e in episodes):
            raise ConfigError(f"{path} is not an evaluation: its episodes are not a list of tables")
        for episode in episodes:
            _fields(path, episode, EPISODE_FIELDS, "an evaluation's episode")
        grouped[method_of(path.stem)].append(data)
    return grouped


def _cell(values: list[float], scale: float = 1.0, unit: str = "", digits: int = 1) -> str:
    arr = np.asarray(values, dtype=float) * scale
    if len(arr) == 1:
        return f"{arr[0]:.{digits}f}{unit}"
    return f"{arr.mean():.{digits}f} ± {arr.std():.{digits}f}{unit}"


def _row(label: str, runs: list[dict[str, Any]]) -> str:
    distance = (
        f"{runs[0]['distance_mm_mean']:.2f} ± {runs[0]['distance_mm_std']:.2f}"
        if len(runs) == 1
        else f"{_cell([r['distance_mm_mean'] for r in runs], digits=2)} (per-seed means)"
    )
    success = _cell([r["success_at_1cm"] for r in runs], 100, " %")
    fences = _cell([r["fence_violations"] for r in runs], 100, " %")
    n = f"{runs[0]['n']} × {len(runs)}" if len(runs) > 1 else str(runs[0]["n"])
    return f"| {NAMES.get(label, label)} | {distance} | {success} | {fences} | {n} |"


def _failing(runs: list[dict[str, Any]]) -> str:
    """How many episodes (of all seeds' evaluations) end with each literal of I(o) failing, most first."""
    counts: Counter[str] = Counter(name for r in runs for e in r.get("episodes", []) for name in e.get("failing", []))
    if not counts:
        return "none" if any(r.get("episodes") for r in runs) else "not recorded"
    return ", ".join(f"{name} {count}" for name, count in counts.most_common())


def _ablation_row(label: str, runs: list[dict[str, Any]], mark: str = "", paper: bool = True) -> str:
    """A Table 2 row: the method's cells, the paper's success (PushCube's only) and what failed at the end."""
    row = _row(label, runs)[:-1].replace("| ", f"| {mark}", 1)
    return row + f"| {PAPER_TABLE2.get(label, '—') if paper else '—'} | {_failing(runs)} |"


def _first(curve: list[dict[str, Any]], level: float) -> str:
    """The env steps (and wall seconds, where the curve has them) of the first evaluation at ``level``."""
    point = next((c for c in curve if c["success"] >= level), None)
    if point is None:
        return "not reached"
    return f"{point['steps']} ({point['wall_s']:.0f} s)" if "wall_s" in point else str(point["steps"])


TABLE1_ROWS = ("prefix", "random", "ours", "reward_alone", "rewind", "rl_only", "replan", "scripted")
NOT_IN_PAPER = {
    "rl_only": "not reported",
    "ours": "beyond the paper (a base)",
    "rewind": "inapplicable",
    "replan": "not in the paper",
    "scripted": "not in the paper",
}
TABLE2_HEADER = [
    "| Reward | Distance (mm) | Success @ 1 cm | Fence violations | episodes | paper: success | failing at the end (episodes) |",
    "|---|---|---|---|---|---|---|",
]


def _table1(evals: dict[str, list[dict[str, Any]]], paper: bool) -> list[str]:
    lines = [
        "## Table 1 — methods (±2 cm handoff perturbation, held-out seeds)",
        "",
        "| Method | Distance (mm, mean ± std) | Success @ 1 cm | Fence violations | episodes | paper: distance | paper: success |",
        "|---|---|---|---|---|---|---|",
    ]
    for label in TABLE1_ROWS:
        if label in evals:
            cells = PAPER_TABLE1.get(label, (NOT_IN_PAPER.get(label, "—"), "—")) if paper else ("—", "—")
            lines.append(_row(label, evals[label])[:-1] + f"| {cells[0]} | {cells[1]} |")
    return lines


def _table2(evals: dict[str, list[dict[str, Any]]], paper: bool = True) -> list[str]:
    lines = [
        "",
        "## Table 2 — reward ablations, each trained as the residual over the restore base",
        "",
        "(The paper's column is its SAC alone's: over a base the reward's shape moves tenths of a millimetre.)",
        "",
        *TABLE2_HEADER,
    ]
    for label in ABLATION_ROWS:
        if label in evals:
            lines.append(_ablation_row(label, evals[label], paper=paper))
        elif label in PAPER_TABLE2 and paper:
            lines.append(
                f"| {NAMES.get(label, label)} | not trained with this configuration (see the notes) | | | 0 | {PAPER_TABLE2[label]} | |"
            )
    return lines


def _table2_alone(
    evals: dict[str, list[dict[str, Any]]], paper: bool, curves: dict[str, list[dict[str, Any]]]
) -> list[str]:
    """Table 2 where the reward's shape is the whole learning signal: every variant by SAC alone, with
    how steadily each learned on the way (the final policies can hide a collapse the run recovered from)."""
    if not any(label in evals for label in ALONE_ROWS if ALONE_ROWS[label] != "ours"):
        return []
    lines = [
        "",
        "## Table 2 with SAC alone — each reward variant trained as the paper's method, at one budget",
        "",
        TABLE2_HEADER[0] + " on the way, per seed: mean periodic success over the budget's second half "
        "/ periodic evals with ≥ 50 % fence violations |",
        TABLE2_HEADER[1] + "---|",
    ]
    budget = min(
        (c[-1]["steps"] for name, c in curves.items() if c and method_of(name) in ALONE_ROWS),
        default=None,
    )
    for label, paper_row in ALONE_ROWS.items():
        if label in evals:
            row = _row(label, evals[label])[:-1]
            own = any(method_of(name) == label for name in curves)
            way = _on_the_way(curves, label if own else ALONE_RUNS.get(label, label), budget)
            lines.append(
                row + f"| {PAPER_TABLE2.get(paper_row, '—') if paper else '—'} | {_failing(evals[label])} | {way} |"
            )
    return lines


def _on_the_way(curves: dict[str, list[dict[str, Any]]], run_label: str, budget: int | None) -> str:
    """Each seed's periodic curve up to ``budget``: its mean success over the second half, and how many
    of its evaluations had half or more of their episodes break a fence."""
    runs = sorted((name, c) for name, c in curves.items() if method_of(name) == run_label)
    if budget is None or not runs:
        return "no curves"
    late, broken = [], []
    for _, curve in runs:
        points = [c for c in curve if c["steps"] <= budget]
        second_half = [c["success"] for c in points if c["steps"] >= budget / 2]
        late.append(f"{np.mean(second_half):.2f}" if second_half else "—")
        broken.append(str(sum(c.get("fence_violation_rate", 0.0) >= 0.5 for c in points)))
    return f"{', '.join(late)} / {', '.join(broken)}"


CRITIC_FIELDS: dict[str, type] = {
    "steps": int,
    "reward_min": float,
    "reward_max": float,
    "bound_low": float,
    "bound_high": float,
    "q_median": float,
    "q_p99": float,
    "q_max": float,
    "outside": float,
}


def _critics(run: Path) -> list[str]:
    """Each run's critic against the returns its rewards allow (``analyses/critic_values.py --write``),
    beside the run's held-out success: whether a reward's values diverge, and whether that costs."""
    rows = []
    for path in sorted((run / "train").glob("*/critic_values.json")):
        v = read_json(path, dict, "a run's critic values (analyses/critic_values.py --write)")
        _fields(path, v, CRITIC_FIELDS, "a run's critic values (analyses/critic_values.py --write)")
        name = path.parent.name
        held_out = run / "eval" / f"{name}.json"
        success = "not evaluated"
        if held_out.is_file():
            evaluation = read_json(held_out, dict, "an evaluation (invman eval --out)")
            _fields(held_out, evaluation, EVAL_FIELDS, "an evaluation (invman eval --out)")
            success = f"{100 * evaluation['success_at_1cm']:.0f} %"
        rows.append(
            f"| {name} | {v['steps']} | {success} | {v['reward_min']:.2f} .. {v['reward_max']:.2f} | "
            f"{v['bound_low']:.0f} .. {v['bound_high']:.0f} | {v['q_median']:.0f} / {v['q_p99']:.0f} / "
            f"{v['q_max']:.0f} | {100 * v['outside']:.1f} % |"
        )
    if not rows:
        return []
    return [
        "",
        "## The critics' values: Q(s, a) on replay samples against the returns the rewards allow",
        "",
        "| run | checkpoint (steps) | held out: success | reward per step | returns allowed "
        "| Q: median / 99 % / max | Q outside what the rewards allow |",
        "|---|---|---|---|---|---|---|",
        *rows,
    ]


def _distances(evaluation: dict[str, Any]) -> dict[int, float]:
    episodes = evaluation.get("episodes", [])
    return {int(e["seed"]): float(e["distance_mm"]) for e in episodes if "seed" in e}


def _paired(figures: Path, evals: dict[str, list[dict[str, Any]]]) -> list[str]:
    """Learned vs base: every trained seed of a method over the base against ``scripted`` on the same seeds."""
    base = _distances(evals["scripted"][0]) if evals.get("scripted") else {}
    rows = [(label, seed, _distances(r)) for label in PAIRED_ROWS for seed, r in enumerate(evals.get(label, []))]
    rows = [(label, seed, d) for label, seed, d in rows if d and set(d) <= set(base)]
    if not base or not rows:
        return []
    lines = [
        "",
        "## Learned vs base controller, paired by seed",
        "",
        "| policy | mean (mm) | p95 (mm) | within 2 mm | closer / farther than the base | mean paired difference (mm) "
        "| p (Wilcoxon, two-sided) |",
        "|---|---|---|---|---|---|---|",
    ]
    every = sorted(set.union(*(set(d) for _, _, d in rows)))
    x = np.array([base[s] for s in every])
    lines.append(
        f"| base controller alone (scripted) | {x.mean():.2f} | {np.percentile(x, 95):.2f} | {100 * np.mean(x < 2):.0f} % | — | — | — |"
    )
    learned, over_seeds = {}, False
    for label in PAIRED_ROWS:
        runs = [(seed, d) for lab, seed, d in rows if lab == label]
        for seed, d in runs:
            seeds = sorted(d)
            y, b = np.array([d[s] for s in seeds]), np.array([base[s] for s in seeds])
            run_name = f"{label}-seed{seed}" if len(evals[label]) > 1 else label
            lines.append(
                f"| {run_name} | {y.mean():.2f} | {np.percentile(y, 95):.2f} | {100 * np.mean(y < 2):.0f} % | "
                f"{int(np.sum(y < b))} / {int(np.sum(y > b))} | {np.mean(y - b):+.3f} | {_signed_rank_p(y - b)} |"
            )
            if seeds == every:
                learned[run_name] = y
        method = _over_seeds(label, [d for _, d in runs], base)
        if method:
            lines.append(method)
            over_seeds = True
    if over_seeds:
        lines += [
            "",
            "A method's row over its training seeds (*over N seeds*) pairs each episode's distance averaged "
            "over the seeds with the base's: its test asks whether the method, not one training run, ends "
            "closer than its base. Its p95 is the median of the seeds' p95s, its share within 2 mm that of "
            "all their episodes (the p95 of averaged distances would be narrower than any one policy's).",
        ]
    if learned:
        paired_scatter_png(x, learned, figures / "learned_vs_base.png")
        lines += ["", "![learned vs base, per episode](figures/learned_vs_base.png)"]
    return lines


def _over_seeds(label: str, runs: list[dict[int, float]], base: dict[int, float]) -> str:
    """The row of a method trained on several seeds, every seed evaluated on the same episodes; "" otherwise."""
    if len(runs) < 2 or any(set(r) != set(runs[0]) for r in runs):
        return ""
    seeds = sorted(runs[0])
    y = np.array([[r[s] for s in seeds] for r in runs])  # (training seeds, episodes)
    b = np.array([base[s] for s in seeds])
    averaged = y.mean(axis=0) - b
    return (
        f"| **{label}, over {len(runs)} seeds** | {y.mean():.2f} | {np.median(np.percentile(y, 95, axis=1)):.2f} | "
        f"{100 * np.mean(y < 2):.0f} % | {int(np.sum(averaged < 0))} / {int(np.sum(averaged > 0))} | "
        f"{averaged.mean():+.3f} | {_signed_rank_p(averaged)} |"
    )


def _signed_rank_p(differences: np.ndarray) -> str:
    """The Wilcoxon signed-rank test's two-sided p for paired differences: whether "closer than the
    base" is more than the episodes' noise; "—" where every difference is zero."""
    from scipy.stats import wilcoxon

    if not np.any(differences):
        return "—"
    return f"{float(wilcoxon(differences).pvalue):.2g}"


def _training_runs(run: Path) -> tuple[list[str], dict[str, Any], dict[str, int]]:
    """The training-runs table, every run's learning curve and the steps of the evaluation whose policy
    each run yields (runs trained before they chose: none)."""
    curves = {}
    chosen_steps: dict[str, int] = {}
    trains = []
    for train_json in sorted((run / "train").glob("*/train.json")):
        summary = read_json(train_json, dict, "a training's summary (invman train)")
        _fields(train_json, summary, {"steps": int, "wall_s": float}, "a training's summary (invman train)")
        trains.append((train_json.parent.name, summary))
        curve_path = train_json.parent / "curve.json"
        if curve_path.is_file():
            curve = read_json(curve_path, list, "a learning curve (invman train)")
            for point in curve:
                if not isinstance(point, dict):
                    raise ConfigError(f"{curve_path} is not a learning curve: {point!r} is no table")
                _fields(curve_path, point, {"steps": int, "success": float}, "a learning curve's point")
            curves[train_json.parent.name] = curve
    if not trains:
        return [], curves, chosen_steps
    lines = [
        "",
        "## Training runs",
        "",
        "| run | steps | wall (s) | first 90 % (steps) | first 98 % (steps) | final periodic eval "
        "| policy.zip: its periodic eval (the validation that chose it) | critic loss: last (max) | entropy coef.: last |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, s in trains:
        final = s.get("final_eval") or {}
        chosen = s.get("chosen_eval")
        chosen_cell = (
            f"{chosen.get('steps', '?')}: {100 * chosen.get('success', float('nan')):.0f} %, "
            f"{chosen.get('distance_mm', float('nan')):.1f} mm"
            if isinstance(chosen, dict)
            else "the last (trained before runs chose)"
        )
        choice = s.get("choice")
        if isinstance(chosen, dict) and isinstance(choice, dict) and choice.get("ranked"):
            top = choice["ranked"][0]
            which = "the last" if choice.get("policy") == "policy_last.zip" else "the best periodic"
            chosen_cell += (
                f" ({which}: {100 * top.get('success', float('nan')):.0f} %, "
                f"{top.get('distance_mm', float('nan')):.1f} mm on {choice.get('episodes', '?')} validation episodes)"
            )
        if isinstance(chosen, dict) and isinstance(chosen.get("steps"), int):
            chosen_steps[name] = chosen["steps"]
        logged = training_diagnostics(run / "train" / name) or {}
        critic, alpha = logged.get("critic_loss"), logged.get("ent_coef")
        critic_cell = f"{critic['last']:.3g} ({critic['max']:.3g})" if critic else "not logged"
        alpha_cell = f"{alpha['last']:.3g}" if alpha else "not logged"
        lines.append(
            f"| {name} | {s['steps']} | {s['wall_s']} | {_first(curves.get(name, []), 0.9)} | "
            f"{_first(curves.get(name, []), 0.98)} | "
            f"{100 * final.get('success', float('nan')):.0f} %, {final.get('distance_mm', float('nan')):.1f} mm | "
            f"{chosen_cell} | {critic_cell} | {alpha_cell} |"
        )
    return lines, curves, chosen_steps


def perturbation_mm(seed: int, radius: float, objects: int) -> float:
    """How far the held-out perturbation of episode ``seed`` moved the farthest restored object (mm):
    ``methods.episode_offset``'s draw."""
    offsets = np.random.default_rng(seed).uniform(-radius, radius, 2 * objects).reshape(objects, 2)
    return float(np.linalg.norm(offsets, axis=1).max() * 1000.0)


def _reward_alone(
    figures: Path,
    evals: dict[str, list[dict[str, Any]]],
    curves: dict[str, Any],
    meta: dict[str, Any],
    chosen: dict[str, int],
) -> list[str]:
    """SAC from the reward alone: its learning curves seed by seed (RL only's on the same axes, where
    it was trained) and success by how far the cube moved."""
    runs = {name: curve for name, curve in curves.items() if method_of(name) in ("reward_alone", "rl_only")}
    if not any(method_of(name) == "reward_alone" for name in runs):
        return []
    seed_curves_png(runs, figures / "reward_alone_curves.png", {n: chosen[n] for n in runs if n in chosen})
    lines = [
        "",
        "## SAC alone: the learning",
        "",
        "Periodic evaluation (20 fixed episodes from the training handoffs at ±2 cm) of each seed, the "
        "policy holding still at step 0 dashed; a star: the evaluation whose policy the run yields (its "
        "best, or its last where the validation chose that)"
        + (
            "; RL only's runs (rl_only-seedK: no plan, the cube where the forward skill left it) on the same axes."
            if any(method_of(name) == "rl_only" for name in runs)
            else "."
        ),
        "",
        "![SAC alone, learning curves per seed](figures/reward_alone_curves.png)",
    ]
    radius, objects = float(meta.get("perturbation", 0.02)), int(meta.get("restored_objects", 1))
    shown = {
        NAMES[label].strip("*").split(" (")[0]: (
            [perturbation_mm(e["seed"], radius, objects) for r in evals[label] for e in r["episodes"]],
            [bool(e["success"]) for r in evals[label] for e in r["episodes"]],
        )
        for label in ("prefix", "reward_alone", "ours")
        if label in evals and all(r.get("episodes") for r in evals[label])
    }
    if "reward_alone" in evals and shown:
        success_by_perturbation_png(shown, figures / "success_by_perturbation.png")
        lines += [
            "",
            "Held-out episodes by how far the perturbation moved the cube (every seed's episodes pooled; "
            "the numbers are episode counts):",
            "",
            "![success by perturbation](figures/success_by_perturbation.png)",
        ]
    return lines


def _figures(figures: Path, evals: dict[str, list[dict[str, Any]]], curves: dict[str, Any]) -> list[str]:
    reward_shape_png(0.02, figures / "reward_shape.png")
    lines = ["", "## Figures", "", "![reward shape](figures/reward_shape.png)"]
    if curves:
        learning_curve_png(curves, figures / "learning_curves.png")
        lines.append("![learning curves](figures/learning_curves.png)")
    distances = {k: [e["distance_mm"] for r in v for e in r.get("episodes", [])] for k, v in evals.items()}
    if any(distances.values()):
        distance_histogram_png({k: v for k, v in distances.items() if v}, figures / "distances.png")
        lines.append("![final distances](figures/distances.png)")
    if (figures / "fig3_run.png").is_file():
        lines.append("![four moments of one episode](figures/fig3_run.png)")
    return lines


def _turns(figures: Path, evals: dict[str, list[dict[str, Any]]]) -> list[str]:
    """A task with an orientation literal: the turn each method leaves, and how often the literal holds."""
    errors = {
        label: [e["yaw_error_deg"] for r in runs for e in r.get("episodes", []) if e.get("yaw_error_deg") is not None]
        for label, runs in evals.items()
    }
    errors = {label: values for label, values in errors.items() if values}
    if not errors:
        return []
    lines = [
        "",
        "## The turn left at the end (the orientation literal)",
        "",
        "| Method | turn left (degrees, mean ± std) | orientation literal holds | episodes |",
        "|---|---|---|---|",
    ]
    for label, values in errors.items():
        episodes = [e for r in evals[label] for e in r.get("episodes", []) if e.get("yaw_error_deg") is not None]
        holds = np.mean([not any(name.startswith("oriented(") for name in e.get("failing", [])) for e in episodes])
        lines.append(
            f"| {NAMES.get(label, label)} | {np.mean(values):.2f} ± {np.std(values):.2f} | {100 * holds:.1f} % | {len(values)} |"
        )
    yaw_error_histogram_png({NAMES.get(k, k): v for k, v in errors.items()}, figures / "yaw_errors.png")
    return [*lines, "", "![final turn left, per method](figures/yaw_errors.png)"]


def _episode(run: Path, task: str) -> list[str]:
    """One episode phase by phase (``invman run --video ... --strip figures/episode_strip.png``), with its
    video where the repository keeps one (``media/<task>.mp4``; results/ tracks no videos)."""
    if not (run / "figures" / "episode_strip.png").is_file():
        return []
    video = Path(__file__).resolve().parents[2] / "media" / f"{task}.mp4"
    command = f"invman run --task {task} --seed 0 --policy domains/{task}/policy.zip --video media/{task}.mp4 --strip {run}/figures/episode_strip.png"
    lines = ["", "## One episode", "", "![the last frame of each phase](figures/episode_strip.png)", ""]
    if video.is_file():
        lines.append(f"The whole episode, captioned: [{video.name}]({os.path.relpath(video, run.resolve())}). ")
    return [*lines, f"`{command}`"]


TASK_ROWS = ("prefix", "reward_alone", "ours", "replan", "scripted")


def _tasks(run: Path) -> list[str]:
    """One table per task whose run folder sits under ``run`` (``run/<task>/eval``), rows as Table 1's,
    with its Fig. 3 strip and a link to its own report."""
    lines: list[str] = []
    for folder in sorted(p for p in run.iterdir() if (p / "eval").is_dir()):
        evals = _load_evals(folder)
        meta_path = folder / "meta.json"
        meta = read_json(meta_path, dict, "a run's meta.json") if meta_path.is_file() else {}
        lines += [
            "",
            f"### {meta.get('task', folder.name)} ([report]({folder.name}/REPORT.md))",
            "",
            "| Method | Distance (mm, mean ± std) | Success @ 1 cm | Fence violations | episodes |",
            "|---|---|---|---|---|",
            *(_row(label, evals[label]) for label in TASK_ROWS if label in evals),
        ]
        # SAC alone appears where it was trained; the other rows are every task's
        missing = [label for label in TASK_ROWS if label not in evals and label != "reward_alone"]
        if missing:
            lines.append(f"\nNot evaluated: {', '.join(missing)} (see {folder.name}/REPORT.md and the notes).")
        if (folder / "figures" / "fig3_run.png").is_file():
            lines += ["", f"![four moments of one {folder.name} episode]({folder.name}/figures/fig3_run.png)"]
    return ["", "## Every task (same protocol: ±2 cm, held-out seeds)", *lines] if lines else []


def write_report(run: str | Path) -> Path:
    """Write RUN/REPORT.md and RUN/figures/*.png from the run folder's eval and train files."""
    run = Path(run)
    if not (run / "eval").is_dir():
        raise ConfigError(
            f"{run} has no eval/ folder; write evaluations there with invman eval --out {run}/eval/METHOD.json"
        )
    evals = _load_evals(run)
    meta_path = run / "meta.json"
    meta = read_json(meta_path, dict, "a run's meta.json") if meta_path.is_file() else {}
    # the paper's numbers are PushCube's: other tasks' tables have no paper columns to compare with
    paper = meta.get("task", "PushCube-v1") in ("PushCube-v1", "pushcube")
    training, curves, chosen = _training_runs(run)
    lines = [
        f"# invman on {meta.get('task', 'PushCube-v1')}: results",
        "",
        f"Machine: {platform.machine()}; {meta.get('machine', '')}".rstrip("; "),
        f"Evaluation seeds: {meta.get('eval_seeds', 'see eval/*.json')}; training seeds: {meta.get('train_seeds', 'see train/*/train.json')}.",
        *([f"Protocol: {meta['protocol']}."] if "protocol" in meta else []),
        "",
        *_table1(evals, paper),
        # the paper's ablations are PushCube's; another task's appear where they were trained
        *(_table2(evals, paper) if paper or any(label in evals for label in ABLATION_ROWS if label != "ours") else []),
        *_table2_alone(evals, paper, curves),
        *_critics(run),
        *_paired(run / "figures", evals),
        *fitted_section(run),
        *_tasks(run),
    ]
    lines += [
        *training,
        *_reward_alone(run / "figures", evals, curves, meta, chosen),
        *_figures(run / "figures", evals, curves),
        *_turns(run / "figures", evals),
        # the task's name: meta.json's task_name, or its env id's (PushCube-v1: pushcube)
        *_episode(run, str(meta.get("task_name") or str(meta.get("task", "PushCube-v1")).split("-")[0].lower())),
    ]
    commands = meta.get("commands", [])
    if commands:
        lines += ["", "## Commands", "", "```", *commands, "```"]
    if (run / "NOTES.md").is_file():
        lines += ["", "What was decided and why, with the evidence: [NOTES.md](NOTES.md)."]
    return write_text(run / "REPORT.md", "\n".join(lines) + "\n")
