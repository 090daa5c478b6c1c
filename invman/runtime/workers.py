"""What every worker process invman spawns does first (``start_worker``).

- It ends when the process that spawned it ends: a pool's own shutdown needs its parent alive, so a
  training killed by SIGKILL (or the machine's memory guard) would leave its idle workers behind,
  each holding a simulator.
- It takes one tensor thread: the workers and their parent share the machine's cores.
- It ignores Ctrl-C, which reaches the whole process group: the parent honours it and shuts its pool
  down; a worker that raised too would print its own traceback.
"""

from __future__ import annotations

import os
import signal
import threading


def start_worker() -> None:
    """In a spawned worker, before its own set-up: exit with the parent, one thread, no Ctrl-C."""
    import multiprocessing

    import torch

    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent.sentinel,), daemon=True).start()
    torch.set_num_threads(1)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _exit_with(sentinel: int) -> None:
    from multiprocessing.connection import wait

    wait([sentinel])
    os._exit(1)
