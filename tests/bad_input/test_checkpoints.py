"""Class 5, checkpoints and caches: damaged files name themselves, the previous checkpoint takes over,
a kill mid-swap is recovered, a handoff cache belongs to the settings that made it."""

from __future__ import annotations

import json
import os
from pathlib import Path

import gymnasium as gym
import pytest
from stable_baselines3 import SAC

from invman.errors import ConfigError, PolicyError
from invman.residual.checkpoint import has_checkpoint, load_checkpoint_model, resume, save_checkpoint
from invman.residual.handoffs import HandoffSnapshot
from invman.symbolic.structs import Literal


def _model() -> SAC:
    model = SAC("MlpPolicy", gym.make("Pendulum-v1"), learning_starts=10, buffer_size=200, seed=0, device="cpu")
    model.learn(20)
    return model


def _load(folder: Path) -> SAC:
    from stable_baselines3.common.type_aliases import TrainFreq, TrainFrequencyUnit
    from stable_baselines3.sac.policies import MlpPolicy

    env = gym.make("Pendulum-v1")
    known = {
        "policy_class": MlpPolicy,
        "observation_space": env.observation_space,
        "action_space": env.action_space,
        "train_freq": TrainFreq(1, TrainFrequencyUnit.STEP),
    }
    return load_checkpoint_model(SAC, folder, env, known)


@pytest.fixture(scope="module")
def model():
    return _model()


def _two_checkpoints(model, tmp_path) -> Path:
    target = tmp_path / "checkpoint"
    save_checkpoint(model, target, {"steps": 100})
    save_checkpoint(model, target, {"steps": 200})
    return target


@pytest.mark.parametrize("damaged", ["model.zip", "state.json", "replay_buffer.npz"])
def test_a_damaged_file_falls_back_to_the_previous_checkpoint(model, tmp_path, damaged):
    target = _two_checkpoints(model, tmp_path)
    path = target / damaged
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 3])  # truncated
    _, found = resume(target, _load)
    assert found.state == {"steps": 100} and found.directory.name == "checkpoint.prev"
    assert any(damaged in why for why in found.skipped)


def test_a_kill_between_the_two_renames_is_recovered(model, tmp_path):
    target = _two_checkpoints(model, tmp_path)
    save_checkpoint(model, target, {"steps": 300})
    # as if killed after checkpoint/ moved to checkpoint.prev/ and before checkpoint.tmp/ moved in
    target.rename(tmp_path / "checkpoint.tmp")
    assert has_checkpoint(target)
    _, found = resume(target, _load)
    assert found.state == {"steps": 300}


def test_nothing_usable_names_every_damaged_file(model, tmp_path):
    target = _two_checkpoints(model, tmp_path)
    for folder in (target, tmp_path / "checkpoint.prev"):
        (folder / "model.zip").write_bytes(b"not a zip")
    with pytest.raises(PolicyError, match=r"no usable checkpoint.*checkpoint/model.zip.*checkpoint.prev/model.zip"):
        resume(target, _load)


def test_resume_without_any_checkpoint_fails_before_the_simulator(refused, tmp_path):
    refused(
        ["train", "--task", "pushcube", "--steps", "6000", "--seed", "0", "--out", tmp_path, "--resume"],
        "no checkpoint",
    )


def test_a_handoff_cache_of_other_settings_is_not_reused(tmp_path, pushcube):
    import dataclasses

    import torch

    from invman.residual.handoffs import _cached, cache_key

    cache = tmp_path / "handoffs.pt"
    snap = HandoffSnapshot(
        7, {"actors": {"cube": torch.zeros(13)}}, {"src": (0.1, 0.0, 0.02)}, (Literal.parse("not on(a,b)"),)
    )
    assert _cached(cache, cache_key(pushcube, "handoff"), lambda: [snap]) == [snap]  # made and stored
    read = _cached(cache, cache_key(pushcube, "handoff"), lambda: pytest.fail("should reuse"))
    assert [(r.seed, r.pose_positions, r.waived) for r in read] == [(7, {"src": (0.1, 0.0, 0.02)}, snap.waived)]
    other = dataclasses.replace(pushcube, residual=dataclasses.replace(pushcube.residual, handoff_height=0.08))
    again = HandoffSnapshot(8, {}, {})
    assert _cached(cache, cache_key(other, "handoff"), lambda: [again]) == [again]
    with pytest.raises(ConfigError, match="no valid handoff"):
        _cached(tmp_path / "empty.pt", cache_key(pushcube, "handoff"), lambda: [])
    assert not (tmp_path / "empty.pt").exists()  # an empty pool is never cached
    cache.write_bytes(b"truncated")
    with pytest.raises(ConfigError, match="damaged"):
        _cached(cache, cache_key(pushcube, "handoff"), lambda: [])


