"""Class 3, NaN and infinity: refused in demos, config and options; never written as JSON."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from invman.errors import DemoError
from invman.tasks.demos import load_demos


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_demos_with_non_finite_positions(refused, tmp_path, pushcube, value):
    data = json.loads((pushcube.directory / "generated" / "demos.json").read_text())
    data["demos"][0]["start"]["robot"]["tcp_position"][2] = value
    path = tmp_path / "demos.json"
    path.write_text(json.dumps(data))
    refused(["extract", path, "--skill", "push"], "must be finite")
    refused(["emit", "--task", "pushcube", "--demos", path, "--out", tmp_path / "pddl"], "must be finite")
    assert not (tmp_path / "pddl").exists()


def test_the_json_writers_refuse_nan(tmp_path):
    from invman.errors import ConfigError
    from invman.runtime.atomic import write_json

    with pytest.raises(ConfigError):
        write_json(tmp_path / "x.json", {"distance_mm": float("nan")})


_number = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(), st.text(max_size=4), st.none())


@settings(max_examples=80, deadline=None)
@given(st.lists(_number, min_size=0, max_size=4), _number)
def test_the_demo_loader_accepts_or_refuses_any_numbers(tmp_path_factory, position, width):
    demo = {"name": "cube", "type": "block", "position": position}
    scene = {"objects": [demo], "robot": {"tcp_position": [0, 0, 0.1], "gripper_width": width}}
    path = tmp_path_factory.mktemp("demo") / "demos.json"
    path.write_text(
        json.dumps({"task": "pushcube", "demos": [{"skill": "push", "binding": {}, "start": scene, "end": scene}]})
    )
    try:
        _, demos = load_demos(path)
    except DemoError:
        return
    assert all(abs(v) < float("inf") for v in demos[0].start.get("cube").position)
