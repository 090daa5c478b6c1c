"""Seed ranges as the command line writes them: ``A:B`` means A, A+1, ..., B-1."""

from __future__ import annotations

from invman.errors import ConfigError


def parse_seeds(text: str) -> range:
    """``"0:100"`` -> range(0, 100); anything else raises ConfigError naming the bad value."""
    first, sep, last = text.partition(":")
    if not sep or not first.isdigit() or not last.isdigit() or int(last) <= int(first):
        raise ConfigError(f"seeds must be A:B with 0 <= A < B (A, A+1, ..., B-1), got {text!r}")
    return range(int(first), int(last))