class _RunsCode:
    def __reduce__(self):
        return (Path.touch, (Path(os.environ["INVMAN_TEST_MARKER"]),))


def test_a_handoff_pool_that_would_run_code_is_refused_and_nothing_runs(tmp_path, pushcube, monkeypatch):
    import torch

    from invman.residual.handoffs import _cached, cache_key

    marker = tmp_path / "ran"
    monkeypatch.setenv("INVMAN_TEST_MARKER", str(marker))
    cache = tmp_path / "handoffs.pt"
    torch.save({"key": cache_key(pushcube, "handoff"), "snapshots": [_RunsCode()]}, cache)
    with pytest.raises(ConfigError, match="holds objects other than"):
        _cached(cache, cache_key(pushcube, "handoff"), lambda: pytest.fail("should refuse, not remake"))
    assert not marker.exists()


def test_select_with_a_missing_handoff_cache_is_refused(refused, tmp_path, pushcube):
    missing = tmp_path / "nowhere" / "handoffs.pt"
    refused(
        ["select", "--task", "pushcube", "--policies", pushcube.directory / "policy.zip", "--handoffs", missing],
        "is not a file",
    )
    assert not missing.parent.exists()


def test_state_json_is_plain_json(model, tmp_path):
    target = _two_checkpoints(model, tmp_path)
    assert json.loads((target / "state.json").read_text()) == {"steps": 200}


def test_two_writers_of_one_run_folder_the_second_is_refused(tmp_path):
    from invman.runtime.atomic import run_lock

    with run_lock(tmp_path, "invman train"):
        with pytest.raises(ConfigError, match="in use by another invman train"):
            with run_lock(tmp_path, "invman train"):
                pass
    with run_lock(tmp_path, "invman train"):  # free again once the first is done
        pass


def test_resume_of_another_tasks_run_is_refused_before_its_pool_is_touched(tmp_path, pushcube, refused):
    import zipfile

    run = tmp_path / "run"
    (run / "checkpoint").mkdir(parents=True)
    with zipfile.ZipFile(run / "checkpoint" / "model.zip", "w") as archive:
        archive.writestr("data", json.dumps({"task": "pullcube", "reward": "ours"}))
    for name in ("replay_buffer.npz", "state.json"):
        (run / "checkpoint" / name).write_text("{}")
    (run / "handoffs.pt").write_bytes(b"pullcube's pool")
    argv = ["train", "--task", "pushcube", "--steps", "10", "--seed", "0", "--out", run, "--resume"]
    refused(argv, "trains task 'pullcube'")
    refused([*argv, "--reward", "two_sided"], "trains task 'pullcube'")
    assert (run / "handoffs.pt").read_bytes() == b"pullcube's pool"


def test_a_checkpoint_reloads_its_buffer_whole_and_unpickles_nothing(model, tmp_path):
    target = _two_checkpoints(model, tmp_path)
    loaded, _ = resume(target, _load)
    size = model.replay_buffer.size()
    assert loaded.replay_buffer.size() == size > 0
    for name in ("observations", "actions", "rewards", "dones"):
        assert (getattr(loaded.replay_buffer, name)[:size] == getattr(model.replay_buffer, name)[:size]).all()
    import zipfile

    with zipfile.ZipFile(target / "replay_buffer.npz") as archive:
        assert sorted(archive.namelist()) == ["arrays.npz", "meta.json"]
