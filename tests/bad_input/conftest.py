"""Bad input, one module a class: every case exits 2 with one line on stderr, never a traceback."""

from __future__ import annotations

import pytest

from invman.cli import main


@pytest.fixture
def refused(capsys):
    """Run the CLI and check the house's answer to bad input; return the message."""

    def run(argv: list[str], *must_say: str) -> str:
        code = main([str(a) for a in argv])
        err = capsys.readouterr().err.strip()
        assert code == 2, (argv, code, err)
        assert err.count("\n") == 0 and "error:" in err and "Traceback" not in err, (argv, err)
        for text in must_say:
            assert text in err, (argv, err)
        return err

    return run
