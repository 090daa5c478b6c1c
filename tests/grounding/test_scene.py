import json

import pytest

from grounding import GroundingError, SceneGraph
from tests.conftest import make_scene


def test_json_round_trip_is_exact():
    scene = make_scene(cube=(0.1234567890123, -0.3, 0.02), tcp=(1 / 3, 2 / 7, 0.1), width=0.0799999)
    again = SceneGraph.from_json(scene.to_json())
    assert again == scene
    assert again.to_json() == scene.to_json()


def test_missing_field_names_it():
    data = make_scene().to_dict()
    del data["robot"]["gripper_width"]
    with pytest.raises(GroundingError, match="gripper_width"):
        SceneGraph.from_dict(data)


def test_bad_json_and_wrong_vector_length():
    with pytest.raises(GroundingError, match="not valid JSON"):
        SceneGraph.from_json("{nope")
    data = make_scene().to_dict()
    data["objects"][0]["position"] = [0.0, 1.0]
    with pytest.raises(GroundingError, match=r"objects\[0\].position has 2 numbers"):
        SceneGraph.from_json(json.dumps(data))


def test_duplicate_names_rejected():
    scene = make_scene()
    with pytest.raises(GroundingError, match="duplicate"):
        SceneGraph(objects=scene.objects + scene.objects[:1], robot=scene.robot)
