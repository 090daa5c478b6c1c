"""Training: SAC is deterministic for a seed and a run checkpoints and resumes (real simulator); a training
alone takes every core it may use, its periodic evaluation in a worker beside the learner giving what one
in its own process gives; a penalty that would pull the whole action toward 0 is named at the start."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from invman.residual.env import ResidualEnv
from invman.residual.train import learner_threads, replay_buffer, settings_notices
from invman.sim.world import World
from invman.tasks.settings import ResidualSettings


@pytest.mark.sim
def test_sac_is_deterministic_for_a_seed(pushcube, handoff_setup):
    import torch
    from stable_baselines3 import SAC

    _, handoffs, target = handoff_setup
    torch.set_num_threads(1)
    actions = []
    for _ in range(2):
        # a World of its own, as each `invman train` has: a second training in the scene the first one
        # used gave other actions (measured; snapshot restores do not undo all the simulator's history)
        world = World(pushcube)
        env = ResidualEnv(pushcube, world, handoffs, target)
        model = SAC(
            "MultiInputPolicy", env, seed=3, learning_starts=100, batch_size=64, device="cpu", **replay_buffer(4)
        )
        model.learn(250)
        obs, _ = env.reset(options={"handoff": 1, "offset": [0.01, 0.01]})
        actions.append(model.predict(obs, deterministic=True)[0])
        world.close()
    np.testing.assert_allclose(actions[0], actions[1], atol=1e-6)


@pytest.mark.sim
def test_training_checkpoints_and_resumes(pushcube, tmp_path, monkeypatch):
    """A tiny real training over the base: the curve starts at the base alone, a checkpoint, then --resume."""

    from invman.residual.train import train

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # no earlier run's pool: this one makes it

    config = _tiny(pushcube, critic_warmup=100, choice_episodes=2)
    out = tmp_path / "run"
    # one thread: the evaluation in this process, so which bests the checkpoints name does not hang on
    # when a worker's results come back (the worker is the next tests')
    first = train(config, 250, 0, out, progress=False, threads=1)
    assert first["steps"] == 250 and first["base"] == "restore"
    assert first["curve"][0]["steps"] == 0 and first["curve"][0]["success"] == 1.0  # the base, residual at 0
    phases = first["phases"]  # 100 steps before learning starts, then 100 critic-only updates
    assert phases["critic_warmup"]["steps"] == 201 and phases["sac"]["steps"] == 49
    assert phases["handoffs_s"] > 0 and phases["periodic_evaluation_s"] > 0
    from invman.residual.policy import stored_data

    record = stored_data(out / "policy.zip")  # what the file says of itself, read as JSON
    assert record["task"] == "pushcube" and record["settings_digest"] == config.settings_digest
    assert config.settings_digest == pushcube.settings_digest  # a smaller pool: how it learned, not what it sees
    _yields_its_chosen_policy(out, first)
    again = train(config, 350, 0, out, progress=False, resume_run=True, threads=1)
    assert again["steps"] == 350
    assert [c["steps"] for c in json.loads((out / "curve.json").read_text())] == [0, 100, 200, 250, 300, 350]
    assert again["curve"] == json.loads((out / "curve.json").read_text())
    _yields_its_chosen_policy(out, again)


def _yields_its_chosen_policy(out, summary):
    """The best periodic policy is kept (ties: the later), older bests pruned to what the two checkpoints
    name; policy.zip is whichever of it and policy_last.zip ranks first on the validation episodes."""
    from invman.residual.selection import rank_key

    curve = summary["curve"]
    best = min(reversed(curve), key=rank_key)  # min keeps the first of equals: the latest of the reversed curve
    kept = sorted(int(p.stem.removeprefix("policy-")) for p in (out / "best").glob("policy-*.zip"))
    assert best["steps"] in kept and len(kept) <= 2
    choice = summary["choice"]
    assert choice["episodes"] == 2 and choice == json.loads((out / "train.json").read_text())["choice"]
    assert {r["policy"] for r in choice["ranked"]} == {"policy_last.zip", f"best/policy-{best['steps']}.zip"}
    assert (
        choice["ranked"] == sorted(choice["ranked"], key=rank_key) and choice["policy"] == choice["ranked"][0]["policy"]
    )
    assert _same_weights(out / "policy.zip", out / choice["policy"])
    assert summary["chosen_eval"] == (curve[-1] if choice["policy"] == "policy_last.zip" else best)


@pytest.mark.sim
def test_a_tie_on_validation_goes_to_the_last_policy(pushcube, handoff_setup, tmp_path):
    """The same weights under both names rank equal: the longer trained, the last, is chosen."""
    import dataclasses
    import shutil
    from types import SimpleNamespace

    from invman.residual.train import _choose

    _, handoffs, _ = handoff_setup
    policy = tmp_path / "policy_last.zip"
    shutil.copy(pushcube.directory / "policy.zip", policy)
    (tmp_path / "best").mkdir()
    shutil.copy(policy, tmp_path / "best" / "policy-100.zip")
    config = dataclasses.replace(pushcube, residual=dataclasses.replace(pushcube.residual, choice_episodes=2))
    run = SimpleNamespace(config=config, settings=config.residual, progress=False, cores=1)
    choice = _choose(run, policy, tmp_path / "best" / "policy-100.zip", handoffs)
    assert choice["policy"] == "policy_last.zip" and choice["ranked"][0] | {"policy": ""} == choice["ranked"][1] | {
        "policy": ""
    }


@pytest.mark.sim
def test_a_run_from_before_the_choice_resumes_choosing_from_its_checkpoint(pushcube, tmp_path):
    """A checkpoint that names no best (written before runs chose one): the checkpoint's own policy,
    evaluated by the last curve point, is the first candidate, and nothing earlier is."""
    import shutil

    from invman.residual.train import train

    config = _tiny(pushcube, critic_warmup=50, choice_episodes=0)
    out = tmp_path / "run"
    train(config, 200, 0, out, progress=False, threads=1)
    shutil.rmtree(out / "best")
    for folder in ("checkpoint", "checkpoint.prev"):
        state = json.loads((out / folder / "state.json").read_text())
        del state["best"]
        (out / folder / "state.json").write_text(json.dumps(state))
    again = train(config, 300, 0, out, progress=False, resume_run=True, threads=1)
    assert again["chosen_eval"]["steps"] in (200, 300)
    from invman.errors import PolicyError

    with pytest.raises(PolicyError, match="missing"):  # a checkpoint naming a best whose file is gone
        shutil.rmtree(out / "best")
        train(config, 400, 0, out, progress=False, resume_run=True, threads=1)


def _tiny(pushcube, **residual):
    """Two handoffs, one-episode evaluations and checkpoints every 100 steps: a run of a few hundred steps."""
    import dataclasses

    small = dataclasses.replace(
        pushcube.residual, handoff_pool=2, eval_episodes=1, eval_every=100, checkpoint_every=100, **residual
    )
    return dataclasses.replace(pushcube, residual=small)


def _small(pushcube, **residual):
    import dataclasses

    # four handoffs: a training whose own world had made the pool differs from one that read it at these
    # sizes (with two it can happen not to), so the made = read test can tell the two apart
    small = dataclasses.replace(
        pushcube.residual, handoff_pool=4, critic_warmup=50, eval_episodes=1, choice_episodes=0, **residual
    )
    return dataclasses.replace(pushcube, residual=small)


def _same_weights(one, other) -> bool:
    import io
    import zipfile

    import torch

    def weights(policy):
        with zipfile.ZipFile(policy) as z:
            return torch.load(io.BytesIO(z.read("policy.pth")), map_location="cpu")

    a, b = weights(one), weights(other)
    return a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


@pytest.mark.sim
def test_a_training_that_reads_its_pool_from_the_cache_is_the_one_that_made_it(pushcube, tmp_path, monkeypatch):
    """The pool is made in worlds of its own, so the training's world starts fresh either way."""
    import shutil

    from invman.residual.train import train

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))  # no earlier run's pool: this one makes it

    config = _small(pushcube, eval_every=150)
    train(config, 150, 0, tmp_path / "made", progress=False, threads=1)
    (tmp_path / "read").mkdir()
    shutil.copy(tmp_path / "made" / "handoffs.pt", tmp_path / "read" / "handoffs.pt")
    train(config, 150, 0, tmp_path / "read", progress=False, threads=1)
    assert _same_weights(tmp_path / "made" / "policy_last.zip", tmp_path / "read" / "policy_last.zip")


