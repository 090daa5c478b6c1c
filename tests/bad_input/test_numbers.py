"""Class 2, seeds and numbers: checked before any simulation starts; property-based over the validators."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from invman.cli import main
from invman.errors import ConfigError
from invman.tasks.config import load_task
from invman.tasks.overrides import setting_overlay
from tests.conftest import PDDL

EVAL = ["eval", "--task", "pushcube", "--method", "prefix"]


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "--task", "pushcube", "--seed", "-1"],
        ["run", "--task", "pushcube", "--seed", str(2**32)],
        [*EVAL, "--seeds", f"{2**32 - 2}:{2**32 + 5}"],
        [*EVAL, "--seeds", "²:5"],
        [*EVAL, "--seeds", "0:100000000000"],
        ["plan", PDDL / "hanoi-domain.pddl", PDDL / "hanoi-3.pddl", "--timeout", "inf"],
        ["plan", PDDL / "hanoi-domain.pddl", PDDL / "hanoi-3.pddl", "--timeout", "1e20"],
        ["plan", PDDL / "hanoi-domain.pddl", PDDL / "hanoi-3.pddl", "--timeout", "nan"],
        ["plan", PDDL / "hanoi-domain.pddl", PDDL / "hanoi-3.pddl", "--timeout", "-5"],
        ["run", "--task", "pushcube", "--seed", "0", "--perturbation", "nan"],
        ["run", "--task", "pushcube", "--seed", "0", "--perturbation", "50"],
        ["demos", "--task", "pushcube", "-n", "0", "--seed", "0", "--out", "x.json"],
        ["select", "--task", "pushcube", "--policies", "p.zip", "--episodes", "0"],
        ["train", "--task", "pushcube", "--steps", "-3", "--seed", "0", "--out", "x"],
    ],
)
def test_bad_numbers_on_the_command_line(refused, argv):
    refused(argv)


@pytest.mark.parametrize("value", ["-1:5", "-3", "-x", "-0.5:2"])
def test_a_value_that_starts_with_a_dash_gets_the_options_own_check(refused, value):
    """argparse would read ``-1:5`` as an option and answer "expected one argument"."""
    err = refused([*EVAL, "--seeds", value])
    assert "expected one argument" not in err and "--seeds" in err, err


@pytest.mark.parametrize(
    "setting",
    [
        "checkpoint_every=0",
        "eval_every=0",
        "eval_episodes=0",
        "handoff_pool=0",
        "episode_steps=true",
        "perturbation=nan",
        "perturbation=-0.01",
        "residual_scale=inf",
        "predicates.at_pose.tau=-0.01",
        "predicates.at_pose.tau=true",
        "predicates.gripper_open.temperature=0",
        "handoff.theta=1.5",
        "gamma=2",
        "net_arch=[0]",
        "objects.cube.size=[1]",
        'handoff.check=["foo(bar)"]',
        'handoff.check=["at_pose(cube,nowhere)"]',
        'forward.push.push_steps="x"',
        "skills.push.parameters=3",
        "residual=3",
        "primitives.speed=nan",
        "poses.src.radius=-1",
        # a typo'd table, or a table no task has, is refused, never ignored
        "predicate.at_pose.tau=0.5",
        "a.b.c=1",
        "residul.base=none",
        # every number has a range; SB3's settings are checked at load
        "episode_steps=1e12",
        "handoff_pool=1000000",
        'ent_coef="banana"',
        "ent_coef=auto_x",
        "ent_coef=-1",
        "buffer_size=1",
        "base=teleport",
        # the curriculum lost (results/NOTES.md): its settings are gone, and refused as unknown
        "curriculum_start=0.01",
    ],
)
def test_bad_settings(refused, setting):
    sets = [part for assignment in setting.split(" ") for part in ("--set", assignment)]
    refused([*EVAL, "--seeds", "0:1", *sets])


@settings(max_examples=60, deadline=None)
@given(st.text(max_size=24), st.text(max_size=24))
def test_any_setting_is_accepted_or_refused_with_a_config_error(key, value):
    try:
        load_task("pushcube", overlay=setting_overlay([f"{key}={value}"]))
    except ConfigError:
        pass


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["--seed", "--timeout", "--perturbation", "--seeds", "-n"]), st.text(max_size=16))
def test_any_option_value_is_exit_2_or_accepted(option, value):
    """Parsing alone (the command then fails on the missing task or file, before any simulation)."""
    argv = {
        "--seed": ["ground", "--task", "nosuch", "--seed", value],
        "--timeout": ["plan", "nosuch.pddl", "nosuch.pddl", "--timeout", value],
        "--perturbation": ["run", "--task", "nosuch", "--seed", "0", "--perturbation", value],
        "--seeds": ["eval", "--task", "nosuch", "--method", "prefix", "--seeds", value],
        "-n": ["demos", "--task", "nosuch", "-n", value, "--seed", "0", "--out", "x.json"],
    }[option]
    assert main(argv) == 2
