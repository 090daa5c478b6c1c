"""``invman plan`` imports only what the call needs: bfs and pyperplan plans are checked a second time
without unified-planning, and the planning front end loads no numpy."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

IPC = Path(__file__).parents[2] / "fixtures" / "ipc"


@pytest.mark.parametrize("planner", ["bfs", "pyperplan"])
def test_a_plan_call_loads_neither_unified_planning_nor_numpy(planner):
    code = (
        "import sys; from invman.cli import main; "
        f"rc = main(['plan', {str(IPC / 'gripper' / 'domain.pddl')!r}, {str(IPC / 'gripper' / 'task01.pddl')!r}, "
        f"'--planner', {planner!r}]); "
        "print(rc, 'unified_planning' in sys.modules, 'numpy' in sys.modules, file=sys.stderr)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stderr.split()[-3:] == ["0", "False", "False"], done.stderr
    assert "(move " in done.stdout or "(pick " in done.stdout
