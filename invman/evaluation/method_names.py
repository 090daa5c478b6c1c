"""The evaluation methods' names: what the command line offers without importing the methods (and the
simulator, torch and SB3 behind them) on every call. ``methods.METHODS`` is keyed by exactly these."""

import sys

METHOD_NAMES = ("prefix", "random", "policy", "scripted", "replan", "rewind", "rl_only")

# the names methods had, read for one release with a notice: "ours" also named a reward, a sweep label
# and a report row
RENAMED_METHODS = {"ours": "policy"}
_SAID: set[str] = set()


def method_name(name: str) -> str:
    """The method's name as it is now: an old name is read, with a one-line notice (once a process)."""
    if name in RENAMED_METHODS:
        if name not in _SAID:
            _SAID.add(name)
            print(f"invman: the method {name!r} is now named {RENAMED_METHODS[name]!r}", file=sys.stderr)
        return RENAMED_METHODS[name]
    return name
