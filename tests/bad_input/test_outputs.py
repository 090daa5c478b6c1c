"""Class 6, outputs onto inputs: every output the parser declares, pointed at every kind of input and at
the task folder, is refused before any work (exit 2, one line naming both), and nothing read changes.

The commands and their output options come from the parser itself (``invman_output`` marks them), so
a new command or output flag is covered without editing this file; only the values of the other
required options are filled in here, and a new required option without one fails the test.
"""

from __future__ import annotations

import argparse
import hashlib
import inspect
import shutil
from pathlib import Path

import pytest

import invman
from invman.cli import main
from invman.cli.parser import build_parser
from invman.errors import OutputError
from invman.tasks.search import SHIPPED_DOMAINS

REFUSALS = ("would overwrite", "lies in the task folder", "would write the same file")


@pytest.fixture()
def world(tmp_path, monkeypatch):
    """A copy of PushCube as a task folder on the search path, and inputs outside it."""
    domains = tmp_path / "domains"
    task = domains / "pc"
    shutil.copytree(SHIPPED_DOMAINS / "pushcube", task)
    monkeypatch.setenv("INVMAN_DOMAINS", str(domains))
    inputs = tmp_path / "inputs"
    inputs.mkdir()
    files = {
        "demos": inputs / "demos.json",
        "config_overlay": inputs / "overlay.toml",
        "policy": inputs / "policy.zip",
        "handoffs": inputs / "handoffs.pt",
        "domain": inputs / "domain.pddl",
        "problem": inputs / "problem.pddl",
    }
    shutil.copy(task / "generated" / "demos.json", files["demos"])
    files["config_overlay"].write_text("[residual]\nepisode_steps = 50\n")
    shutil.copy(task / "policy.zip", files["policy"])
    files["handoffs"].write_bytes(b"not read: the output check comes first")
    shutil.copy(task / "generated" / "domain.pddl", files["domain"])
    shutil.copy(task / "generated" / "problem.pddl", files["problem"])
    return tmp_path, task, files


