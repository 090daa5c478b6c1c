"""Training checkpoints: written whole into a fresh folder, swapped in, the previous one kept.

A run folder holds ``checkpoint/`` (the newest) and ``checkpoint.prev/`` (the one before). A save
writes ``checkpoint.tmp/`` completely (``state.json`` last), then moves ``checkpoint/`` to
``checkpoint.prev/`` and ``checkpoint.tmp/`` to ``checkpoint/``. A kill at any moment leaves at least
one complete folder; ``resumable`` finds the newest one whose files load, and says which files of the
others are damaged.
"""

from __future__ import annotations

import json
import shutil
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from invman.errors import PolicyError
from invman.residual.buffer_file import load_buffer, save_buffer

T = TypeVar("T")
STATE = "state.json"
MANIFEST = "manifest.json"  # each file's size when it was written
BUFFER = "replay_buffer.npz"  # arrays and infos, no pickle (``buffer_file``)
FILES = ("model.zip", BUFFER, STATE)


def _siblings(directory: Path) -> tuple[Path, Path]:
    return directory.with_name(directory.name + ".tmp"), directory.with_name(directory.name + ".prev")


def save_checkpoint(model: Any, directory: Path, state: dict[str, Any]) -> None:
    """Write model, replay buffer and state into a fresh folder, then swap it in."""
    tmp, previous = _siblings(directory)
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    model.save(tmp / "model.zip")
    save_buffer(model.replay_buffer, tmp / BUFFER)
    sizes = {f.name: f.stat().st_size for f in tmp.iterdir()}
    (tmp / MANIFEST).write_text(json.dumps(sizes))  # what a truncated file is told by
    (tmp / STATE).write_text(json.dumps(state))  # last: a folder with state.json is complete
    if directory.exists():
        shutil.rmtree(previous, ignore_errors=True)
        directory.rename(previous)
    tmp.rename(directory)


@dataclass(frozen=True)
class Resumable:
    """A checkpoint folder that passed the checks, its state, and what was wrong with newer ones."""

    directory: Path
    state: dict[str, Any]
    skipped: tuple[str, ...]


def _damage(folder: Path) -> str | None:
    """Why ``folder`` cannot be resumed from (a file named), or None when its files look whole."""
    for name in FILES:
        if not (folder / name).is_file():
            return f"{folder / name} is missing"
    try:
        sizes = json.loads((folder / MANIFEST).read_text()) if (folder / MANIFEST).is_file() else {}
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        return f"{folder / MANIFEST} is damaged ({exc})"
    for name, size in sizes.items():
        path = folder / name
        if not path.is_file() or path.stat().st_size != size:
            return f"{path} is damaged (truncated or replaced: {path.stat().st_size if path.is_file() else 0} of {size} bytes)"
    try:
        state = json.loads((folder / STATE).read_text())
        if not isinstance(state, dict) or not isinstance(state.get("steps"), int):
            return f"{folder / STATE} has no step count"
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        return f"{folder / STATE} is damaged ({exc})"
    try:
        with zipfile.ZipFile(folder / "model.zip") as archive:
            bad = archive.testzip()
        if bad is not None:
            return f"{folder / 'model.zip'} is damaged (member {bad})"
    except (OSError, zipfile.BadZipFile) as exc:
        return f"{folder / 'model.zip'} is damaged ({exc})"
    return None


def load_checkpoint_model(cls: Any, folder: Path, env: Any, known: dict[str, Any]) -> Any:
    """The model of checkpoint ``folder`` (SB3 class ``cls``) and its replay buffer, unpickling nothing:
    ``known`` stands for the pickled entries that matter (``policy.unpickled_free``), the weights are
    read with ``weights_only`` and the buffer from its arrays."""
    from invman.residual.policy import stored_data, unpickled_free

    path = folder / "model.zip"
    model = cls.load(path, env=env, device="cpu", custom_objects=unpickled_free(stored_data(path), known))
    load_buffer(model.replay_buffer, folder / BUFFER)
    return model


def checkpoint_state(folder: Path) -> dict[str, Any] | None:
    """The state a checkpoint folder recorded, or None where it has none that reads."""
    try:
        state = json.loads((folder / STATE).read_text())
    except (OSError, ValueError):
        return None
    return state if isinstance(state, dict) else None


def has_checkpoint(directory: Path) -> bool:
    """Whether any checkpoint folder of ``directory`` exists (whole or not)."""
    return any(folder.exists() for folder in (directory, *_siblings(directory)))


def resume(directory: Path, load: Callable[[Path], T]) -> tuple[T, Resumable]:
    """Load the newest complete checkpoint with ``load``: ``checkpoint/``, else a finished ``.tmp``
    (a kill mid-swap), else ``.prev``; a folder whose files are damaged or fail to load is skipped."""
    tmp, previous = _siblings(directory)
    skipped: list[str] = []
    for folder in (directory, tmp, previous):
        if not folder.exists():
            continue
        why = _damage(folder)
        if why is None:
            try:
                loaded = load(folder)
            except Exception as exc:  # SB3 and torch raise many kinds on a damaged file
                why = f"{folder} does not load ({type(exc).__name__}: {exc})"
            else:
                return loaded, Resumable(folder, json.loads((folder / STATE).read_text()), tuple(skipped))
        skipped.append(why)
    detail = f": {'; '.join(skipped)}" if skipped else ""
    raise PolicyError(f"--resume: no usable checkpoint in {directory.parent}{detail}; train without --resume")
