"""invman fit on bad input: refused before any demo is recorded, naming the value; nothing overwritten."""

from __future__ import annotations

import json

import pytest

from invman.cli import main


def test_out_onto_its_own_demos_is_refused(tmp_path, capsys):
    demos = tmp_path / "demos.json"
    from invman.tasks.config import load_task

    demos.write_text((load_task("pushcube").directory / "generated" / "demos.json").read_text())
    before = demos.read_text()
    assert main(["fit", "--task", "pushcube", "--demos", str(demos), "--out", str(demos)]) == 2
    assert "would overwrite" in capsys.readouterr().err
    assert demos.read_text() == before


@pytest.mark.parametrize("value", ["0", "-1", "x", "1e9"])
def test_min_examples_must_be_a_count(value, capsys):
    assert main(["fit", "--task", "pushcube", "--min-examples", value]) == 2
    assert "--min-examples" in capsys.readouterr().err


def test_demos_of_another_task_are_refused(capsys):
    from invman.tasks.config import load_task

    other = load_task("stackcube").directory / "generated" / "demos.json"
    assert main(["fit", "--task", "pushcube", "--demos", str(other)]) == 2
    assert "record task 'stackcube', not 'pushcube'" in capsys.readouterr().err


def test_a_minimum_above_the_demos_is_refused_naming_the_predicate(capsys):
    assert main(["fit", "--task", "pushcube", "--min-examples", "50"]) == 2
    err = capsys.readouterr().err
    assert "predicate gripper_open" in err and "at least 50" in err


def test_an_out_folder_is_refused(tmp_path, capsys):
    assert main(["fit", "--task", "pushcube", "--out", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_json_shape(capsys):
    assert main(["fit", "--task", "pushcube", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data["predicates"]) == {"at_pose", "gripper_open", "tcp_near", "holding"}
    assert {"parameter", "value", "hand_set", "rule"} <= set(data["predicates"]["holding"]["parameters"][0])


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from grounding import ObjectState, RobotState, SceneGraph  # noqa: E402
from invman.symbolic.fitting import FitError, fit_predicates  # noqa: E402
from invman.tasks.demos import Demo  # noqa: E402
from tests.invman.symbolic.test_fitting import PICK  # noqa: E402

_coordinate = st.floats(-0.5, 0.5, allow_nan=False)
_state = st.tuples(
    st.tuples(_coordinate, _coordinate, st.floats(0.0, 0.5)),
    st.tuples(_coordinate, _coordinate, st.floats(0.0, 0.5)),
    st.floats(0.0, 0.1),
)


def _scene(cube, tcp, width):
    return SceneGraph(
        (ObjectState("cube", "block", cube, size=(0.04, 0.04, 0.04)), ObjectState("src", "pose", (0.0, 0.0, 0.02))),
        RobotState(tcp, gripper_width=width),
    )


@settings(max_examples=150, deadline=None)
@given(pairs=st.lists(st.tuples(_state, _state), min_size=1, max_size=6))
def test_any_demos_fit_or_are_refused_by_name(pairs):
    """Whatever the demos show, the fit returns finite positive numbers or one FitError naming a predicate."""
    demos = [Demo("pick", {"o": "cube", "p": "src"}, _scene(*a), _scene(*b), i, True) for i, (a, b) in enumerate(pairs)]
    try:
        fits = fit_predicates(
            ["at_pose", "gripper_open", "tcp_near", "holding"], demos, (), {"pick": PICK}, {"at_pose": {"tau": 0.01}}
        )
    except FitError as exc:
        assert "predicate " in str(exc)
        return
    for fit in fits.values():
        for value in fit.table().values():
            assert value == value and 0 <= value < float("inf")
        assert fit.table().get("temperature", 1) > 0
