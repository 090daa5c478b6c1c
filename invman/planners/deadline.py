"""The checks after a search stay inside ``--timeout``: a real-time alarm ends one that runs past it.

The validators are other people's pure-Python code (pyperplan's grounder, unified-planning's
validator) with no deadline of their own; on 20 000 objects they ran for tens of seconds after a
search that had kept to its 5 s. In the main thread an interval timer raises inside them when the
time is up; in another thread (no signals there) the check runs to its end and is judged after.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from invman.errors import PlannerError


class _Expired(Exception):
    pass


def _ring(signum: int, frame: Any) -> None:
    raise _Expired


@contextmanager
def before(deadline: float, what: str) -> Iterator[None]:
    """Run the block, raising PlannerError naming ``what`` when ``deadline`` (time.monotonic) passes."""
    remaining = deadline - time.monotonic()
    if remaining <= 0:
        raise PlannerError(f"the --timeout ran out before {what}")
    alarm = threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer")
    previous = signal.signal(signal.SIGALRM, _ring) if alarm else None
    if alarm:
        signal.setitimer(signal.ITIMER_REAL, remaining)
    try:
        yield
    except _Expired:
        raise PlannerError(f"the --timeout ran out while {what}; give a longer --timeout") from None
    finally:
        if alarm:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    if time.monotonic() > deadline:
        raise PlannerError(f"the --timeout ran out while {what}; give a longer --timeout")
