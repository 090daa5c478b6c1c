"""Planner processes that a timeout, Ctrl-C or SIGTERM can stop: each runs in its own process group.

Killing only the shell of a ``cmd:`` planner leaves its children running; killing the group does not.
A planner written in Python runs in a forked child (``ForkedCall``): it starts with
the modules this process has already imported, where a fresh interpreter would spend longer starting
than most classic problems take to solve.
"""

from __future__ import annotations

import json
import os
import select
import signal
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from invman.errors import PlannerError
from invman.runtime import interrupt

if TYPE_CHECKING:  # imported where a command runs: bfs and pyperplan never start one
    import subprocess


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
    import subprocess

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


class ForkedCall:
    """``function()`` started in a forked child in its own session (and folder ``cwd``, where given),
    its result read when asked for (``result``) or the child killed (``cancel``): the caller works
    while the child runs. An exception in the child is raised by ``result`` as a PlannerError
    carrying its last line."""

    def __init__(self, function: Callable[[], Any], cwd: str | Path | None = None) -> None:
        read_end, write_end = os.pipe()
        pid = os.fork()
        if pid == 0:  # the child: never returns into the caller's stack
            os.close(read_end)
            _run_child(function, cwd, write_end)
        os.close(write_end)
        self.pid: int | None = pid
        self._read_end = read_end

    def result(self, timeout_s: float, what: str) -> Any:
        """The child's result within ``timeout_s``; on timeout or interruption its group is killed."""
        if self.pid is None:
            raise PlannerError(f"{what} was cancelled before its result was read")
        chunks: list[bytes] = []
        deadline = time.monotonic() + timeout_s
        try:
            while True:
                interrupt.check()  # a safe point for Ctrl-C and SIGTERM every POLL_S while the child runs
                left = deadline - time.monotonic()
                if left <= 0:
                    raise PlannerError(f"{what} did not finish within the --timeout; its process group was killed")
                ready, _, _ = select.select([self._read_end], [], [], min(POLL_S, left))
                if ready:
                    chunk = os.read(self._read_end, 1 << 16)
                    if not chunk:
                        break
                    chunks.append(chunk)
        except BaseException:
            self.cancel()
            raise
        _, status = os.waitpid(self.pid, 0)
        self._close()
        try:
            reply = json.loads(b"".join(chunks).decode()) if chunks else {}
        except (json.JSONDecodeError, UnicodeDecodeError):
            reply = {}
        if "result" in reply:
            return reply["result"]
        why = reply.get("error") or f"exit status {os.waitstatus_to_exitcode(status)}"
        raise PlannerError(f"{what} failed: {str(why)[:300]}")

    def cancel(self) -> None:
        """Kill the child's group (nothing where its result was read already)."""
        if self.pid is not None:
            _kill_child(self.pid)
            self._close()

    def _close(self) -> None:
        os.close(self._read_end)
        self.pid = None


def _run_child(function: Callable[[], Any], cwd: str | Path | None, write_end: int) -> NoReturn:
    """In the forked child: its own session and folder, ``function()``'s result or its error's last
    line written to the pipe as JSON, then exit without unwinding into the parent's stack."""
    code = 0
    try:
        os.setsid()
        if cwd is not None:
            os.chdir(cwd)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        message = json.dumps({"result": function()})
    except BaseException as exc:  # reported to the parent, whatever it was
        import traceback

        last = traceback.format_exception_only(type(exc), exc)[-1].strip()
        message, code = json.dumps({"error": last}), 1
    try:
        with os.fdopen(write_end, "w") as pipe:
            pipe.write(message)
    finally:
        os._exit(code)


def _kill_child(pid: int) -> None:
    """Kill the child's group, or the child alone where it has not made its group yet."""
    try:
        os.killpg(pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    try:
        os.waitpid(pid, 0)
    except ChildProcessError:
        pass
