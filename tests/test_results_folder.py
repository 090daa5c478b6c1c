"""`results/` tracks what the reports read (JSON, Markdown, PNG); weights, checkpoints, pools and logs
stay in ignored run folders, or the repository grows with every retraining."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
REPORTED = (".json", ".md", ".png")


def _tracked(folder: str) -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    listing = subprocess.run(["git", "ls-files", folder], cwd=ROOT, check=True, capture_output=True, text=True)
    return listing.stdout.split()


def test_results_tracks_only_what_the_reports_read():
    others = [path for path in _tracked("results") if not path.endswith(REPORTED)]
    assert not others, f"results/ tracks files no report reads (keep them in run folders): {others[:5]}"


def test_run_artefacts_are_ignored_under_results():
    for artefact in ("policy.zip", "handoffs.pt", "checkpoint/model.zip", "tb/events.out"):
        path = f"results/train/ours-seed0/{artefact}"
        check = subprocess.run(["git", "check-ignore", "-q", path], cwd=ROOT)
        assert check.returncode == 0, f"{path} is not ignored by .gitignore"


def test_the_decision_records_stay_records():
    """results/NOTES.md holds decisions with their evidence, superseded ones deleted: at most 300 lines."""
    notes = Path(__file__).resolve().parent.parent / "results" / "NOTES.md"
    assert len(notes.read_text().splitlines()) <= 300
