"""Class 8, skill sequences: a step the task lacks, a sequence that cannot run in its order, demos of the
wrong skill for a step: one line naming the skill, exit 2."""

from __future__ import annotations

import json
import shutil

import pytest

from invman.tasks.config import load_task


@pytest.fixture
def pyramid(tmp_path):
    """A copy of StackPyramid (its committed demos included) to break."""
    folder = tmp_path / "pyramid"
    shutil.copytree(load_task("stackpyramid").directory, folder, ignore=shutil.ignore_patterns("policy.zip"))
    return folder


def _set_sequence(folder, text):
    toml = folder / "task.toml"
    lines = [
        f"forward_skill = {text}" if line.startswith("forward_skill") else line
        for line in toml.read_text().splitlines()
    ]
    toml.write_text("\n".join(lines) + "\n")


def test_a_sequence_naming_a_skill_the_task_lacks(refused, pyramid):
    _set_sequence(pyramid, '["place_beside", "stack_on_three"]')
    refused(["emit", "--task", pyramid, "--out", pyramid / "out"], "stack_on_three", "[skills.stack_on_three]")


def test_a_sequence_in_an_order_that_cannot_run(refused, pyramid):
    # stack_on_pair needs at_pose(cubeC, srcC), which it deleted the first time
    _set_sequence(pyramid, '["stack_on_pair", "stack_on_pair"]')
    refused(["extract", pyramid / "generated" / "demos.json", "--task", pyramid], "step 2 (stack_on_pair) needs")


def test_demos_of_the_wrong_skill_for_a_step(refused, pyramid):
    demos = pyramid / "generated" / "demos.json"
    data = json.loads(demos.read_text())
    data["demos"] = [d for d in data["demos"] if d["skill"] == "place_beside"]
    demos.write_text(json.dumps(data))
    refused(["extract", demos, "--task", pyramid], "stack_on_pair")
