"""Command-line values checked before any simulation starts: seeds, seed ranges and numbers.

Seeds are ManiSkill's: whole numbers in [0, 2**32 - 1]. ``A:B`` means A, A+1, ..., B-1.
"""

from __future__ import annotations

import math
import re
import sys

from invman.errors import ConfigError

MAX_SEED = 2**32 - 1
MAX_EPISODES = 1_000_000  # more episodes than any evaluation or training pool here can run
_WHOLE = re.compile(r"[0-9]+")  # ASCII digits only: str.isdigit also takes '²'


def _whole(text: str, what: str) -> int:
    text = text.strip()
    if not _WHOLE.fullmatch(text):
        raise ConfigError(f"{what} must be a whole number >= 0 written in digits, got {text!r}")
    return int(text)


def parse_seed(text: str | int, what: str = "--seed") -> int:
    """One seed in [0, 2**32 - 1]."""
    value = _whole(str(text), what)
    if value > MAX_SEED:
        raise ConfigError(f"{what} must lie in [0, {MAX_SEED}], got {value}")
    return value


def parse_seeds(text: str, what: str = "--seeds") -> range:
    """``"0:100"`` -> range(0, 100): seeds in [0, 2**32 - 1], A < B, at most MAX_EPISODES of them."""
    first, sep, last = str(text).partition(":")
    if not sep:
        raise ConfigError(f"{what} must be A:B with 0 <= A < B (A, A+1, ..., B-1), got {text!r}")
    start, stop = _whole(first, f"{what} A"), _whole(last, f"{what} B")
    if stop <= start:
        raise ConfigError(f"{what} must be A:B with A < B (A, A+1, ..., B-1), got {text!r}")
    if stop - 1 > MAX_SEED:
        raise ConfigError(f"{what} {text!r} runs past the largest seed {MAX_SEED}")
    if stop - start > MAX_EPISODES:
        raise ConfigError(f"{what} {text!r} names {stop - start} seeds; at most {MAX_EPISODES} at once")
    return range(start, stop)


def parse_count(text: str | int, what: str, lowest: int = 1, highest: int = MAX_EPISODES) -> int:
    """A whole number in [lowest, highest]."""
    value = _whole(str(text), what)
    if not lowest <= value <= highest:
        raise ConfigError(f"{what} must lie in [{lowest}, {highest}], got {value}")
    return value


def parse_number(text: str | float, what: str, lowest: float, highest: float, inclusive_low: bool = True) -> float:
    """A finite number in [lowest, highest] (``(lowest, highest]`` with ``inclusive_low`` False)."""
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise ConfigError(f"{what} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ConfigError(f"{what} must be finite, got {text!r}")
    low_ok = value >= lowest if inclusive_low else value > lowest
    if not low_ok or value > highest:
        bracket = "[" if inclusive_low else "("
        raise ConfigError(f"{what} must lie in {bracket}{lowest:g}, {highest:g}], got {value:g}")
    return value


def parse_workers(text: str) -> int | None:
    """``--workers``: a whole number >= 1, or ``auto`` (None: the CPUs Ray sees)."""
    if text == "auto":
        return None
    if not text.isascii() or not text.isdigit() or int(text) < 1:
        raise ConfigError(f"--workers must be a whole number >= 1 or 'auto', got {text!r}")
    return int(text)


def current_name(kind: str, name: str, renamed: dict[str, str], said: set[str]) -> str:
    """``name`` as it is called now: an old name of ``renamed`` is read, with a one-line notice on
    stderr, once a process (``said`` holds the names already noticed)."""
    if name not in renamed:
        return name
    if name not in said:
        said.add(name)
        print(f"invman: the {kind} {name!r} is now named {renamed[name]!r}", file=sys.stderr)
    return renamed[name]
