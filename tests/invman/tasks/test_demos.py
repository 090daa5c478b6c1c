"""Demo files: round trip, and every malformed file is one DemoError naming the file."""

import json

import pytest

from invman.errors import DemoError
from invman.tasks.demos import Demo, load_demos, save_demos
from tests.conftest import make_scene


def test_demo_file_errors(tmp_path):
    with pytest.raises(DemoError, match="does not exist"):
        load_demos(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(DemoError, match="not valid JSON"):
        load_demos(bad)
    bad.write_text('{"task": "pushcube", "demos": [{"skill": "push"}]}')
    with pytest.raises(DemoError, match=r"demos\[0\]"):
        load_demos(bad)


def test_demo_round_trip(tmp_path):
    demo = Demo("push", {"o": "cube"}, make_scene(), make_scene(cube=(0.2, 0, 0.02)), seed=1, success=True)
    save_demos(tmp_path / "d.json", "pushcube", [demo])
    assert load_demos(tmp_path / "d.json")[1] == [demo]


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "x", None, True])
def test_non_finite_or_non_numeric_positions_are_refused(tmp_path, pushcube, bad):
    data = json.loads((pushcube.directory / "generated" / "demos.json").read_text())
    data["demos"][1]["end"]["objects"][0]["position"][0] = bad
    path = tmp_path / "demos.json"
    path.write_text(json.dumps(data))  # json writes NaN / Infinity, which Python's reader accepts
    with pytest.raises(DemoError, match=r"demos\[1\].*objects\[0\]\.position\[0\]"):
        load_demos(path)
