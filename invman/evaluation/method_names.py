"""The evaluation methods' names: what the command line offers without importing the methods (and the
simulator, torch and SB3 behind them) on every call. ``methods.METHODS`` is keyed by exactly these."""

from invman.runtime.options import current_name

METHOD_NAMES = ("prefix", "random", "policy", "scripted", "replan", "rewind", "rl_only")

# the names methods had, read for one release with a notice: "ours" also named a reward, a sweep label
# and a report row
RENAMED_METHODS = {"ours": "policy"}
_SAID: set[str] = set()


def method_name(name: str) -> str:
    """The method's name as it is now (an old name read with a notice)."""
    return current_name("method", name, RENAMED_METHODS, _SAID)
