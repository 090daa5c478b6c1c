"""The public Python surface: exported lazily from ``invman``, typed, documented; the README's example runs."""

from __future__ import annotations

import inspect
import subprocess
import sys

import pytest

import invman
from tests.invman.test_envs import _readme_example


def test_every_public_name_is_documented_and_typed():
    for name in invman.__all__:
        function = getattr(invman, name)
        assert inspect.getdoc(function), name
        hints = inspect.signature(function)
        assert hints.return_annotation is not inspect.Signature.empty, name
    with pytest.raises(AttributeError, match="its public names are"):
        invman.nosuch  # noqa: B018


def test_importing_invman_loads_no_simulator_and_no_torch():
    code = (
        "import sys, invman; invman.load_task('pushcube'); print('torch' in sys.modules, 'mani_skill' in sys.modules)"
    )
    done = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert done.stdout.split() == ["False", "False"]


@pytest.mark.sim
def test_the_readmes_python_example_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(_readme_example("## From Python"), "README.md", "exec"), namespace)
    assert (tmp_path / "out" / "domain.pddl").is_file()
    assert namespace["episode"]["success"] in (True, False) and namespace["episode"]["plan"]


@pytest.mark.sim
def test_train_evaluate_and_report_from_python_alone_give_what_the_cli_gives(tmp_path):
    """SAC alone as shipped (cut to a small pool and a few hundred steps): invman.train and invman
    train with the same seed give the same policy; it evaluates and reports from Python alone."""
    import zipfile

    import torch

    from invman.cli import main

    settings = ["base=none", "residual_scale=0.25", "residual_penalty=0", "initial_std=1.0"]
    small = ["handoff_pool=2", "eval_episodes=2", "eval_every=100", "choice_episodes=0", "critic_warmup=50"]
    task = invman.load_task("pushcube", overrides=[*settings, *small])
    run = tmp_path / "run"
    trained = run / "train" / "sac_alone-seed0"
    summary = invman.train(task, 200, 0, trained, progress=False)
    assert summary["steps"] == 200 and (trained / "policy.zip").is_file() and (trained / "learning_curve.png").is_file()
    flags = [part for assignment in [*settings, *small] for part in ("--set", assignment)]
    assert (
        main(["train", "--task", "pushcube", *flags, "--steps", "200", "--seed", "0", "--out", str(tmp_path / "cli")])
        == 0
    )

    def weights(path):
        with zipfile.ZipFile(path) as archive, archive.open("policy.pth") as stream:
            return torch.load(stream, weights_only=True)

    ours, theirs = weights(trained / "policy_last.zip"), weights(tmp_path / "cli" / "policy_last.zip")
    assert ours.keys() == theirs.keys() and all(torch.equal(ours[k], theirs[k]) for k in ours)
    result = invman.evaluate(
        task, "policy", [888001], policy=trained / "policy.zip", out=run / "eval" / "sac_alone-seed0.json"
    )
    assert result["n"] == 1 and (run / "eval" / "sac_alone-seed0.json").is_file()
    invman.evaluate(task, "prefix", [888001], out=run / "eval" / "prefix.json")
    assert invman.report(run).is_file() and (run / "REPORT.md").is_file()
