"""Adding a task needs no change in invman: a new task folder, found by --domains, runs end to end."""

from __future__ import annotations

import json
import shutil

import pytest

from invman.cli import main


@pytest.fixture
def mytask(tmp_path, pushcube):
    """pushcube copied under another name, with one threshold changed and no committed demos or policy."""
    folder = tmp_path / "domains" / "mypush"
    shutil.copytree(pushcube.directory, folder, ignore=shutil.ignore_patterns("generated", "policy.zip"))
    toml = folder / "task.toml"
    text = toml.read_text().replace('name = "pushcube"', 'name = "mypush"').replace("delta = 0.30", "delta = 0.32")
    toml.write_text(text)
    return folder


@pytest.mark.sim
def test_a_copied_task_runs_demos_extract_emit_plan_and_run(mytask, tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    domains = ["--domains", str(mytask.parent)]
    assert main([*domains, "tasks", "--json"]) == 0
    assert "mypush" in {t["name"] for t in json.loads(capsys.readouterr().out)["tasks"]}
    demos = tmp_path / "demos.json"
    assert main([*domains, "demos", "--task", "mypush", "-n", "2", "--seed", "10000", "--out", str(demos)]) == 0
    capsys.readouterr()
    assert main([*domains, "extract", str(demos), "--json"]) == 0
    operator = json.loads(capsys.readouterr().out)
    assert operator["add"] == ["at_pose(?o,?to)"]
    out = tmp_path / "pddl"
    assert main([*domains, "emit", "--task", "mypush", "--demos", str(demos), "--out", str(out)]) == 0
    assert "(:domain mypush_inverse)" in (out / "problem.pddl").read_text()
    capsys.readouterr()
    assert main(["plan", str(out / "domain.pddl"), str(out / "problem.pddl"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["plan"] == ["(pick cube goal_)", "(place cube src)"]
    capsys.readouterr()
    assert main([*domains, "run", "--task", "mypush", "--seed", "3", "--json"]) == 0
    run = json.loads(capsys.readouterr().out)
    assert run["valid"] and run["plan"] == ["(pick cube goal_)", "(place cube src)"]
    assert not (mytask / "generated").exists()  # the task folder is never written into
    assert list((tmp_path / "cache" / "invman").glob("mypush-*/demos.json"))


@pytest.mark.sim
def test_a_task_folder_registers_a_skill_of_its_own(mytask, tmp_path, capsys):
    (mytask / "skills.py").write_text(
        "from invman.sim.skills import skill\n\n\n"
        "@skill('shove')\n"
        "def shove(primitives, obj, source, goal):\n"
        "    return primitives.push(obj, source, goal)\n"
    )
    toml = mytask / "task.toml"
    toml.write_text(
        toml.read_text().replace(
            "[skills.push]",
            '[skills.shove]\nparameters = [["o", "block", "cube"], ["from", "pose", "src"], ["to", "pose", "goal"]]\n\n[skills.push]',
        )
    )
    demos = tmp_path / "shove.json"
    argv = [
        "--domains",
        str(mytask.parent),
        "demos",
        "--task",
        "mypush",
        "-n",
        "1",
        "--seed",
        "10000",
        "--skill",
        "shove",
    ]
    assert main([*argv, "--out", str(demos)]) == 0
    assert json.loads(demos.read_text())["demos"][0]["skill"] == "shove"


def test_skills_and_primitives_without_implementation_fail_at_load_time(mytask, capsys):
    toml = mytask / "task.toml"
    toml.write_text(
        toml.read_text().replace(
            "[skills.push]", '[skills.fly]\nparameters = [["o", "block", "cube"]]\n\n[skills.push]'
        )
    )
    assert main(["--domains", str(mytask.parent), "ground", "--task", "mypush", "--seed", "0"]) == 2
    err = capsys.readouterr().err
    assert "[skills.fly] has no implementation" in err and "task.toml" in err
    toml.write_text(toml.read_text().replace('[skills.fly]\nparameters = [["o", "block", "cube"]]\n\n', ""))
    primitives = mytask / "primitives.pddl"
    primitives.write_text(primitives.read_text().replace("(:action place", "(:action teleport"))
    # the actions come from the symbolic side (the simulator reads no PDDL): refused before any episode
    assert main(["--domains", str(mytask.parent), "run", "--task", "mypush", "--seed", "0"]) == 2
    assert "action 'teleport' has no primitive" in capsys.readouterr().err


@pytest.mark.sim
def test_a_task_folder_without_predicate_numbers_is_fitted_and_runs(mytask, tmp_path, capsys, monkeypatch):
    """Only at_pose's tau given: demos, fit, extract, emit, plan and run, the fit's overlay passed on."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    toml = mytask / "task.toml"
    head, _, rest = toml.read_text().partition("[predicates.at_pose]")
    toml.write_text(head + "[predicates.at_pose]\ntau = 0.01\n\n" + rest[rest.index("[extraction]") :])
    domains = ["--domains", str(mytask.parent)]
    demos, overlay = tmp_path / "demos.json", tmp_path / "fitted.toml"
    assert main([*domains, "demos", "--task", "mypush", "-n", "3", "--seed", "10000", "--out", str(demos)]) == 0
    assert main([*domains, "extract", str(demos)]) == 2  # no thresholds yet: refused, naming invman fit
    assert "invman fit --task mypush" in capsys.readouterr().err
    assert main([*domains, "fit", "--task", "mypush", "--demos", str(demos), "--out", str(overlay)]) == 0
    assert "wrote" in capsys.readouterr().out
    fitted = ["--config-overlay", str(overlay)]
    assert main([*domains, "extract", str(demos), "--task", "mypush", *fitted, "--json"]) == 0
    operator = json.loads(capsys.readouterr().out)
    assert operator["pre"] == ["at_pose(?o,?from)", "gripper_open()", "tcp_near(?o)"]
    assert operator["add"] == ["at_pose(?o,?to)"] and operator["del"] == ["at_pose(?o,?from)"]
    out = tmp_path / "pddl"
    assert main([*domains, "emit", "--task", "mypush", *fitted, "--demos", str(demos), "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["plan", str(out / "domain.pddl"), str(out / "problem.pddl"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["plan"] == ["(pick cube goal_)", "(place cube src)"]
    assert main([*domains, "run", "--task", "mypush", *fitted, "--seed", "3", "--json"]) == 0
    run = json.loads(capsys.readouterr().out)
    assert run["valid"] and run["success"]
    # without the overlay, run fits the numbers itself (once: cached) and says so in one line
    assert main([*domains, "run", "--task", "mypush", "--seed", "3", "--json"]) == 0
    ran = capsys.readouterr()
    assert json.loads(ran.out)["success"] and "fitted them from its demos" in ran.err
    assert main([*domains, "run", "--task", "mypush", "--seed", "4", "--json"]) == 0
    assert "using the fit made before" in capsys.readouterr().err
