"""Class 3 of the second sweep: a sweep spec is checked whole before its first job (types, ranges, seeds,
labels that are names, duplicates, the run folder), property-tested over values of every key."""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from invman.errors import ConfigError
from invman.evaluation.sweep import read_spec

GOOD = {"run": "RUN", "tasks": ["pushcube"], "steps": 2500, "train_seeds": "0:1", "eval_seeds": "0:2"}


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_toml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(value)


def _spec(tmp_path, **changes) -> str:
    values = {**GOOD, "run": str(tmp_path / "run"), **changes}
    lines = [f"{key} = {_toml(value)}" for key, value in values.items() if key != "trained"]
    for label, table in values.get("trained", {}).items():
        lines += [f"[trained.{json.dumps(label)}]", *(f"{k} = {_toml(v)}" for k, v in table.items())]
    path = tmp_path / "spec.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_good_spec_reads(tmp_path):
    spec = read_spec(_spec(tmp_path, trained={"ours": {"reward": "ours"}}, untrained=["prefix"]))
    assert spec.tasks == ("pushcube",) and spec.trained[0].label == "ours"


@pytest.mark.parametrize(
    ("changes", "says"),
    [
        ({"tasks": "pushcube"}, "tasks must be a list of strings"),
        ({"tasks": []}, "tasks is empty"),
        ({"tasks": ["pushcube", "pushcube"]}, "more than once"),
        ({"untrained": ["prefix", "prefix"]}, "more than once"),
        ({"untrained": "prefix"}, "must be a list of strings"),
        ({"trained": {"ours": {"prefix": "no"}}}, "prefix must be true or false"),
        ({"trained": {"../../x": {}}}, "a label names files"),
        ({"trained": {"a/b": {}}}, "a label names files"),
        ({"trained": {"ours": {"set": "base=none"}}}, "set must be a list of strings"),
        ({"trained": {"ours": {"steps": "many"}}}, "steps must be a whole number"),
        ({"trained": {"ours": {"reward": "best"}}}, "reward 'best'"),
        ({"steps": 1.5}, "steps must be a whole number"),
        ({"run": ""}, "run must name a folder"),
        ({"eval_seeds": "999999:1000005"}, "training seed"),
        ({"eval_seeds": 5}, "must be a string"),
        ({"screenshots": "yes"}, "screenshots must be true or false"),
    ],
)
def test_bad_specs_are_refused_naming_what_is_wrong(tmp_path, changes, says):
    with pytest.raises(ConfigError, match=says):
        read_spec(_spec(tmp_path, **changes))


def test_a_non_table_trained_value_is_refused(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text('tasks = ["pushcube"]\ntrained = 3\n')
    with pytest.raises(ConfigError, match=r"\[trained\] must be a table"):
        read_spec(path)


def test_a_run_folder_that_is_a_file_is_refused_before_any_job(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(ConfigError, match="is an existing file"):
        read_spec(_spec(tmp_path, run=str(tmp_path / "file")))


VALUES = st.one_of(
    st.text(max_size=12),
    st.integers(-5, 10**9),
    st.booleans(),
    st.floats(allow_nan=False, allow_infinity=False),
    st.lists(st.text(max_size=8), max_size=3),
)


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(key=st.sampled_from(["tasks", "steps", "train_seeds", "eval_seeds", "untrained", "screenshots"]), value=VALUES)
def test_any_value_of_any_key_is_read_or_refused_with_a_config_error(tmp_path, key, value):
    try:
        read_spec(_spec(tmp_path, **{key: value}))
    except ConfigError:
        pass


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ('steps = 1000\n[trained.short]\nreward = "one_sided"\n', "fewer than its first periodic evaluation"),
        ('[trained.still]\nset = ["perturbation=0.005"]\n', "moves no object beyond at_pose's tau"),
    ],
)
def test_an_entry_that_cannot_learn_is_refused_when_read(tmp_path, refused, entry, message):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'run = "{tmp_path / "run"}"\ntasks = ["pushcube"]\n{entry}')
    refused(["sweep", spec], message, "[trained.")


def test_the_old_spelling_of_rl_only_is_read_with_a_notice(tmp_path, capsys):
    old = read_spec(_spec(tmp_path, trained={"no_plan": {"prefix": False}}))
    assert "now spelled rl_only = true" in capsys.readouterr().err
    new = read_spec(_spec(tmp_path, trained={"no_plan": {"rl_only": True}}))
    assert old.trained == new.trained and not new.trained[0].prefix and new.trained[0].method == "rl_only"
