"""Planner processes that a timeout, Ctrl-C or SIGTERM can stop: each runs in its own process group.

Killing only the shell of a ``cmd:`` planner leaves its children running; killing the group does not.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path

from invman.errors import PlannerError
from invman.runtime import interrupt


def _kill_group(process: subprocess.Popen[str]) -> None:
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    process.wait()


def run_in_group(
    command: str | Sequence[str], timeout_s: float, cwd: str | Path, what: str, shell: bool = False
) -> subprocess.CompletedProcess[str]:
    """Run ``command`` in a new process group; on timeout or interruption kill the whole group."""
    process = subprocess.Popen(
        command,
        shell=shell,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        errors="replace",
        start_new_session=True,
    )
    deadline = time.monotonic() + timeout_s
    try:
        while True:
            interrupt.check()  # a safe point for Ctrl-C and SIGTERM every POLL_S while the planner runs
            try:
                stdout, stderr = process.communicate(timeout=min(POLL_S, max(0.0, deadline - time.monotonic())))
                break
            except subprocess.TimeoutExpired:
                if time.monotonic() >= deadline:
                    raise
    except subprocess.TimeoutExpired:
        _kill_group(process)
        raise PlannerError(f"{what} did not finish within the --timeout; its process group was killed") from None
    except BaseException:
        _kill_group(process)
        raise
    return subprocess.CompletedProcess(command, process.returncode, stdout, stderr)


POLL_S = 0.2
