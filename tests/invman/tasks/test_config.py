import tomllib

import pytest

from invman.errors import ConfigError
from invman.tasks.config import load_task


def test_pushcube_loads(pushcube):
    assert pushcube.env_id == "PushCube-v1"
    assert [p.name for p in pushcube.skill("push")] == ["o", "from", "to"]
    assert pushcube.predicates["at_pose"].params["tau"] == 0.01


def test_unknown_task_lists_valid():
    with pytest.raises(ConfigError, match=r"unknown task 'nope'.*pushcube"):
        load_task("nope")


def test_malformed_and_incomplete_toml(tmp_path):
    bad = tmp_path / "task.toml"
    bad.write_text("[task\nname=1")
    with pytest.raises(ConfigError, match="malformed TOML"):
        load_task(bad)
    bad.write_text("[task]\nname='x'\n")
    with pytest.raises(ConfigError):
        load_task(bad)


def test_unknown_predicate_in_toml(tmp_path, pushcube):
    text = (pushcube.directory / "task.toml").read_text().replace("[predicates.holding]", "[predicates.grasped]")
    path = tmp_path / "task.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match="unknown predicate 'grasped'"):
        load_task(path)


def test_unknown_skill(pushcube):
    with pytest.raises(ConfigError, match="no skill 'fly'"):
        pushcube.skill("fly")


def test_unknown_residual_setting(tmp_path, pushcube):
    text = (pushcube.directory / "task.toml").read_text() + "\n[residual]\ncurriculum_posture = 1\n"
    path = tmp_path / "task.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=r"unknown key\(s\) \['curriculum_posture'\]"):
        load_task(path)


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        ("residual_scale = 0.0", "residual_scale must be > 0"),
        ("residual_scale = 3.0", r"residual_scale must lie in \(0, 2\]"),
        ("initial_std = -1.0", "initial_std must be > 0"),
        ("critic_warmup = -1", "critic_warmup must be >= 0"),
        ("relabel_goals = -1", "relabel_goals must be >= 0"),
        ("checkpoint_every = 0", "checkpoint_every must be >= 1"),
        ("eval_every = 0", "eval_every must be >= 1"),
        ("eval_episodes = 0", "eval_episodes must be >= 1"),
        ("handoff_pool = 0", "handoff_pool must be >= 1"),
        ("episode_steps = true", "episode_steps must be a number, got True"),
        ("perturbation = nan", "perturbation must be finite"),
        ("perturbation = 50.0", "at most 0.2"),
        ("base = 1", "base must be the name of a base controller"),
        ('gripper = "open"', r"gripper must be one of \['delta', 'target'\], got 'open'"),
        ("episode_steps = 2.5", "episode_steps must be a whole number"),
    ],
)
def test_bad_residual_settings(tmp_path, pushcube, setting, message):
    assert "residual" not in tomllib.loads((pushcube.directory / "task.toml").read_text())  # every default
    path = tmp_path / "task.toml"
    path.write_text((pushcube.directory / "task.toml").read_text() + f"\n[residual]\n{setting}\n")
    with pytest.raises(ConfigError, match=message):
        load_task(path)


def test_a_task_config_pickles_for_the_pool_workers_and_stays_read_only():
    import pickle

    config = load_task("stackpyramid", overlay={"residual": {"sac": {"train_freq": 3}}})
    copy = pickle.loads(pickle.dumps(config))
    assert copy == config and copy.residual.sac.train_freq == 3
    with pytest.raises(TypeError):
        copy.skills["another"] = ()  # type: ignore[index]


def test_no_shipped_task_restates_a_residual_default():
    """A task.toml's [residual] and [residual.sac] say what the task changes; a restated default would
    be a second place for it (and go stale when the default moves)."""
    import tomllib
    from dataclasses import fields

    from invman.tasks.search import SHIPPED_DOMAINS
    from invman.tasks.settings import ResidualSettings, SacSettings

    defaults, sac_defaults = ResidualSettings(), SacSettings()
    for path in sorted(SHIPPED_DOMAINS.glob("*/task.toml")):
        residual = tomllib.loads(path.read_text()).get("residual", {})
        for name in {f.name for f in fields(ResidualSettings)} - {"sac"}:
            if name in residual:
                assert residual[name] != getattr(defaults, name), f"{path}: [residual] {name} is its default"
        for name, value in residual.get("sac", {}).items():
            value = tuple(value) if isinstance(value, list) else value
            assert value != getattr(sac_defaults, name), f"{path}: [residual.sac] {name} is its default"


