"""A replay buffer on disk without pickle: its arrays in an ``.npz`` (read with ``allow_pickle=False``)
and its step infos as stacked arrays per key, or JSON where a key's values do not stack.

SB3's ``save_replay_buffer`` pickles the whole buffer object, and loading a pickle can run any code;
a checkpoint is read back by ``--resume``, so invman writes and reads the buffer's state itself. The
buffer to fill is the one the (safely loaded) model built, so only its contents cross the file.
Only the rows stored so far are written: early in a training the buffer is mostly its unused
allocation, which a checkpoint (and the one a Ctrl-C writes) would otherwise compress every time.
"""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from invman.errors import PolicyError

# a row per stored transition (observations a dict of such arrays in a DictReplayBuffer)
_ROW_FIELDS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts", "ep_start", "ep_length")
_SCALARS = ("pos", "full")


def _encode(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return {"__array__": value.tolist(), "dtype": str(value.dtype)}
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): _encode(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_encode(v) for v in value]
    return value


def _decode(value: Any) -> Any:
    if isinstance(value, dict) and "__array__" in value:
        return np.asarray(value["__array__"], dtype=np.dtype(value["dtype"]))
    if isinstance(value, dict):
        return {k: _decode(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_decode(v) for v in value]
    return value


def _stacked(values: list[Any]) -> np.ndarray | None:
    """The values as one array when they all are same-shaped numbers or booleans, else None."""
    try:
        array = np.asarray(values)
    except (ValueError, TypeError):
        return None
    return array if array.dtype.kind in "biuf" else None


def save_buffer(buffer: Any, path: Path) -> None:
    """Write ``buffer``'s contents (a ReplayBuffer, DictReplayBuffer or HerReplayBuffer) to ``path``."""
    filled = buffer.buffer_size if buffer.full else buffer.pos
    arrays: dict[str, np.ndarray] = {}
    for name in _ROW_FIELDS:
        value = getattr(buffer, name, None)
        if isinstance(value, dict):
            arrays.update({f"{name}/{key}": array[:filled] for key, array in value.items()})
        elif value is not None:
            arrays[name] = value[:filled]
    if hasattr(buffer, "_current_ep_start"):
        arrays["_current_ep_start"] = buffer._current_ep_start
    meta: dict[str, Any] = {name: int(getattr(buffer, name)) for name in _SCALARS}
    infos = getattr(buffer, "infos", None)
    if infos is not None:
        flat = [info for row in infos[:filled] for info in row]
        meta["info_rows"] = [filled, infos.shape[1]]
        meta["info_json"] = {}
        for key in sorted({k for info in flat for k in info}):
            values = [info.get(key) for info in flat]
            stacked = _stacked(values) if all(key in info for info in flat) else None
            if stacked is not None:
                arrays[f"infos/{key}"] = stacked
            else:
                meta["info_json"][key] = _encode(values)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        with archive.open("arrays.npz", "w") as stream:
            np.savez(stream, **arrays)  # type: ignore[arg-type]  # numpy types its keywords as allow_pickle
        archive.writestr("meta.json", json.dumps(meta))


def read_buffer(path: Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays (``observations/KEY``, ``actions``, ``rewards``, ..., ``infos/KEY``) and the rest of a
    buffer file, for whoever reads a buffer without a model (``analyses/critic_values.py``)."""
    try:
        with zipfile.ZipFile(path) as archive:
            meta = json.loads(archive.read("meta.json"))
            with np.load(io.BytesIO(archive.read("arrays.npz")), allow_pickle=False) as stored:
                arrays = {name: stored[name] for name in stored.files}
    except (OSError, KeyError, ValueError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
        raise PolicyError(f"replay buffer {path} does not read as one invman wrote ({exc})") from exc
    return arrays, meta


def load_buffer(buffer: Any, path: Path) -> None:
    """Fill ``buffer`` (built by the model, of the same kind and size) with what ``save_buffer`` wrote:
    its stored rows (a file from before it wrote only those holds every row, and reads the same)."""
    arrays, meta = read_buffer(path)
    pos, full = int(meta["pos"]), bool(meta["full"])
    stored = buffer.buffer_size if full else pos  # the rows a file must hold
    for name, array in arrays.items():
        if name.startswith("infos/"):
            continue
        field, _, key = name.partition("/")
        target = getattr(buffer, field)
        destination = target[key] if key else target
        fits = array.shape[1:] == destination.shape[1:] and stored <= len(array) <= len(destination)
        if array.shape != destination.shape and not (field in _ROW_FIELDS and fits):
            raise PolicyError(f"replay buffer {path}: {name} has shape {array.shape}, the model's {destination.shape}")
        destination[: len(array)] = array
    buffer.pos, buffer.full = pos, full
    if "info_rows" in meta:
        rows, envs = meta["info_rows"]
        columns = {name[len("infos/") :]: array for name, array in arrays.items() if name.startswith("infos/")}
        columns.update({key: _decode(values) for key, values in meta["info_json"].items()})
        for index in range(rows * envs):
            info = {key: values[index] for key, values in columns.items() if values[index] is not None}
            buffer.infos[index // envs, index % envs] = info
