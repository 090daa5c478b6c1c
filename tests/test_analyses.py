"""The analyses read finished runs as invman writes them now (a checkpoint without pickle)."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "analyses"))


@pytest.mark.sim
def test_critic_values_reads_a_checkpoint_of_this_code(pushcube, tmp_path):
    from critic_values import critic_values

    from invman.residual.train import train

    small = dataclasses.replace(
        pushcube.residual, handoff_pool=2, critic_warmup=50, eval_episodes=1, checkpoint_every=200, choice_episodes=0
    )
    train(dataclasses.replace(pushcube, residual=small), 300, 0, tmp_path / "run", progress=False)
    values = critic_values(tmp_path / "run", samples=200, seed=0)
    assert values["bound_low"] <= values["bound_high"] and 0.0 <= values["outside"] <= 1.0


@pytest.mark.sim
def test_a_traced_episode_ends_where_its_evaluation_does(pushcube, capsys):
    from trace_episode import trace

    from invman.evaluation.methods import Evaluation, evaluate
    from invman.pipeline import forward_operator, target_for
    from invman.planners.builtin import BfsPlanner
    from invman.residual.policy import load_policy
    from invman.sim.world import World

    policy = Path(__file__).resolve().parent.parent / "domains" / "pushcube" / "policy.zip"
    extraction = forward_operator(pushcube)
    target = target_for(pushcube, extraction)
    model = load_policy(policy, pushcube, target)
    world = World(pushcube)
    try:
        run = Evaluation(pushcube, world, extraction, target, BfsPlanner())
        traced = [trace(run, 3, model, alone=True), trace(run, 3, model, alone=False)]
    finally:
        world.close()
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 * (pushcube.residual.episode_steps + 1)
    evaluated = [
        evaluate(pushcube, method, [3], policy, progress=False)[0].distance_mm for method in ("scripted", "ours")
    ]
    assert traced == pytest.approx(evaluated, abs=1e-6)
