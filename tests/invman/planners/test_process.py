import os
import time

import pytest

from invman.errors import PlannerError
from invman.planners.process import ForkedCall
from tests.conftest import process_gone


def test_a_forked_call_returns_what_the_function_returns(tmp_path):
    assert ForkedCall(lambda: ["(a)", os.getcwd()], tmp_path).result(5.0, "probe") == ["(a)", str(tmp_path)]
    call = ForkedCall(lambda: os.getcwd())  # no folder given: the caller's
    assert call.result(5.0, "probe") == os.getcwd()


def test_an_error_in_the_child_comes_back_as_its_last_line():
    def fails():
        raise ValueError("no such search 'magic'")

    with pytest.raises(PlannerError, match=r"probe failed: ValueError: no such search 'magic'"):
        ForkedCall(fails).result(5.0, "probe")


def test_a_cancelled_call_leaves_no_child_and_no_result():
    call = ForkedCall(lambda: time.sleep(60))
    pid = call.pid
    started = time.monotonic()
    call.cancel()
    assert time.monotonic() - started < 2.0 and process_gone(pid)
    call.cancel()  # twice is harmless
    with pytest.raises(PlannerError, match="cancelled"):
        call.result(1.0, "probe")


def test_a_call_past_its_timeout_is_killed():
    call = ForkedCall(lambda: time.sleep(60))
    pid = call.pid
    with pytest.raises(PlannerError, match="did not finish within the --timeout"):
        call.result(0.3, "probe")
    assert process_gone(pid)
