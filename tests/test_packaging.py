"""`pip install .` (not editable) gives a working invman: the task folders ship as package data and
nothing is written into the installed package."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The wheel installed with --no-deps in a fresh venv that sees this project's dependencies only."""
    tmp = tmp_path_factory.mktemp("wheel")
    # build from a copy: setuptools leaves build/ and *.egg-info/ in the tree it builds
    source = tmp / "source"
    shutil.copytree(
        ROOT, source, ignore=shutil.ignore_patterns(".*", "results", "runs", "build", "*.egg-info", "__pycache__")
    )
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w", tmp / "dist", source],
        check=True,
        capture_output=True,
    )
    (wheel,) = (tmp / "dist").glob("invman-*.whl")
    venv = tmp / "venv"
    subprocess.run([sys.executable, "-m", "venv", venv], check=True)
    python = venv / "bin" / "python"
    subprocess.run([python, "-m", "pip", "install", "-q", "--no-deps", wheel], check=True, capture_output=True)
    site = subprocess.run(
        [python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout.strip()
    # the project's own site-packages after the venv's: its dependencies, but not its editable invman
    # (a path line in a .pth file does not run the .pth files of that folder)
    (Path(site) / "project-deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return venv, Path(site)


def _run(venv: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "INVMAN_DOMAINS")}
    return subprocess.run([venv / "bin" / "invman", *args], cwd=cwd, capture_output=True, text=True, env=env)


def test_the_installed_package_plans_and_emits_the_shipped_task(installed, tmp_path):
    venv, site = installed
    where = subprocess.run(
        [venv / "bin" / "python", "-c", "import invman.tasks.search as c; print(c.__file__, c.SHIPPED_DOMAINS)"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert Path(where[0]).is_relative_to(site) and Path(where[1]).is_relative_to(site)
    before = sorted(p.relative_to(site) for p in (site / "invman").rglob("*") if "__pycache__" not in p.parts)
    planners = _run(venv, "planners", cwd=tmp_path)
    assert planners.returncode == 0 and "bfs" in planners.stdout, planners.stderr
    tasks = _run(venv, "tasks", "--json", cwd=tmp_path)
    assert tasks.returncode == 0 and '"pushcube"' in tasks.stdout, tasks.stderr
    emitted = _run(venv, "emit", "--task", "pushcube", "--out", str(tmp_path / "pddl"), cwd=tmp_path)
    assert emitted.returncode == 0, emitted.stderr
    shipped = site / "invman" / "domains" / "pushcube" / "generated"
    assert (tmp_path / "pddl" / "domain.pddl").read_text() == (shipped / "domain.pddl").read_text()
    after = sorted(p.relative_to(site) for p in (site / "invman").rglob("*") if "__pycache__" not in p.parts)
    assert after == before  # nothing written into the installed package


def test_every_shipped_task_folder_is_listed_as_package_data():
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    folders = {
        f"invman.domains.{'.'.join(p.relative_to(ROOT / 'domains').parts)}"
        for p in (ROOT / "domains").rglob("*")
        if p.is_dir() and "__pycache__" not in p.parts
    }
    assert folders <= listed, f"add to pyproject.toml's packages: {sorted(folders - listed)}"
