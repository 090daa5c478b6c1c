"""The report's "Predicates fitted from the demos" section: what ``invman fit`` placed beside the hand-set
numbers, and the same held-out episodes run with each (``RUN/fit/``: the fit's ``--json`` output and
``{prefix,ours}-{hand_set,fitted}.json`` evaluations)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from invman.errors import ConfigError
from invman.evaluation.run_files import read_json

# (row, the hand-set evaluation, the fitted one): where the fitted numbers change the observation, a
# policy trained with them (ours-fitted-retrained.json) is the fair row beside the shipped one's
ROWS = (
    ("prefix", "prefix-hand_set", "prefix-fitted"),
    ("ours (the shipped policy)", "ours-hand_set", "ours-fitted"),
    ("ours (a policy trained with the fitted numbers)", "ours-hand_set", "ours-fitted-retrained"),
)


def _parameters(fit: dict[str, Any]) -> list[str]:
    rows = ["| predicate | parameter | fitted | hand-set | placed by |", "|---|---|---|---|---|"]
    for name, predicate in fit.get("predicates", {}).items():
        for p in predicate.get("parameters", []):
            if p.get("rule") == "requirement":
                continue
            hand = p.get("hand_set")
            rows.append(
                f"| {name} | {p['parameter']} | {p['value']:.4g} | {'-' if hand is None else f'{hand:.4g}'} | {p['rule']} |"
            )
    return rows


def _episodes(data: dict[str, Any], path: Path) -> dict[int, dict[str, Any]]:
    episodes = data.get("episodes")
    if not isinstance(episodes, list) or not all(isinstance(e, dict) and "seed" in e for e in episodes):
        raise ConfigError(f"{path} is not an evaluation with episodes (invman eval --out)")
    return {int(e["seed"]): e for e in episodes}


def _cell(episodes: dict[int, dict[str, Any]], seeds: list[int]) -> str:
    mm = np.array([episodes[s]["distance_mm"] for s in seeds])
    success = np.mean([bool(episodes[s]["success"]) for s in seeds]) * 100
    return f"{mm.mean():.2f} ± {mm.std():.2f}, {success:.0f} %"


def _paired(folder: Path) -> list[str]:
    rows = [
        "| method | hand-set: mm, success @ 1 cm | fitted: mm, success @ 1 cm | fitted − hand-set, paired (mm) | episodes whose success differs |",
        "|---|---|---|---|---|",
    ]
    for method, *names in ROWS:
        paths = [folder / f"{name}.json" for name in names]
        if not all(p.is_file() for p in paths):
            continue
        hand, fitted = (_episodes(read_json(p, dict, "an evaluation"), p) for p in paths)
        seeds = sorted(set(hand) & set(fitted))
        if not seeds:
            continue
        gaps = np.array([fitted[s]["distance_mm"] - hand[s]["distance_mm"] for s in seeds])
        differ = [s for s in seeds if bool(fitted[s]["success"]) != bool(hand[s]["success"])]

        rows.append(
            f"| {method} ({len(seeds)} seeds) | {_cell(hand, seeds)} | {_cell(fitted, seeds)} | {gaps.mean():+.2f} ± {gaps.std():.2f} | "
            f"{len(differ)}{' (seeds ' + ', '.join(map(str, differ[:5])) + ')' if differ else ''} |"
        )
    return rows if len(rows) > 2 else []


def fitted_section(run: Path) -> list[str]:
    """The section's lines, or none where the run has no fit/ folder."""
    folder = run / "fit"
    fit_path = folder / "fit.json"
    if not fit_path.is_file():
        return []
    fit = read_json(fit_path, dict, "invman fit --json output")
    task = fit.get("task", "the task")
    return [
        "",
        "## Predicates fitted from the demos",
        "",
        f"`invman fit --task {task}` (its overlay: `domains/{task}/fitted.toml`) from "
        f"{fit.get('forward_demos', '?')} forward and {fit.get('primitive_demos', '?')} primitive demos; every "
        "threshold but at_pose's tau (the user's success tolerance) fitted, none hand-set left. The extracted "
        "operator, I(o) and the plan are the hand-set ones (tests/invman/symbolic/test_fitting.py).",
        "",
        *_parameters(fit),
        "",
        "The same held-out seeds with each (`invman eval ... --config-overlay domains/"
        f"{task}/fitted.toml`). The shipped `policy.zip` was trained with the hand-set numbers, and the "
        "fence literals' terms of its observation move with the fitted ones; where they move enough to "
        "matter, a policy trained with the fitted numbers has its row (`invman train ... --config-overlay`, "
        "fit/train/).",
        "",
        *_paired(folder),
    ]
