"""Ranking trained policies on validation episodes: the order, and bad input before any simulator."""

import pytest

from invman.cli import main
from invman.residual.periodic import EVAL_SEED
from invman.residual.selection import VALIDATION_SEED, copy_best, rank_key


def _result(policy, success, fences, distance):
    return {"policy": policy, "success": success, "fence_violation_rate": fences, "distance_mm": distance}


def test_rank_prefers_success_then_fences_then_distance():
    results = [
        _result("a", 0.99, 0.00, 0.5),
        _result("b", 1.00, 0.01, 0.9),
        _result("c", 1.00, 0.00, 1.2),
        _result("d", 1.00, 0.00, 0.8),
    ]
    assert [r["policy"] for r in sorted(results, key=rank_key)] == ["d", "c", "b", "a"]
    assert VALIDATION_SEED != EVAL_SEED  # never the periodic evaluation's episodes


def test_copy_best_replaces_the_destination(tmp_path):
    best, other = tmp_path / "best.zip", tmp_path / "other.zip"
    best.write_bytes(b"best")
    other.write_bytes(b"other")
    destination = tmp_path / "shipped" / "policy.zip"
    destination.parent.mkdir()
    destination.write_bytes(b"old")
    copy_best([_result(str(best), 1, 0, 0), _result(str(other), 0, 0, 0)], destination)
    assert destination.read_bytes() == b"best"
    assert not destination.with_name("policy.zip.tmp").exists()


def test_select_bad_input(capsys, tmp_path):
    missing = str(tmp_path / "none.zip")
    assert main(["select", "--task", "pushcube", "--policies", missing]) == 2
    assert "none.zip" in capsys.readouterr().err
    assert main(["select", "--task", "pushcube", "--policies", missing, "--episodes", "0"]) == 2
    assert "--episodes must lie in [1, 100000], got 0" in capsys.readouterr().err


@pytest.mark.sim
def test_policies_judged_side_by_side_rank_as_one_after_the_other(pushcube, handoff_setup):
    """Each policy is judged in a world of its own either way: spawned workers give the same numbers."""
    from invman.residual.selection import validate_on

    _, handoffs, _ = handoff_setup
    policies = [pushcube.directory / "policy_reward_alone.zip", pushcube.directory / "policy.zip"]
    alone = validate_on(pushcube, policies, 3, handoffs, workers=1)
    beside = validate_on(pushcube, policies, 3, handoffs, workers=2)
    assert len(alone) == 2 and beside == alone
