"""The analyses read finished runs as invman writes them now (a checkpoint without pickle)."""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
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


@pytest.mark.sim
def test_the_first_policy_without_spread_holds_the_handoff_still(pushcube):
    from first_policy_reach import first_policy_reach

    from invman.evaluation.methods import Evaluation
    from invman.pipeline import forward_operator, target_for
    from invman.planners.builtin import BfsPlanner
    from invman.residual.observation import ObservationLayout
    from invman.sim.world import World

    still = dataclasses.replace(pushcube.residual, base="none", residual_scale=0.25, initial_std=1e-6)
    config = dataclasses.replace(pushcube, residual=still)
    extraction = forward_operator(config)
    target = target_for(config, extraction)
    world = World(config)
    try:
        run = Evaluation(config, world, extraction, target, BfsPlanner())
        _, obs, _ = run.after_prefix(0)
        hand_mm = 1000.0 * float(np.linalg.norm(ObservationLayout.tool_relative(obs)[0]))
        report = first_policy_reach(run, config, 1)
    finally:
        world.close()
    # the hold-still action with the fingers open touches nothing; the hand's start is the handoff's
    assert report["cube"]["moved"] == 0.0 and report["cube"]["nearer"] == 0.0
    assert report["cube"]["start_mm"][0] == pytest.approx(hand_mm, abs=1e-6)


@pytest.mark.sim
def test_failures_are_split_by_the_nearest_other_object_at_reset():
    from failures_by_neighbour import neighbour_distance, split

    from invman.sim.world import World
    from invman.tasks.config import load_task

    config = load_task("stackcube")
    world = World(config)
    try:
        distances = {seed: neighbour_distance(world, config, [("cubeA", "srcA")], seed) for seed in (0, 1)}
        world.reset(1)
        by_hand = float(np.linalg.norm(world.position("cubeB")[:2] - np.asarray(world.pose_positions["srcA"])[:2]))
    finally:
        world.close()
    assert distances[1] == pytest.approx(by_hand)
    episodes = [
        {"seed": 0, "success": True, "fence_violations": 1},  # a fence violated is a failure too
        {"seed": 1, "success": True, "fence_violations": 0},
    ]
    near = max(distances.values())  # both scenes near
    assert split(episodes, distances, near) == {"near": (2, 1), "far": (0, 0)}
    assert split(episodes, distances, min(distances.values()) / 2) == {"near": (0, 0), "far": (2, 1)}
