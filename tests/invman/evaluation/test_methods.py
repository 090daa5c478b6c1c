"""The evaluation methods on real held-out episodes: each method's end state, and episodes independent of order."""

from __future__ import annotations

import pytest

from invman.errors import ConfigError
from invman.evaluation.methods import METHODS, evaluate, get_method, summarise


def test_the_registry_names_every_method_and_refuses_others():
    assert set(METHODS) == {"prefix", "random", "policy", "scripted", "replan", "rewind", "rl_only"}
    assert {name for name, m in METHODS.items() if m.needs_policy} == {"policy", "rl_only"}
    with pytest.raises(ConfigError, match=r"unknown method 'nope'; valid are \['prefix'"):
        get_method("nope")


@pytest.mark.sim
def test_evaluation_methods_on_one_held_out_seed(pushcube):
    prefix = evaluate(pushcube, "prefix", range(3, 4), progress=False)[0]
    assert prefix.steps == 0 and prefix.distance_mm > 5.0  # seed 3's perturbation moves the cube ~2 cm
    assert prefix.failing == ["at_pose(cube,src)"]  # the episode records which literals fail at the end
    replan = evaluate(pushcube, "replan", range(3, 4), progress=False)[0]
    assert replan.success and replan.distance_mm < 5.0
    rewind = summarise("rewind", evaluate(pushcube, "rewind", range(3, 4), progress=False))
    assert rewind["success_at_1cm"] == 0.0  # reversing a non-prehensile push does not pull the cube back
    scripted = evaluate(pushcube, "scripted", range(3, 4), progress=False)[0]
    assert scripted.success and scripted.distance_mm < prefix.distance_mm  # the demonstrator restores it
    assert scripted.failing == []


@pytest.mark.sim
def test_an_episode_does_not_depend_on_the_episodes_before_it(pushcube):
    """The same held-out seed gives the same outcome alone and after another episode in the process."""
    policy = pushcube.directory / "policy.zip"
    alone = evaluate(pushcube, "policy", [25], policy=policy, progress=False)[0]
    after = evaluate(pushcube, "policy", [24, 25], policy=policy, progress=False)[1]
    assert after.seed == alone.seed == 25
    assert after.distance_mm == alone.distance_mm


def test_the_command_lines_method_names_are_the_registrys():
    from invman.evaluation.method_names import METHOD_NAMES
    from invman.evaluation.methods import METHODS

    assert tuple(METHODS) == METHOD_NAMES


def test_the_old_names_are_read_with_a_notice(capsys, monkeypatch):
    import numpy as np

    from invman.evaluation import method_names
    from invman.residual import reward

    monkeypatch.setattr(method_names, "_SAID", set())  # said once a process: this test's process too
    monkeypatch.setattr(reward, "_SAID", set())
    assert get_method("ours") is METHODS["policy"]
    assert reward.ResidualReward("ours", np.ones(1), np.ones(1), np.ones(1, bool)).variant == "one_sided"
    err = capsys.readouterr().err
    assert "the method 'ours' is now named 'policy'" in err and "the reward 'ours' is now named 'one_sided'" in err


def test_the_summary_gives_each_restored_object_where_there_are_several():
    from invman.evaluation.methods import EpisodeResult

    def episode(seed, by_object):
        worst = max(by_object.values()) if by_object else 3.0
        return EpisodeResult(seed, worst, False, 0, 100, 1.0, [], by_object=by_object)

    two = summarise("prefix", [episode(0, {"cubeA": 2.0, "cubeC": 9.0}), episode(1, {"cubeA": 4.0, "cubeC": 5.0})])
    assert two["distance_mm_by_object"] == {"cubeA": 3.0, "cubeC": 7.0}
    assert two["distance_mm_mean"] == 7.0  # the worst object's, episode by episode
    assert "distance_mm_by_object" not in summarise("prefix", [episode(0, None)])
