"""An external planner command: ``cmd:TEMPLATE`` with {domain}, {problem} and {plan} placeholders.

The command reads the (negation-compiled) files and writes a plan file: one ``(action arg ...)`` per
line; lines starting with ';' are comments (the IPC format Fast Downward and others write).
"""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Any

from invman.errors import PlannerError
from invman.pddl.features import BEYOND, FRAGMENT
from invman.pddl.task import PlanningTask
from invman.planners.base import Planner
from invman.planners.grounded import GroundTask
from invman.planners.process import run_in_group

PLACEHOLDERS = ("{domain}", "{problem}", "{plan}")


def read_plan_file(path: Path) -> list[str]:
    """Parse a plan file into step strings."""
    steps = []
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise PlannerError(f"plan file {path} is not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith(";"):
            continue
        if not (line.startswith("(") and line.endswith(")")):
            raise PlannerError(f"plan file {path} has a malformed line {line!r}; expected (action arg ...)")
        steps.append(line)
    return steps


class CommandPlanner(Planner):
    """Runs a shell command template; a missing plan file means no plan was found.

    Whatever the files use is the command's business: outside invman's fragment they go to it
    unchanged and unified-planning's validator checks the plan.
    """

    needs_files = True
    supports_negations = False
    features = FRAGMENT | BEYOND

    def __init__(self, template: str) -> None:
        missing = [p for p in PLACEHOLDERS if p not in template]
        if missing:
            raise PlannerError(
                f"planner command {template!r} lacks placeholder(s) {missing}; it needs {list(PLACEHOLDERS)}"
            )
        self.template = template
        self.name = f"cmd:{template}"

    def available(self) -> tuple[bool, str]:
        return True, "external command (checked when run)"

    def search(
        self, task: PlanningTask, grounded: GroundTask, files: tuple[Path, Path] | None, timeout_s: float
    ) -> list[str] | None:
        if files is None:
            raise PlannerError("a planner command reads PDDL files; none were written")
        return self._run(files, timeout_s)

    def search_files(self, domain: Path, problem: Path, timeout_s: float) -> tuple[list[str] | None, Any]:
        return self._run((domain, problem), timeout_s), None

    def _run(self, files: tuple[Path, Path], timeout_s: float) -> list[str] | None:
        import tempfile

        with tempfile.TemporaryDirectory(prefix="invman-plan-") as workdir:
            return self._run_in(files, Path(workdir), timeout_s)

    def _run_in(self, files: tuple[Path, Path], workdir: Path, timeout_s: float) -> list[str] | None:
        import shutil

        # byte-identical copies in the command's own folder: what it writes beside them stays there
        files = (
            Path(shutil.copy(files[0], workdir / "domain.pddl")),
            Path(shutil.copy(files[1], workdir / "problem.pddl")),
        )
        plan_path = workdir / "plan.txt"
        command = self.template.format(
            domain=shlex.quote(str(files[0])), problem=shlex.quote(str(files[1])), plan=shlex.quote(str(plan_path))
        )
        completed = run_in_group(command, timeout_s, workdir, f"planner command {command}", shell=True)
        if completed.returncode == 127:
            raise PlannerError(f"planner command not found: {command} ({completed.stderr.strip()[:200]})")
        if not plan_path.is_file():
            if completed.returncode != 0:
                raise PlannerError(
                    f"planner command exited {completed.returncode} without a plan: {completed.stderr.strip()[-300:]}"
                )
            return None
        return read_plan_file(plan_path)
