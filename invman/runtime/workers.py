"""What every worker process invman spawns does first: end when the process that spawned it ends.

A pool's own shutdown needs its parent alive: a training killed by SIGKILL (or the machine's memory
guard) would leave its idle workers behind, each holding a simulator.
"""

from __future__ import annotations

import os
import threading


def exit_with_parent() -> None:
    """In a spawned worker: exit as soon as its parent process has ended (nothing where there is none)."""
    import multiprocessing

    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent.sentinel,), daemon=True).start()


def _exit_with(sentinel: int) -> None:
    from multiprocessing.connection import wait

    wait([sentinel])
    os._exit(1)
