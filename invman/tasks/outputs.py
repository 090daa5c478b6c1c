"""Outputs never land on inputs: the one check every command and API function that writes calls first.

A user who points ``--out`` at the task's own ``task.toml``, an evaluation's JSON at the shipped
policy, or ``emit`` at the task folder finds out only when the task no longer loads or the policy is
gone. So before any work starts, every output path a call was given is compared, after resolving
links and ``..``, with everything the call reads and with every task folder on the search path (a
task folder is never written into, whatever the command). A clash is refused naming the output, what
it would overwrite and what to give instead.
"""

from __future__ import annotations

import fnmatch
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from invman.errors import OutputError
from invman.tasks.search import task_folders

Input = tuple[str, "str | Path | None"]  # what it is ("the policy"), where it is


@dataclass(frozen=True)
class Output:
    """One output of a call: the option that named it, its path, and for a folder what is written in it.

    ``writes``: the entries of the folder the call writes (glob patterns of their first path part);
    an input lying under one of them would be overwritten. A folder the call owns whole (a run
    folder) lists its own layout, so the inputs it keeps there (a run's ``handoffs.pt``) stay allowed.
    """

    option: str
    path: str | Path
    folder: bool = False
    writes: tuple[str, ...] = ()


def _resolved(path: str | Path) -> Path:
    return Path(os.path.realpath(os.path.expanduser(str(path))))


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def check_outputs(
    outputs: Sequence[Output],
    inputs: Iterable[Input] = (),
    task_folder: str | Path | None = None,
    domains: Sequence[str | Path] = (),
) -> None:
    """Refuse (OutputError) an output that is an input, would write over one, lies in a task folder
    (``task_folder`` or any on the search path of ``domains``), or is another output's path."""
    given = [(output.option, _resolved(output.path), output) for output in outputs]
    read = [(what, str(path), _resolved(path)) for what, path in inputs if path is not None]
    folders = {name: _resolved(folder) for name, folder in task_folders(domains).items()}
    if task_folder is not None:
        folders.setdefault(Path(task_folder).name, _resolved(task_folder))
    for option, target, output in given:
        shown = str(output.path)
        for name, folder in folders.items():
            if _inside(target, folder):
                raise OutputError(
                    f"{option} {shown!r} lies in the task folder {str(folder)!r} ({name}), which invman never "
                    f"writes into; give a path outside it, e.g. runs/{name}/{target.name if target != folder else ''}"
                )
        for what, path, source in read:
            if source == target or (output.folder and _written_in(source, target, output.writes)):
                raise OutputError(
                    f"{option} {shown!r} would overwrite {what} {path!r}, which this call reads; "
                    f"give another {'folder' if output.folder else 'path'}"
                )
    for index, (option, target, output) in enumerate(given):
        for other_option, other, other_output in given[index + 1 :]:
            if (
                target == other
                or (output.folder and _written_in(other, target, output.writes))
                or (other_output.folder and _written_in(target, other, other_output.writes))
            ):
                raise OutputError(
                    f"{option} {str(output.path)!r} and {other_option} {str(other_output.path)!r} would write "
                    "the same file; give each its own path"
                )


def _written_in(path: Path, folder: Path, writes: tuple[str, ...]) -> bool:
    """Whether ``path`` lies in what the call writes in ``folder`` (all of it where ``writes`` is empty)."""
    if folder not in path.parents:
        return False
    if not writes:
        return True
    first = path.relative_to(folder).parts[0]
    return any(fnmatch.fnmatchcase(first, pattern) for pattern in writes)
