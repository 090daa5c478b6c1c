"""A registry of skills per task (no simulator): invman's own for every task, a folder's skills.py for
that task alone, named errors for a skills.py that raises or exits, no replacing invman's own."""

import shutil

import numpy as np
import pytest

from invman.errors import ConfigError
from invman.sim.skills import BUILTIN_SKILLS, run_named, skill, task_skills
from invman.tasks.config import load_task


def _task_with_skills(tmp_path, pushcube, name: str, code: str):
    folder = tmp_path / name
    shutil.copytree(pushcube.directory, folder, ignore=shutil.ignore_patterns("policy*.zip"))
    (folder / "skills.py").write_text(code)
    text = (folder / "task.toml").read_text().replace('name = "pushcube"', f'name = "{name}"')
    (folder / "task.toml").write_text(text)
    return load_task(folder)


WAVE = "from invman.sim.skills import skill\n\n\n@skill('{name}')\ndef wave(primitives, obj):\n    return ('{name}', primitives, obj)\n"


def test_invmans_skills_are_every_tasks(pushcube):
    assert {"push", "pull", "pick", "place", "put", "lift_to"} <= set(task_skills(pushcube)) == set(BUILTIN_SKILLS)


def test_two_tasks_in_one_process_do_not_see_each_others_skills(tmp_path, pushcube):
    first = _task_with_skills(tmp_path, pushcube, "first", WAVE.format(name="wave_a"))
    second = _task_with_skills(tmp_path, pushcube, "second", WAVE.format(name="wave_b"))
    a, b = task_skills(first), task_skills(second)
    assert "wave_a" in a and "wave_a" not in b and "wave_b" in b and "wave_b" not in a
    assert run_named(a, "wave_a", "P", ("cube",)) == ("wave_a", "P", "cube")
    with pytest.raises(ConfigError, match="no skill 'wave_a'"):
        run_named(b, "wave_a", "P", ("cube",))


@pytest.mark.parametrize(
    ("code", "says"),
    [
        ("raise ValueError('bad')", "failed to import: ValueError: bad"),
        ("import sys\nsys.exit(3)", r"called sys.exit\(3\)"),
        (WAVE.format(name="pick"), "would replace invman's own skill 'pick'"),
    ],
)
def test_a_skills_py_that_raises_exits_or_shadows_is_named(tmp_path, pushcube, code, says):
    task = _task_with_skills(tmp_path, pushcube, "bad", code)
    with pytest.raises(ConfigError, match=says) as caught:
        task_skills(task)
    assert "skills.py" in str(caught.value)


def test_a_task_skill_that_raises_while_running_is_named(tmp_path, pushcube):
    code = "from invman.sim.skills import skill\n\n\n@skill('oops')\ndef oops(primitives, obj):\n    return 1 / 0\n"
    skills = task_skills(_task_with_skills(tmp_path, pushcube, "oops", code))
    with pytest.raises(ConfigError, match="skill 'oops' of the task's skills.py raised ZeroDivisionError"):
        run_named(skills, "oops", "P", ("cube",))


def test_the_decorator_outside_a_skills_py_is_refused():
    with pytest.raises(ConfigError, match="registers a skill of a task folder's skills.py"):
        skill("loose")(lambda primitives: None)


def test_a_turned_box_is_grasped_across_its_nearest_faces():
    from invman.sim.primitives import _face_yaw

    assert _face_yaw(np.radians(30)) == pytest.approx(np.radians(30))
    assert _face_yaw(np.radians(70)) == pytest.approx(np.radians(-20))  # a quarter turn shows the same faces
    assert _face_yaw(np.radians(-160)) == pytest.approx(np.radians(20))
    assert _face_yaw(np.radians(5)) == 0.0 and _face_yaw(np.radians(95)) == 0.0  # squared up by the fingers
    assert all(abs(_face_yaw(y)) <= np.pi / 4 for y in np.linspace(-7, 7, 200))