@pytest.mark.sim
def test_the_periodic_evaluation_does_not_change_what_is_learned(pushcube, tmp_path):
    """It acts in a world of its own and draws nothing from the learner: its schedule is only its cost."""
    import shutil

    from invman.residual.train import train

    train(_small(pushcube, eval_every=150), 150, 0, tmp_path / "rare", progress=False, threads=1)
    (tmp_path / "often").mkdir()
    shutil.copy(tmp_path / "rare" / "handoffs.pt", tmp_path / "often" / "handoffs.pt")
    often = train(_small(pushcube, eval_every=50), 150, 0, tmp_path / "often", progress=False, threads=1)
    assert [c["steps"] for c in often["curve"]] == [0, 50, 100, 150]
    assert _same_weights(tmp_path / "rare" / "policy_last.zip", tmp_path / "often" / "policy_last.zip")


def test_a_training_alone_takes_the_cores_it_may_use_unless_told(monkeypatch):
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert learner_threads() == len(os.sched_getaffinity(0))
    monkeypatch.setenv("OMP_NUM_THREADS", "1")  # how a user running trainings side by side says so
    assert learner_threads() == 1
    monkeypatch.setenv("OMP_NUM_THREADS", "not a number")
    assert learner_threads() == len(os.sched_getaffinity(0))


