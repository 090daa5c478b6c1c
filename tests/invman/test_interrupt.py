"""Signals as requests (no simulator): recorded by the handler, raised at ``check``, forced by a second
signal or when no safe point comes within FORCE_AFTER_S."""

from __future__ import annotations

import os
import signal
import time

import pytest

from invman import interrupt


def test_a_signal_is_raised_at_the_next_check_not_where_it_lands():
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred_interrupts():
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.05)  # the handler has run: nothing raised yet
            reached = True
            interrupt.check()
    assert reached


def test_a_second_signal_raises_at_once():
    with interrupt.deferred_interrupts():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)


def test_a_request_no_safe_point_meets_is_forced(monkeypatch):
    monkeypatch.setattr(interrupt, "FORCE_AFTER_S", 0.2)
    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        with interrupt.deferred_interrupts():
            os.kill(os.getpid(), signal.SIGTERM)
            while time.monotonic() - started < 5:  # a long computation with no check in it
                sum(range(1000))
    assert time.monotonic() - started < 2


def test_the_handlers_before_are_back_after():
    before = signal.getsignal(signal.SIGTERM)
    with interrupt.deferred_interrupts():
        assert signal.getsignal(signal.SIGTERM) is not before
    assert signal.getsignal(signal.SIGTERM) is before
