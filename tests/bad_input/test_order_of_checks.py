"""Class 7, order of checks: a bad policy, planner or output is refused before any simulation starts."""

from __future__ import annotations

import time

import pytest


@pytest.fixture
def not_a_policy(tmp_path):
    path = tmp_path / "policy.zip"
    path.write_bytes(b"PK\x03\x04 not really a zip")
    return path


def _quick(refused, argv, *must_say):
    started = time.monotonic()
    refused(argv, *must_say)
    assert time.monotonic() - started < 5.0, f"{argv} ran the simulator before refusing"


def test_policies_are_checked_first(refused, not_a_policy, tmp_path):
    _quick(refused, ["run", "--task", "pushcube", "--seed", "0", "--policy", not_a_policy], "cannot load policy")
    _quick(
        refused,
        ["eval", "--task", "pushcube", "--method", "policy", "--seeds", "0:3", "--policy", not_a_policy],
        "cannot load policy",
    )
    _quick(refused, ["select", "--task", "pushcube", "--policies", not_a_policy], "cannot load policy")
    _quick(refused, ["eval", "--task", "pushcube", "--method", "policy", "--seeds", "0:3"], "needs --policy")


def test_planners_and_rewards_are_checked_first(refused, tmp_path):
    _quick(refused, ["run", "--task", "pushcube", "--seed", "0", "--planner", "nope"], "unknown planner")
    _quick(
        refused,
        ["eval", "--task", "pushcube", "--method", "replan", "--seeds", "0:2", "--planner", "nope"],
        "unknown planner",
    )
    _quick(
        refused,
        ["train", "--task", "pushcube", "--steps", "100", "--seed", "0", "--out", tmp_path / "t", "--set", "base=x"],
        "unknown base controller 'x'",
    )
    _quick(refused, ["ground", "--task", "pushcube", "--seed", "0", "--after", "fly"], "no skill 'fly'")
