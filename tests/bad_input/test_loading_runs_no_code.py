"""Class 1 of the second sweep, loading runs code: a policy file is read without unpickling anything,
and its record of itself (task, observation shapes) must fit the task it is used for."""

from __future__ import annotations

import base64
import json
import os
import zipfile
from pathlib import Path

import cloudpickle
import numpy as np
import pytest

from invman.errors import PolicyError
from invman.pipeline import forward_operator, target_for
from invman.residual.policy import load_policy
from invman.tasks.config import load_task


class _RunsCode:
    def __reduce__(self):
        return (Path.touch, (Path(os.environ["INVMAN_TEST_MARKER"]),))


def _rewritten(source: Path, out: Path, change) -> Path:
    """A copy of the zip ``source`` whose ``data`` JSON is passed through ``change``."""
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(out, "w") as new:
        for item in old.infolist():
            content = old.read(item.filename)
            if item.filename == "data":
                content = json.dumps(change(json.loads(content))).encode()
            new.writestr(item, content)
    return out


def _pickled(obj) -> dict:
    return {":type:": "<class 'x'>", ":serialized:": base64.b64encode(cloudpickle.dumps(obj)).decode()}


@pytest.fixture(scope="module")
def setup(pushcube):
    return pushcube, target_for(pushcube, forward_operator(pushcube))


def test_a_policy_whose_data_would_run_code_loads_and_nothing_runs(setup, tmp_path, monkeypatch):
    config, target = setup
    marker = tmp_path / "ran"
    monkeypatch.setenv("INVMAN_TEST_MARKER", str(marker))

    def plant(data):
        return {**data, "observation_space": _pickled(_RunsCode()), "anything": _pickled(_RunsCode())}

    crafted = _rewritten(config.directory / "policy.zip", tmp_path / "policy.zip", plant)
    model = load_policy(crafted, config, target)
    assert not marker.exists()
    assert model.observation_space["observation"].shape[0] > 0  # the env's own space, not the file's


def test_pickled_policy_kwargs_are_refused_naming_the_file(setup, tmp_path, monkeypatch):
    config, target = setup
    marker = tmp_path / "ran"
    monkeypatch.setenv("INVMAN_TEST_MARKER", str(marker))
    crafted = _rewritten(
        config.directory / "policy.zip",
        tmp_path / "kwargs.zip",
        lambda data: {**data, "policy_kwargs": _pickled(_RunsCode())},
    )
    with pytest.raises(PolicyError, match="kwargs.zip.*policy_kwargs are pickled"):
        load_policy(crafted, config, target)
    assert not marker.exists()


def test_the_safe_load_acts_as_sb3s_own(setup):
    from stable_baselines3 import SAC

    config, target = setup
    path = config.directory / "policy.zip"
    ours = load_policy(path, config, target)
    theirs = SAC.load(path, device="cpu", custom_objects={"replay_buffer_class": None, "replay_buffer_kwargs": {}})
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs = {key: rng.normal(size=box.shape).astype(np.float32) for key, box in ours.observation_space.items()}
        np.testing.assert_array_equal(
            ours.predict(obs, deterministic=True)[0], theirs.predict(obs, deterministic=True)[0]
        )


def test_a_policy_of_another_task_is_refused_naming_both(setup, tmp_path):
    config, target = setup
    other = _rewritten(config.directory / "policy.zip", tmp_path / "other.zip", lambda d: {**d, "task": "pullcube"})
    with pytest.raises(PolicyError, match="trained for task 'pullcube', not for 'pushcube'"):
        load_policy(other, config, target)
    pullcube = load_task("pullcube")  # the same observation shapes: the record tells them apart
    with pytest.raises(PolicyError, match="trained for task 'pullcube', not for 'pushcube'"):
        load_policy(pullcube.directory / "policy.zip", config, target)
    stack = load_task("stackcube")
    with pytest.raises(PolicyError, match="stackcube"):
        load_policy(config.directory / "policy.zip", stack, target_for(stack, forward_operator(stack)))


@pytest.mark.parametrize("content", [b"not a zip", b"PK\x05\x06" + b"\x00" * 18])
def test_a_file_that_is_no_policy_is_refused(setup, tmp_path, content):
    config, target = setup
    path = tmp_path / "junk.zip"
    path.write_bytes(content)
    with pytest.raises(PolicyError, match="junk.zip"):
        load_policy(path, config, target)


def test_settings_that_ask_a_policy_to_act_otherwise_are_refused_naming_both(refused, pushcube):
    policy = pushcube.directory / "policy_reward_alone.zip"
    eval_argv = ["eval", "--task", "pushcube", "--method", "policy", "--seeds", "0:1", "--policy", policy]
    refused([*eval_argv, "--set", "base=restore"], "acts with base 'none', the settings ask for 'restore'")
    shipped = pushcube.directory / "policy.zip"
    refused(["run", "--task", "pushcube", "--seed", "0", "--policy", shipped, "--set", "residual_scale=0.5"], "0.1")
    refused(["select", "--task", "pushcube", "--policies", shipped, "--set", "base=none"], "acts with base 'restore'")


def test_a_policy_trained_with_other_settings_loads_and_says_so(setup, tmp_path, capsys):
    config, target = setup
    other = _rewritten(
        config.directory / "policy.zip", tmp_path / "d.zip", lambda d: {**d, "settings_digest": "0" * 16}
    )
    load_policy(other, config, target)
    assert f"digest {'0' * 16}, these {config.settings_digest}" in capsys.readouterr().err
    same = _rewritten(
        config.directory / "policy.zip", tmp_path / "s.zip", lambda d: {**d, "settings_digest": config.settings_digest}
    )
    load_policy(same, config, target)
    assert capsys.readouterr().err == ""
