"""Signals as requests (no simulator): recorded by the handler, raised at ``check``, forced by a second
signal or when no safe point comes within FORCE_AFTER_S."""

from __future__ import annotations

import os
import signal
import time

import pytest

from invman.runtime import interrupt


def test_a_signal_is_raised_at_the_next_check_not_where_it_lands():
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred_interrupts():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)  # the handler has run: nothing raised yet
            reached = True
            interrupt.check()
    assert reached


def test_a_second_signal_raises_at_once():
    raised = False
    with pytest.raises(KeyboardInterrupt):  # caught where it landed, it is honoured at the block's end
        with interrupt.deferred_interrupts():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1.0)
            except KeyboardInterrupt:
                raised = True
    assert raised


def _busy_until(started: float) -> None:
    """Compute with no safe point until 5 s after ``started``."""
    while time.monotonic() - started < 5:
        sum(range(1000))


def _swallowing_busy_loop(started: float) -> bool:
    """``_busy_until``, swallowing every exception as a library's ``except BaseException`` does;
    whether one was swallowed."""
    try:
        _busy_until(started)
    except BaseException:
        return True
    return False


def test_a_swallowed_forced_raise_stays_pending_until_a_check(monkeypatch):
    """A forced raise can land in code that swallows every exception (one in the imports at start did):
    the request is still there for the next safe point."""
    monkeypatch.setattr(interrupt, "FORCE_AFTER_S", 0.2)
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred_interrupts():
            os.kill(os.getpid(), signal.SIGTERM)
            swallowed = _swallowing_busy_loop(started)
            interrupt.check()
    assert swallowed and time.monotonic() - started < 2


def test_a_swallowed_forced_raise_is_forced_again(monkeypatch):
    monkeypatch.setattr(interrupt, "FORCE_AFTER_S", 0.2)
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred_interrupts():
            os.kill(os.getpid(), signal.SIGTERM)
            swallowed = _swallowing_busy_loop(started)
            _busy_until(started)  # still no safe point
    assert swallowed and time.monotonic() - started < 2


def test_a_request_no_safe_point_meets_is_forced(monkeypatch):
    monkeypatch.setattr(interrupt, "FORCE_AFTER_S", 0.2)
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred_interrupts():
            os.kill(os.getpid(), signal.SIGTERM)
            _busy_until(started)  # a long computation with no check in it
    assert time.monotonic() - started < 2


def test_the_handlers_before_are_back_after():
    before = signal.getsignal(signal.SIGTERM)
    with interrupt.deferred_interrupts():
        assert signal.getsignal(signal.SIGTERM) is not before
    assert signal.getsignal(signal.SIGTERM) is before