def test_a_penalty_on_the_whole_action_is_named_at_the_start():
    # with no base the penalty pulls toward a half-closed gripper, which fails gripper_open()
    (notice,) = settings_notices(ResidualSettings(base="none", residual_scale=1.0))
    assert "residual_penalty 10.0" in notice and "--set residual_penalty=0" in notice
    assert settings_notices(ResidualSettings(base="none", residual_scale=1.0, residual_penalty=0.0)) == []
    assert settings_notices(ResidualSettings()) == []  # over a base it keeps the residual near the base


def test_hers_first_gradient_step_waits_for_the_first_whole_episode():
    from invman.residual.train import sac_arguments
    from invman.tasks.settings import ResidualSettings

    assert sac_arguments(ResidualSettings())["learning_starts"] == 100  # the setting, past a 50-step episode
    assert sac_arguments(ResidualSettings(episode_steps=130))["learning_starts"] == 130
    assert sac_arguments(ResidualSettings(episode_steps=130, relabel_goals=0))["learning_starts"] == 100


@pytest.mark.sim
def test_a_worker_beside_the_learner_gives_the_curve_and_policy_of_one_in_its_process(pushcube, tmp_path):
    """The periodic evaluation in a worker (a training alone on two cores) evaluates the saved policy in a
    world made and checked as the learner's own would be: the same points, the same learner."""
    import shutil

    from invman.residual.train import train

    config = _small(pushcube, eval_every=50)
    here = train(config, 150, 0, tmp_path / "here", progress=False, threads=1)
    (tmp_path / "beside").mkdir()
    shutil.copy(tmp_path / "here" / "handoffs.pt", tmp_path / "beside" / "handoffs.pt")
    beside = train(config, 150, 0, tmp_path / "beside", progress=False, threads=2)

    def points(summary):
        return [{k: v for k, v in point.items() if k != "wall_s"} for point in summary["curve"]]

    assert [p["steps"] for p in beside["curve"]] == [0, 50, 100, 150]
    assert points(beside) == points(here)
    assert _same_weights(tmp_path / "here" / "policy_last.zip", tmp_path / "beside" / "policy_last.zip")
    # the worker's saved policies that were no best are deleted: the bests kept are the learner's own
    kept = {name: sorted(p.name for p in (tmp_path / name / "best").iterdir()) for name in ("here", "beside")}
    assert kept["beside"] == kept["here"]
    for name in kept["here"]:
        assert _same_weights(tmp_path / "here" / "best" / name, tmp_path / "beside" / "best" / name)


@pytest.mark.sim
def test_a_resumed_run_asks_again_for_the_evaluations_under_way_at_its_checkpoint(
    pushcube, handoff_setup, tmp_path, capsys
):
    """A checkpoint names the evaluations a worker had not returned; resumed, each is evaluated from the
    policy file it was saved to, and one whose file is gone is said and skipped."""
    import shutil
    from types import SimpleNamespace

    from stable_baselines3.common.logger import configure

    from invman.residual.periodic import LocalEvaluator
    from invman.residual.train import TrainingRun

    _, handoffs, target = handoff_setup
    config = _tiny(pushcube)
    evaluations = LocalEvaluator(config, handoffs, "one_sided", target)
    try:
        run = TrainingRun(config, SimpleNamespace(residual_env=None), evaluations, tmp_path, 300, progress=False)
        (tmp_path / "best").mkdir()
        shutil.copy(pushcube.directory / "policy.zip", run.best_file(100))
        asked = {"wall_s": 1.0, "train_success": None, "train_distance_mm": None, "saved": True}
        run.state["asked"] = [{"steps": 100, **asked}, {"steps": 200, **asked}]  # policy-200.zip is missing
        run.ask_again()
        run.record(SimpleNamespace(logger=configure(None, [])), wait=True)
    finally:
        evaluations.close()
    assert "policy-200.zip is missing" in capsys.readouterr().err
    (point,) = run.state["curve"]
    assert point["steps"] == 100 and point["success"] == 1.0  # the shipped policy over its base
    assert run.state["best"] == point and run.best_file(100).is_file() and not run.asked
