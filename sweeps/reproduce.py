"""Regenerate one task's report rows: its sweep spec ``sweeps/<task>.toml``, resumable, then its
report. ``make reproduce`` runs every task's.

    python sweeps/reproduce.py --task stackcube [--workers auto]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from invman.cli import main as invman

SWEEPS = Path(__file__).resolve().parent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--task", default="pushcube", help="a shipped task with a sweep spec in sweeps/")
    parser.add_argument("--workers", default="1", help="Ray workers: N >= 1 or auto")
    args = parser.parse_args()
    spec = SWEEPS / f"{args.task}.toml"
    if not spec.is_file():
        known = sorted(p.stem for p in SWEEPS.glob("*.toml"))
        print(
            f"reproduce.py: error: no sweep spec for task {args.task!r} ({spec}); tasks with one: {known}",
            file=sys.stderr,
        )
        return 2
    return invman(["sweep", str(spec), "--workers", args.workers])


if __name__ == "__main__":
    sys.exit(main())
