"""One plan-then-refine episode on the real simulator; demos recorded into a cache, never the task folder."""

from __future__ import annotations

import pytest

from invman.pipeline import forward_operator, prefix_summary, recorded_demos_path, run_prefix, target_for
from invman.planners.builtin import BfsPlanner
from invman.sim.world import World


@pytest.fixture(scope="module")
def world(pushcube):
    w = World(pushcube)
    yield w
    w.close()


@pytest.mark.sim
def test_one_episode_hands_off(world, pushcube):
    extraction = forward_operator(pushcube)
    target = target_for(pushcube, extraction)
    prefix = run_prefix(pushcube, world, 11, BfsPlanner(), extraction, target)
    summary = prefix_summary(world, prefix, target)
    assert summary["plan"] == ["(pick cube goal_)", "(place cube src)"]
    assert summary["valid"]
    assert set(summary["fence"]) | set(summary["active"]) == set(summary["literals"])
    assert world.unwrapped.agent.control_mode == "pd_ee_delta_pos"  # handed back to the residual's mode


def test_demos_of_a_task_without_committed_ones_go_to_the_user_cache(tmp_path, monkeypatch, pushcube):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert recorded_demos_path(pushcube) == pushcube.directory / "generated" / "demos.json"
    import dataclasses

    bare = dataclasses.replace(pushcube, directory=tmp_path / "mytask")
    path = recorded_demos_path(bare)
    assert path.is_relative_to(tmp_path / "cache" / "invman") and path.name == "demos.json"


@pytest.mark.sim
def test_pickcube_puts_the_held_cube_back_from_the_air():
    from invman.tasks.config import load_task

    pickcube = load_task("pickcube")
    world = World(pickcube)
    try:
        extraction = forward_operator(pickcube)
        target = target_for(pickcube, extraction)
        seed = next(s for s in range(20, 60) if abs(_yaw_after_reset(world, s)) > 0.5)  # a cube turned > 28 deg
        prefix = run_prefix(pickcube, world, seed, BfsPlanner(), extraction, target)
        summary = prefix_summary(world, prefix, target)
        assert summary["plan"] == ["(put cube goal_ src)"]  # from the held state, one step
        assert summary["valid"] and "not holding(cube)" in summary["fence"]
        assert world.unwrapped.agent.control_mode == "pd_ee_delta_pos"
    finally:
        world.close()


def _yaw_after_reset(world, seed):
    from invman.sim.primitives import _face_yaw

    world.reset(seed)
    return _face_yaw(world.yaw("cube"))


@pytest.mark.sim
@pytest.mark.parametrize(
    ("task", "steps"),
    [("stackcube", ["unstack", "place"]), ("stackpyramid", ["lift_off_pair", "place", "pick_beside", "place"])],
)
def test_the_stacking_tasks_are_undone_in_the_order_the_plan_gives(task, steps):
    from invman.tasks.config import load_task

    config = load_task(task)
    world = World(config)
    try:
        extraction = forward_operator(config)
        target = target_for(config, extraction)
        prefix = run_prefix(config, world, 0, BfsPlanner(), extraction, target)
        summary = prefix_summary(world, prefix, target)
        assert prefix.forward_ok  # the forward execution (StackPyramid: both steps) succeeded
        assert [step.strip("()").split()[0] for step in summary["plan"]] == steps
        assert all(step["success"] for step in summary["steps"]), summary["steps"]
        assert summary["success"] and summary["active"] == []  # every literal of I(o), the base cube's fence too
    finally:
        world.close()


@pytest.mark.sim
def test_a_stackpyramid_start_with_the_cubes_already_beside_each_other_waives_not_next_to(tmp_path):
    from invman.symbolic.inverse import episode_target
    from invman.tasks.config import load_task

    config = load_task("stackpyramid")
    world = World(config)
    try:
        extraction = forward_operator(config)
        target = target_for(config, extraction)
        # the first held-out start whose sources stand within next_to's reach (resets only: cheap)
        seed = next(s for s in range(100) if episode_target(target, world.reset(s), config.predicates).waived)
        prefix = run_prefix(config, world, seed, BfsPlanner(), extraction, target, workdir=tmp_path)
        summary = prefix_summary(world, prefix, target)
    finally:
        world.close()
    waived = ["not next_to(cubeA,cubeB)", "not next_to(cubeB,cubeA)"]
    assert summary["waived"] == waived and not set(waived) & {*summary["fence"], *summary["active"]}
    goal = (tmp_path / "problem.pddl").read_text().split("(:goal")[1]
    assert "next_to" not in goal and "at_pose cubea srca" in goal


@pytest.mark.sim
def test_turncube_restores_the_place_and_leaves_the_turn_to_the_residual():
    """The plan's pick and place put the cube back at src; none turns it, so the planner names the
    orientation literal unreachable and the handoff hands it to the residual as active."""
    import numpy as np

    from invman.residual.env import episode_from_here
    from invman.tasks.config import load_task

    config = load_task("turncube")
    world = World(config)
    try:
        extraction = forward_operator(config)
        assert "oriented(?o,?from)" in {str(a) for a in extraction.operator.pre & extraction.operator.delete}
        target = target_for(config, extraction)
        for seed in (3, 4):
            world.reset(seed)
            start_yaw = world.yaw("cube")
            prefix = run_prefix(config, world, seed, BfsPlanner(), extraction, target)
            summary = prefix_summary(world, prefix, target)
            assert summary["plan"] == ["(pick cube goal_)", "(place cube src)"]
            assert summary["unreachable"] == ["oriented(cube,src)"]
            assert summary["valid"] and summary["active"] == ["oriented(cube,src)"]
            turned = np.degrees(abs((world.yaw("cube") - start_yaw + np.pi / 4) % (np.pi / 2) - np.pi / 4))
            assert 15 < turned <= 45, turned  # the forward turn (20-40 degrees) is still there
            env, _, info = episode_from_here(config, world, prefix.target, np.zeros((1, 2)))
            assert env.action_space.shape == (5,) and abs(env.turn[0]) <= config.residual.yaw_perturbation
            assert not info["success"] and info["yaw_error_deg"] > 5
    finally:
        world.close()
