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
