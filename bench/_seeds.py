"""Seed ranges written A:B (A, A+1, ..., B-1)."""

from __future__ import annotations


def parse_seeds(text: str) -> range:
    """``"0:100"`` -> range(0, 100)."""
    first, _, last = text.partition(":")
    if not first.isdigit() or not last.isdigit() or int(last) <= int(first):
        raise SystemExit(f"seeds must be A:B with 0 <= A < B, got {text!r}")
    return range(int(first), int(last))
