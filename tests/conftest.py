"""Shared fixtures: hand-built scenes and the PushCube config."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from grounding import ObjectState, RobotState, SceneGraph
from invman.tasks.config import TaskConfig, load_task

FIXTURES = Path(__file__).parent / "fixtures"
PDDL = FIXTURES / "pddl"


@pytest.fixture(scope="session")
def pushcube() -> TaskConfig:
    return load_task("pushcube")


def make_scene(
    cube=(0.0, 0.0, 0.02), tcp=(0.0, 0.0, 0.1), width=0.08, src=(0.0, 0.0, 0.02), goal=(0.2, 0.0, 0.02)
) -> SceneGraph:
    return SceneGraph(
        objects=(
            ObjectState("cube", "block", cube, size=(0.04, 0.04, 0.04)),
            ObjectState("src", "pose", src),
            ObjectState("goal", "pose", goal, size=(0.2, 0.2, 0.0)),
        ),
        robot=RobotState(tcp, gripper_width=width),
    )


@pytest.fixture
def scene() -> SceneGraph:
    return make_scene()


def process_gone(pid: int) -> bool:
    """Whether no process ``pid`` exists (a killed child that was also reaped)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    return False