def test_no_shipped_task_restates_a_primitive_default():
    import tomllib

    from invman.tasks.search import SHIPPED_DOMAINS
    from invman.tasks.settings import PrimitiveSettings

    defaults = PrimitiveSettings()
    for path in sorted(SHIPPED_DOMAINS.glob("*/task.toml")):
        for name, value in tomllib.loads(path.read_text()).get("primitives", {}).items():
            assert value != getattr(defaults, name), f"{path}: [primitives] {name} is its default"


def test_the_settings_digest_follows_what_a_policy_sees_not_how_it_learned(pushcube):
    """A SAC-alone policy (no base, its own reach and spread) loads under the task's default
    settings without a notice; other predicate numbers or another episode length change the digest."""
    import dataclasses

    def with_residual(**changes):
        return dataclasses.replace(pushcube, residual=dataclasses.replace(pushcube.residual, **changes))

    alone = with_residual(base="none", residual_scale=0.25, initial_std=1.0, choice_episodes=0)
    assert alone.settings_digest == pushcube.settings_digest
    sac = dataclasses.replace(pushcube.residual.sac, gamma=0.95)
    assert with_residual(sac=sac).settings_digest == pushcube.settings_digest
    assert with_residual(episode_steps=60).settings_digest != pushcube.settings_digest  # the time feature
    assert with_residual(handoff_height=0.08).settings_digest != pushcube.settings_digest
    first = next(iter(pushcube.predicate_config))
    other = {**pushcube.predicate_config, first: {**pushcube.predicate_config[first], "_probe": 1}}
    assert dataclasses.replace(pushcube, predicate_config=other).settings_digest != pushcube.settings_digest


def _turncube_with(tmp_path, old: str, new: str):
    text = (load_task("turncube").directory / "task.toml").read_text()
    assert old in text
    path = tmp_path / "task.toml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            'shape = "box"',
            'shape = "cylinder"',
            r"\[predicates.oriented\] is over block objects, and \[objects.cube\] is a cylinder",
        ),
        (
            'shape = "box"',
            'shape = "cone"',
            r"\[objects.cube\] shape must be one of \['box', 'cylinder', 'sphere'\], got 'cone'",
        ),
        (
            "symmetry = 1.5707963",
            "symmetry = 3.1415927",
            r"\[predicates.oriented\] symmetry 3.1415927 rad is not that of",
        ),
        ("tol = 0.0872665", "tol = 0.8", r"predicate oriented: tol 0.8 rad is at or beyond half its symmetry"),
        (
            'action = "position_yaw"',
            'action = "pose"',
            r"\[residual\] action must be one of \['position', 'position_yaw'\]",
        ),
        ("yaw_perturbation = 0.174533", "yaw_perturbation = 1.0", r"yaw_perturbation is a turn in rad, at most pi/4"),
        ('title = "TurnCube"', 'title = "Turn Cube!"', r"\[task\] title must be a name of letters and digits"),
    ],
)
def test_an_orientation_the_shape_cannot_show_is_refused_naming_it(tmp_path, old, new, message):
    with pytest.raises(ConfigError, match=message):
        _ = load_task(_turncube_with(tmp_path, old, new)).predicates


def test_a_box_of_a_rectangular_footprint_repeats_every_half_turn(tmp_path):
    path = _turncube_with(tmp_path, "size = [0.04, 0.04, 0.04]", "size = [0.06, 0.04, 0.04]")
    with pytest.raises(ConfigError, match=r"repeats every 3.1415927 rad\); give symmetry = 3.1415927"):
        load_task(path)


def test_the_title_names_the_gym_id_and_defaults_to_the_env_ids_spelling(pushcube):
    assert pushcube.title == "PushCube" and load_task("turncube").title == "TurnCube"
