"""Class 6, streams: a reader that goes away (``| head``) ends the command quietly."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from invman.cli import main


class _ClosedPipe:
    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self):
        raise BrokenPipeError(32, "Broken pipe")


def test_every_printing_command_survives_a_closed_stdout(monkeypatch, capsys, pushcube):
    demos = str(pushcube.directory / "generated" / "demos.json")
    generated = pushcube.directory / "generated"
    for argv in (
        ["extract", demos, "--json"],
        ["extract", demos],
        ["planners", "--json"],
        ["tasks"],
        ["plan", str(generated / "domain.pddl"), str(generated / "problem.pddl"), "--json"],
    ):
        monkeypatch.setattr(sys, "stdout", _ClosedPipe())
        assert main(argv) == 0, argv
        assert "Traceback" not in capsys.readouterr().err


@pytest.mark.parametrize("closed", [">&-", "2>&-", ">&- 2>&-"])
def test_a_closed_stream_drops_what_would_go_there_and_the_command_stands(tmp_path, closed, pushcube):
    """``>&-`` and ``2>&-`` in a real shell: the plan is made and written, the exit code is the command's."""
    generated = pushcube.directory / "generated"
    invman = Path(sys.executable).with_name("invman")
    plan, code = tmp_path / "plan.txt", tmp_path / "rc.txt"
    command = f"{invman} plan {generated / 'domain.pddl'} {generated / 'problem.pddl'} --plan-file {plan} {closed}"
    subprocess.run(["bash", "-c", f"{command}; echo $? > {code}"], check=True)
    assert code.read_text().strip() == "0"
    assert "(pick cube goal_)" in plan.read_text()
