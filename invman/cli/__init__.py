"""The ``invman`` command line; ``main(argv)`` is testable and returns the exit code.

Exit codes: 0 success, 1 a planning problem without a plan (``plan``), 2 bad input (one line on
stderr), 130 interrupted (Ctrl-C or SIGTERM). ``parser.py`` builds the argparse tree from the
registries, ``commands.py`` holds one function a subcommand.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from invman.errors import USER_ERRORS
from invman.runtime.interrupt import deferred_interrupts


def _os_error_line(exc: OSError) -> str:
    where = f" {exc.filename!r}" if exc.filename else ""
    return f"cannot use{where}: {exc.strerror or exc}"


def _open_closed_streams() -> None:
    """A stream the caller closed (``>&-``, ``2>&-``) is None in Python: what would go there is dropped,
    as for a reader that went away, and the command's work and exit code stand."""
    for name in ("stdout", "stderr"):
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w"))  # noqa: SIM115 (lives until exit)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; user errors print one line and return 2."""
    from invman.cli.parser import build_parser

    _open_closed_streams()
    parser = build_parser(argv if argv is not None else sys.argv[1:])
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a bad option (one line already printed)
        return int(exc.code or 0) if not isinstance(exc.code, str) else 2
    try:
        with deferred_interrupts():
            return int(args.func(args))
    except USER_ERRORS as exc:
        print(f"invman {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except UnicodeDecodeError as exc:
        print(f"invman {args.command}: error: an input file is not UTF-8 text ({exc.reason})", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader went away (``invman extract --json | head``): stop quietly, and keep the
        # interpreter's last flush of stdout from failing again
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115 (lives until exit)
        return 0
    except OSError as exc:
        print(f"invman {args.command}: error: {_os_error_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"invman {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
