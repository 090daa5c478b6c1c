"""The one registry of skills and primitives (no simulator)."""

import numpy as np
import pytest

from invman.sim.skills import SKILLS, run_named, skill


def test_invmans_skills_are_registered_and_a_decorator_adds_more():
    assert {"push", "pull", "pick", "place", "put", "lift_to"} <= set(SKILLS)

    @skill("test-wave")
    def wave(primitives, obj):
        return ("waved", primitives, obj)

    try:
        assert run_named("test-wave", "P", ("cube",)) == ("waved", "P", "cube")
    finally:
        del SKILLS["test-wave"]


def test_a_turned_box_is_grasped_across_its_nearest_faces():
    from invman.sim.primitives import _face_yaw

    assert _face_yaw(np.radians(30)) == pytest.approx(np.radians(30))
    assert _face_yaw(np.radians(70)) == pytest.approx(np.radians(-20))  # a quarter turn shows the same faces
    assert _face_yaw(np.radians(-160)) == pytest.approx(np.radians(20))
    assert _face_yaw(np.radians(5)) == 0.0 and _face_yaw(np.radians(95)) == 0.0  # squared up by the fingers
    assert all(abs(_face_yaw(y)) <= np.pi / 4 for y in np.linspace(-7, 7, 200))
