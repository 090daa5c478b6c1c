"""What a training run logged to TensorBoard, read back for the report: whether its values diverged.

The critic's loss and the entropy coefficient are where a reward that lets values grow without bound
shows itself (the paper's "unbounded" failure mode), and where a runaway entropy tuning would.
``tb/`` is not committed, so the figures are
kept beside ``train.json`` as ``diagnostics.json`` and read from there when the logs are gone.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from invman.runtime.atomic import write_json

TAGS = {"critic_loss": "train/critic_loss", "ent_coef": "train/ent_coef"}


def _scalars(tb_dir: Path) -> dict[str, list[tuple[int, float]]]:
    """Every point of the TAGS in every event file under ``tb_dir`` (a resumed run writes several)."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    points: dict[str, dict[int, float]] = {name: {} for name in TAGS}
    for events in sorted(tb_dir.glob("*/events.out.tfevents.*")):
        accumulator = EventAccumulator(str(events), size_guidance={"scalars": 0})
        accumulator.Reload()
        present = set(accumulator.Tags()["scalars"])
        for name, tag in TAGS.items():
            if tag in present:
                points[name].update((e.step, e.value) for e in accumulator.Scalars(tag))
    return {name: sorted(p.items()) for name, p in points.items() if p}


def training_diagnostics(run_dir: str | Path) -> dict[str, Any] | None:
    """Last and largest value of each logged training scalar; None where the run has neither logs nor cache."""
    run_dir = Path(run_dir)
    cache = run_dir / "diagnostics.json"
    scalars = _scalars(run_dir / "tb") if (run_dir / "tb").is_dir() else {}
    if not scalars:
        return json.loads(cache.read_text()) if cache.is_file() else None
    summary = {
        name: {"last": values[-1][1], "max": max(v for _, v in values), "at_step": values[-1][0]}
        for name, values in scalars.items()
    }
    write_json(cache, summary)
    return summary
