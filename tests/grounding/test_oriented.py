"""``oriented(o, p)``: an object's turn about z against a pose's, folded into the shape's symmetry."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from grounding import GroundingError, ObjectState, RobotState, SceneGraph, build_repertoire
from grounding.predicates import SceneArrays, yaw_of

TOL, QUARTER = math.radians(5), math.pi / 2


def _quat(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


def _scene(cube_yaw: float, pose_yaw: float, pose_has_yaw: bool = True) -> SceneGraph:
    return SceneGraph(
        (
            ObjectState("cube", "block", (0.0, 0.0, 0.02), _quat(cube_yaw), (0.04, 0.04, 0.04)),
            ObjectState("src", "pose", (0.0, 0.0, 0.02), _quat(pose_yaw), has_yaw=pose_has_yaw),
        ),
        RobotState((0.0, 0.0, 0.2)),
    )


def _oriented() -> object:
    table = {"tol": TOL, "symmetry": QUARTER, "temperature": 0.02, "scale": 0.17, "tolerance": 0.09}
    return build_repertoire({"oriented": table})["oriented"]


@pytest.mark.parametrize(
    ("turn_deg", "holds"),
    [
        (0, True),
        (4.9, True),
        (-4.9, True),
        (5.1, False),
        (30, False),
        (-30, False),
        (90, True),
        (-90, True),
        (184, True),
        (45, False),
        (86, True),
        (80, False),
    ],
)
def test_a_quarter_turn_of_a_cube_is_the_same_orientation(turn_deg, holds):
    predicate = _oriented()
    pose_yaw = 0.7  # any pose orientation: only the difference counts
    margin = float(predicate.margin(_scene(pose_yaw + math.radians(turn_deg), pose_yaw), ("cube", "src")))
    assert (margin > 0) is holds


@settings(max_examples=200, deadline=None)
@given(turn=st.floats(-10.0, 10.0, allow_nan=False), pose=st.floats(-math.pi, math.pi, allow_nan=False))
def test_the_margin_is_tol_minus_the_folded_error(turn, pose):
    margin = float(_oriented().margin(_scene(pose + turn, pose), ("cube", "src")))
    folded = min(abs(turn) % QUARTER, QUARTER - abs(turn) % QUARTER)
    assert margin == pytest.approx(TOL - folded, abs=1e-6)
    assert TOL - QUARTER / 2 - 1e-9 <= margin <= TOL + 1e-9


def test_a_pose_with_no_orientation_is_never_matched():
    margin = float(_oriented().margin(_scene(0.0, 0.0, pose_has_yaw=False), ("cube", "src")))
    assert margin == pytest.approx(TOL - QUARTER / 2)


def test_batched_numpy_and_torch_agree():
    scenes = [_scene(math.radians(d), 0.0) for d in (0.0, 3.0, 20.0, -40.0)]
    arrays = SceneArrays.stack(scenes)
    numpy_margins = np.asarray(_oriented().margin(arrays, ("cube", "src")))
    torched = SceneArrays(
        {k: torch.as_tensor(v) for k, v in arrays.positions.items()},
        {k: torch.as_tensor(v) for k, v in arrays.sizes.items()},
        torch.as_tensor(arrays.tcp_position),
        torch.as_tensor(arrays.gripper_width),
        {k: torch.as_tensor(v) for k, v in arrays.yaws.items()},
    )
    torch_margins = _oriented().margin(torched, ("cube", "src")).numpy()
    assert numpy_margins.shape == (4,)
    np.testing.assert_allclose(numpy_margins, torch_margins, atol=1e-9)
    np.testing.assert_allclose(numpy_margins, TOL - np.radians([0.0, 3.0, 20.0, 40.0]), atol=1e-9)


def test_yaw_of_reads_the_turn_about_z():
    for yaw in (-3.0, -1.0, 0.0, 0.5, 3.1):
        assert yaw_of(_quat(yaw)) == pytest.approx(yaw)


@pytest.mark.parametrize(
    ("tol", "symmetry", "message"),
    [
        (math.radians(45), QUARTER, "at or beyond half its symmetry"),
        (math.radians(50), QUARTER, "at or beyond half its symmetry"),
        (0.05, 0.0, "symmetry must be a turn in"),
        (0.05, 7.0, "symmetry must be a turn in"),
    ],
)
def test_a_tolerance_the_symmetry_cannot_tell_apart_is_refused(tol, symmetry, message):
    table = {"tol": tol, "symmetry": symmetry, "temperature": 0.02, "scale": 0.17, "tolerance": 0.09}
    with pytest.raises(GroundingError, match=f"predicate oriented: .*{message}"):
        build_repertoire({"oriented": table})


def test_an_object_without_an_orientation_is_named():
    scene = SceneGraph((ObjectState("src", "pose", (0.0, 0.0, 0.0)),), RobotState((0.0, 0.0, 0.2)))
    arrays = SceneArrays.from_scene(scene)
    arrays = SceneArrays(arrays.positions, arrays.sizes, arrays.tcp_position, arrays.gripper_width, {"src": 0.0})
    arrays.positions["cube"] = np.zeros(3)
    with pytest.raises(GroundingError, match="object 'cube' has no orientation"):
        _oriented().margin(arrays, ("cube", "src"))


def test_a_scene_keeps_a_pose_without_orientation_through_json():
    scene = _scene(0.3, 0.0, pose_has_yaw=False)
    again = SceneGraph.from_json(scene.to_json())
    assert again == scene and not again.get("src").has_yaw and again.get("cube").has_yaw
    assert "has_yaw" not in _scene(0.3, 0.0).to_json()  # written only where false: older files stay the same
