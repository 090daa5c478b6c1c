"""Atomic file output: write beside the target, then rename, so a crash never leaves half a file."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from invman.errors import ConfigError


def _umask_mode() -> int:
    """0o666 under the process umask: what an ordinary ``open(path, "w")`` would give."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _check_ancestor(path: Path, start: Path, what: str) -> Path:
    """The first existing folder from ``start`` upwards must be a writable folder."""
    ancestor = start
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ConfigError(f"{what} {str(path)!r}: {str(ancestor)!r} is a file, not a folder")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise ConfigError(f"{what} {str(path)!r}: folder {str(ancestor)!r} is not writable")
    return path


def check_writable(path: str | Path) -> Path:
    """Fail before any work when ``path`` cannot be written as a file (a folder there, no permission)."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError(f"output {str(path)!r} is a folder; give a file path")
    return _check_ancestor(path, path.parent, "output")


def check_folder(path: str | Path) -> Path:
    """Fail before any work when ``path`` cannot be an output folder (a file there, no permission)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ConfigError(f"output folder {str(path)!r} is an existing file; give a folder path")
    return _check_ancestor(path, path, "output folder")


def _staged(path: Path, text: str) -> str:
    """Write ``text`` to a temporary file beside ``path``; return its name."""
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            stream.write(text)
        os.chmod(tmp, _umask_mode())  # mkstemp makes files private
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return tmp


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (parents are created)."""
    return write_texts({Path(path): text})[0]


def _through_links(path: Path) -> Path:
    """Where a write to ``path`` lands: a symbolic link's target, so the link stays a link."""
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def write_texts(files: dict[Path, str]) -> list[Path]:
    """Write a set of files together: every one is staged before any is replaced, so a failure while
    writing leaves the old set whole (the renames that follow are each atomic)."""
    staged: dict[Path, str] = {}
    try:
        for path, text in files.items():
            staged[_through_links(Path(path))] = _staged(_through_links(Path(path)), text)
        for path, tmp in staged.items():
            os.replace(tmp, path)
    except BaseException:
        for tmp in staged.values():
            Path(tmp).unlink(missing_ok=True)
        raise
    return list(staged)


def json_text(data: Any) -> str:
    """Indented JSON; NaN and infinity are refused (they are not JSON)."""
    try:
        return json.dumps(data, indent=2, allow_nan=False) + "\n"
    except ValueError as exc:
        raise ConfigError(f"refusing to write a non-finite number as JSON: {exc}") from exc


def write_json(path: str | Path, data: Any) -> Path:
    """Write ``data`` as indented JSON atomically."""
    return write_text(path, json_text(data))


def write_bytes_via(path: str | Path, writer: Any) -> Path:
    """Call ``writer(tmp_path)`` to produce a file, then move it onto ``path`` atomically."""
    path = _through_links(Path(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(handle)
    try:
        writer(tmp)
        os.chmod(tmp, _umask_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextlib.contextmanager
def run_lock(folder: Path, what: str) -> Iterator[None]:
    """Hold ``folder``'s lock while the block runs: a second writer of the same run folder is refused,
    not let in to interleave its checkpoints with the first's. The lock goes with the process (a kill
    leaves none behind)."""
    import fcntl

    handle = open(folder / ".lock", "w")  # noqa: SIM115 (closed below)
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ConfigError(
                f"{str(folder)!r} is in use by another {what}; wait for it to end, or write into another folder"
            ) from None
        yield
    finally:
        handle.close()
