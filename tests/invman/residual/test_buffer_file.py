import io
import json
import zipfile

import gymnasium as gym
import numpy as np
import pytest

from invman.errors import PolicyError
from invman.residual.buffer_file import load_buffer, read_buffer, save_buffer

SPACE = gym.spaces.Dict(
    {
        "observation": gym.spaces.Box(-1.0, 1.0, (5,), np.float32),
        "achieved_goal": gym.spaces.Box(-1.0, 1.0, (3,), np.float32),
        "desired_goal": gym.spaces.Box(-1.0, 1.0, (3,), np.float32),
    }
)
ACTIONS = gym.spaces.Box(-1.0, 1.0, (4,), np.float32)
FIELDS = ("actions", "rewards", "dones", "timeouts")


def _buffer(size: int = 500):
    from stable_baselines3.common.buffers import DictReplayBuffer

    return DictReplayBuffer(size, SPACE, ACTIONS, device="cpu")


def _filled(count: int, size: int = 500):
    buffer, rng = _buffer(size), np.random.default_rng(count)
    for _ in range(count):
        obs = {k: rng.uniform(-1, 1, (1, *box.shape)).astype(np.float32) for k, box in SPACE.spaces.items()}
        after = {k: rng.uniform(-1, 1, (1, *box.shape)).astype(np.float32) for k, box in SPACE.spaces.items()}
        buffer.add(obs, after, rng.uniform(-1, 1, (1, 4)), rng.normal(size=1), np.array([False]), [{}])
    return buffer


def _same(a, b) -> None:
    assert (a.pos, a.full) == (b.pos, b.full)
    for name in ("observations", "next_observations"):
        for key in SPACE.spaces:
            np.testing.assert_array_equal(getattr(a, name)[key], getattr(b, name)[key])
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_a_partly_filled_buffer_writes_only_its_rows_and_reads_back_the_same(tmp_path):
    buffer = _filled(37)
    save_buffer(buffer, tmp_path / "buffer.npz")
    arrays, meta = read_buffer(tmp_path / "buffer.npz")
    assert meta["pos"] == 37 and {len(array) for array in arrays.values()} == {37}
    again = _buffer()
    load_buffer(again, tmp_path / "buffer.npz")
    _same(buffer, again)


def test_a_full_buffer_that_wrapped_round_trips(tmp_path):
    buffer = _filled(130, size=100)
    assert buffer.full and buffer.pos == 30
    save_buffer(buffer, tmp_path / "buffer.npz")
    again = _buffer(100)
    load_buffer(again, tmp_path / "buffer.npz")
    _same(buffer, again)


def _write(path, arrays, meta) -> None:
    with zipfile.ZipFile(path, "w") as archive:
        stream = io.BytesIO()
        np.savez(stream, **arrays)
        archive.writestr("arrays.npz", stream.getvalue())
        archive.writestr("meta.json", json.dumps(meta))


def _every_row(buffer) -> dict[str, np.ndarray]:
    """The arrays as the buffer holds them, allocation and all: how files were written before."""
    arrays = {
        f"{name}/{k}": getattr(buffer, name)[k] for name in ("observations", "next_observations") for k in SPACE.spaces
    }
    return arrays | {name: getattr(buffer, name) for name in FIELDS}


def test_a_file_holding_every_allocated_row_still_reads(tmp_path):
    buffer = _filled(12)
    _write(tmp_path / "old.npz", _every_row(buffer), {"pos": 12, "full": False})
    again = _buffer()
    load_buffer(again, tmp_path / "old.npz")
    _same(buffer, again)


def test_a_file_with_fewer_rows_than_it_says_it_stored_is_refused(tmp_path):
    arrays = {name: array[:5] for name, array in _every_row(_filled(12)).items()}
    _write(tmp_path / "short.npz", arrays, {"pos": 12, "full": False})
    with pytest.raises(PolicyError, match=r"has shape \(5,"):
        load_buffer(_buffer(), tmp_path / "short.npz")


def test_more_rows_than_the_models_buffer_holds_are_refused(tmp_path):
    save_buffer(_filled(40), tmp_path / "buffer.npz")
    with pytest.raises(PolicyError, match=r"has shape \(40,.*the model's \(10,"):
        load_buffer(_buffer(10), tmp_path / "buffer.npz")
