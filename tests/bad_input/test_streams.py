"""Class 6, streams: a reader that goes away (``| head``) ends the command quietly."""

from __future__ import annotations

import sys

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
