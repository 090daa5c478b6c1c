"""Ctrl-C and SIGTERM as a request, honoured at safe points, never raised inside a finaliser.

Python runs a signal handler between two bytecodes of whatever runs, finalisers included (SAPIEN's
``Scene.__del__`` on every reset, a ``WeakKeyDictionary`` callback). An exception raised there is
printed as "Exception ignored" and swallowed, so a handler that raised ``KeyboardInterrupt`` lost the
signal: the command ran on and exited 0. The handler here only records the request; the simulator's
control step (every 50 ms of simulated time), the training callback and the loops over episodes and
jobs call ``check``, which raises ``KeyboardInterrupt`` there, in ordinary code. A second signal
before a safe point raises at once, and a request no safe point meets within ``FORCE_AFTER_S`` is
forced the same way (a long scene build, a planner's own search). A raise wherever Python is can be
swallowed where it lands (one inside the imports at start was): the request stays pending until
``check`` or the command's end honours it, and is forced again every ``FORCE_AGAIN_S``.
"""

from __future__ import annotations

import _thread
import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

_requested: list[int] = []  # the signals received and not yet honoured
_force: list[threading.Timer] = []
# a request no safe point honours within this (a long scene build, a planner's own search) is forced:
# the handler runs again as for a second signal and raises wherever Python is
FORCE_AFTER_S = 2.0
FORCE_AGAIN_S = 1.0  # after a raise that may have been swallowed, sooner: the command is already ending


def _handler(signum: int, frame: Any) -> None:
    _requested.append(signum)
    _cancel_force()
    _arm_force(signum, FORCE_AFTER_S if len(_requested) == 1 else FORCE_AGAIN_S)
    if len(_requested) > 1:
        del _requested[:-1]  # still pending: this raise may be swallowed where it lands
        raise KeyboardInterrupt


def _arm_force(signum: int, after_s: float) -> None:
    timer = threading.Timer(after_s, _thread.interrupt_main, args=(signum,))
    timer.daemon = True
    timer.start()
    _force.append(timer)


def _cancel_force() -> None:
    """Stop the forcing timers and wait for their threads: one left running would interrupt whatever
    comes after the command, or the interpreter's own exit (a fatal error, SIGABRT)."""
    while _force:
        timer = _force.pop()
        timer.cancel()
        timer.join()


def check() -> None:
    """Raise ``KeyboardInterrupt`` here if Ctrl-C or SIGTERM arrived since the handlers were installed."""
    if _requested:
        _requested.clear()
        _cancel_force()
        raise KeyboardInterrupt


@contextmanager
def deferred_interrupts() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM are requests that ``check`` honours; before and after it,
    the handlers that were there. Outside the main thread (a test runner's worker) nothing changes."""
    try:
        previous = {sig: signal.signal(sig, _handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    except ValueError:  # not the main thread
        yield
        return
    _requested.clear()
    try:
        yield
        check()  # a request that arrived after the last safe point still ends the command as interrupted
    finally:
        _requested.clear()
        _cancel_force()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