def _digest(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def _commands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _outputs(command: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in command._actions if getattr(a, "invman_output", None)]


def _argv(name: str, command: argparse.ArgumentParser, task: Path, files: dict[str, Path], out: Path) -> list[str]:
    """The command with every required value filled in, every input option given, outputs elsewhere."""
    fill = {
        "task": str(task),
        "seed": "0",
        "n": "1",
        "steps": "1",
        "method": "policy",
        "seeds": "888001:888002",
        "policies": str(files["policy"]),
        "domain": str(files["domain"]),
        "problem": str(files["problem"]),
        "demos": str(files["demos"]),
        "video": str(out / "episode.mp4"),
    }
    argv = [name]
    for action in command._actions:
        if isinstance(action, argparse._HelpAction) or getattr(action, "invman_output", None):
            continue
        given = fill.get(action.dest) if action.required or not action.option_strings else None
        if given is None and action.dest in files and action.dest not in ("domain", "problem"):
            given = str(files[action.dest])  # an optional input: given, so an output can be pointed at it
        if given is None and action.dest == "video" and name == "run":
            given = fill["video"]
        if given is None:
            assert not action.required, f"invman {name}: no value for the required {action.dest}; add one here"
            continue
        argv += [given] if not action.option_strings else [action.option_strings[0], given]
    return argv


def _targets(argv: list[str], task: Path, files: dict[str, Path]) -> list[Path]:
    """What an output may not be: each input the call is given, the task folder and files in it."""
    given = [p for p in files.values() if str(p) in argv]
    return [*given, task, task / "task.toml", task / "policy.zip", task / "generated" / "demos.json"]


def _with_output(argv: list[str], action: argparse.Action, target: Path) -> list[str]:
    if action.option_strings:
        return [*argv, action.option_strings[0], str(target)]
    return [argv[0], str(target), *argv[1:]]


def test_the_parser_marks_every_output_and_there_are_some():
    commands = _commands()
    marked = {name: [a.dest for a in _outputs(p)] for name, p in commands.items()}
    assert marked["emit"] == ["out"] and marked["plan"] == ["plan_file"] and marked["report"] == ["run_dir"]
    for name, command in commands.items():  # an unmarked option that looks like an output is a missed one
        for action in command._actions:
            looks_like_output = action.dest in ("out", "copy_to", "plan_file", "video", "videos", "strip", "run_dir")
            assert not looks_like_output or getattr(action, "invman_output", None), f"{name} {action.dest}"


def test_every_output_option_onto_every_input_is_refused_and_nothing_changes(world, capsys):
    tmp_path, task, files = world
    out = tmp_path / "elsewhere"
    before = _digest(tmp_path)
    tried = 0
    for name, command in _commands().items():
        for action in _outputs(command):
            argv = _argv(name, command, task, files, out)
            for target in _targets(argv, task, files):
                code = main(_with_output(argv, action, target))
                err = capsys.readouterr().err
                shown = f"invman {' '.join(_with_output(argv, action, target))}"
                assert code == 2, f"{shown}: exit {code}, {err}"
                assert any(r in err for r in REFUSALS) and len(err.strip().splitlines()) == 1, f"{shown}: {err}"
                assert str(target) in err or target.name in err, f"{shown}: {err}"
                tried += 1
    assert tried > 60
    assert _digest(tmp_path) == before


def test_two_outputs_of_one_call_onto_one_file_are_refused(world, capsys):
    tmp_path, task, _ = world
    video = tmp_path / "same.mp4"
    argv = ["run", "--task", str(task), "--seed", "0", "--video", str(video), "--strip", str(video)]
    assert main(argv) == 2 and "would write the same file" in capsys.readouterr().err


def test_every_api_function_that_writes_refuses_the_task_folder(world):
    tmp_path, task, files = world
    config = invman.load_task(task)
    destinations = {"out": task / "task.toml", "plan_file": files["domain"], "copy_to": task / "policy.zip"}
    destinations |= {"workdir": task, "video": task / "v.mp4", "videos": task, "run_dir": task}
    calls = {
        "record_demos": lambda **kw: invman.record_demos(config, 1, **kw),
        "fit": lambda **kw: invman.fit(config, **kw),
        "emit": lambda **kw: invman.emit(config, **kw),
        "plan": lambda **kw: invman.plan(files["domain"], files["problem"], **kw),
        "run_episode": lambda **kw: invman.run_episode(config, 0, **kw),
        "evaluate": lambda **kw: invman.evaluate(config, "prefix", [888001], **kw),
        "train": lambda **kw: invman.train(config, 1, 0, **kw),
        "select": lambda **kw: invman.select(config, [files["policy"]], **kw),
        "report": lambda **kw: invman.report(**kw),
    }
    before = _digest(tmp_path)
    writers = []
    for name in invman.__all__:
        parameters = inspect.signature(getattr(invman, name)).parameters
        for parameter in parameters:
            if parameter in destinations:
                writers.append(name)
                assert name in calls, f"invman.{name} writes ({parameter}); add a call of it here"
                with pytest.raises(OutputError):
                    calls[name](**{parameter: destinations[parameter]})
    assert {"emit", "train", "evaluate", "select", "report", "plan"} <= set(writers)
    assert _digest(tmp_path) == before


def test_a_sweep_into_a_task_folder_or_with_clashing_labels_is_refused(world, refused):
    tmp_path, task, _ = world
    spec = tmp_path / "spec.toml"
    spec.write_text(f'run = "{task}"\ntasks = ["pc"]\n')
    refused(["sweep", spec], "lies in the task folder")
    spec.write_text(
        f'run = "{tmp_path / "sweep"}"\ntasks = ["pc"]\nsteps = 2500\n[trained.Ours]\nreward = "one_sided"\n'
        '[trained.ours]\nreward = "one_sided"\n'
    )
    refused(["sweep", spec], "would both write")


def test_a_report_into_a_task_folder_is_refused(world, refused):
    _, task, _ = world
    refused(["report", task], "lies in the task folder")
