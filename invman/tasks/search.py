"""Where tasks are found: the shipped folders, ``$INVMAN_DOMAINS`` and ``--domains`` folders, by name."""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from invman.errors import ConfigError

# the shipped task folders: package data inside an installed invman, ``domains/`` in a source tree
_INVMAN = Path(__file__).resolve().parents[1]
_PACKAGED = _INVMAN / "domains"
SHIPPED_DOMAINS = _PACKAGED if _PACKAGED.is_dir() else _INVMAN.parent / "domains"
DOMAINS_ENV = "INVMAN_DOMAINS"  # more task folders, searched before the shipped ones (os.pathsep-separated)


def search_path(extra: Sequence[str | Path] = ()) -> list[Path]:
    """Where tasks are looked up, first match wins: ``extra``, then $INVMAN_DOMAINS, then the shipped tasks."""
    given = [Path(p) for p in extra]
    from_env = [Path(p) for p in os.environ.get(DOMAINS_ENV, "").split(os.pathsep) if p]
    # a mistyped folder would otherwise be skipped in silence, and the shipped task of that name used
    for where, folders in (("--domains", given), (f"${DOMAINS_ENV} entry", from_env)):
        for folder in folders:
            if not folder.is_dir():
                state = "is a file" if folder.exists() else "does not exist"
                raise ConfigError(f"{where} {str(folder)!r} {state}; give a folder that holds task folders")
    return [*given, *from_env, SHIPPED_DOMAINS]


def task_folders(domains: Sequence[str | Path] = ()) -> dict[str, Path]:
    """Task name -> folder holding its task.toml, over the search path (earlier folders shadow later ones)."""
    found: dict[str, Path] = {}
    for directory in search_path(domains):
        for toml in sorted(directory.glob("*/task.toml")) if directory.is_dir() else []:
            found.setdefault(toml.parent.name, toml.parent)
    return found


def available_tasks(domains: Sequence[str | Path] = ()) -> list[str]:
    """Names of the task folders found on the search path."""
    return sorted(task_folders(domains))
