"""Real ManiSkill PushCube-v1 on CPU: adapter, primitives, extraction of pick/place, one episode."""

from __future__ import annotations

import numpy as np
import pytest

from invman.demos import Demo
from invman.extraction import extract_operator
from invman.pddl.reader import read_operators
from invman.sim.episode import forward_operator, prefix_summary, run_prefix, target_for
from invman.sim.primitives import Primitives
from invman.sim.world import World

pytestmark = pytest.mark.sim
SEED = 5  # goal x = 0.266: beyond top-down reach, so the pitched-wrist path is exercised


@pytest.fixture(scope="module")
def world(pushcube):
    w = World(pushcube)
    yield w
    w.close()


def test_adapter_matches_env(world):
    scene = world.reset(SEED)
    u = world.unwrapped
    np.testing.assert_allclose(scene.get("cube").position, u.obj.pose.p[0].numpy(), atol=1e-7)
    np.testing.assert_allclose(scene.robot.tcp_position, u.agent.tcp.pose.p[0].numpy(), atol=1e-7)
    np.testing.assert_allclose(scene.get("goal").position[:2], u.goal_region.pose.p[0, :2].numpy(), atol=1e-7)
    np.testing.assert_allclose(scene.get("src").position, u.obj.pose.p[0].numpy(), atol=1e-7)
    assert scene.robot.gripper_width == pytest.approx(float(u.agent.robot.get_qpos()[0, -2:].sum()))


def test_push_pick_place_and_their_operators(world, pushcube):
    world.reset(SEED)
    primitives = Primitives(world)
    pushed = primitives.push("cube", "src", "goal")
    assert pushed.success and world.success(), pushed
    before_pick = world.scene()
    picked = primitives.pick("cube", "goal")
    assert picked.success, picked
    assert world.unwrapped.agent.is_grasping(world.unwrapped.obj).item()
    holding = world.scene()
    placed = primitives.place("cube", "src")
    assert placed.success, placed
    after_place = world.scene()
    assert np.linalg.norm((world.position("cube") - world.position("src"))[:2]) < 0.01

    _, schemas = read_operators(pushcube.primitives_pddl)
    schema = {op.name: op for op in schemas}
    demos = [
        Demo("pick", {"o": "cube", "p": "goal"}, before_pick, holding),
        Demo("place", {"o": "cube", "p": "src"}, holding, after_place),
    ]
    for name in ("pick", "place"):
        learned = extract_operator(demos, pushcube.predicates, name, 0.5).operator
        written = schema[name]
        assert learned.add <= written.add, name
        assert learned.delete == written.delete, name
        assert written.pre <= learned.pre, name
        assert written.add - learned.add <= learned.pre, name  # true before, kept true


def test_one_episode_hands_off(world, pushcube):
    extraction = forward_operator(pushcube)
    prefix = run_prefix(pushcube, world, 11, "bfs", extraction, target_for(pushcube, extraction))
    summary = prefix_summary(pushcube, world, prefix)
    assert summary["plan"] == ["(pick cube goal_)", "(place cube src)"]
    assert summary["valid"]
    assert set(summary["fence"]) | set(summary["active"]) == set(summary["literals"])
    assert world.unwrapped.agent.control_mode == "pd_ee_delta_pos"  # handed back to the residual's mode


def test_evaluation_methods_on_one_held_out_seed(pushcube):
    from invman.evaluation.methods import evaluate, summarise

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


def test_an_episode_does_not_depend_on_the_episodes_before_it(pushcube):
    """The same held-out seed gives the same outcome alone and after another episode in the process."""
    from invman.config import DOMAINS_DIR
    from invman.evaluation.methods import evaluate

    policy = DOMAINS_DIR / "pushcube" / "policy.zip"
    alone = evaluate(pushcube, "ours", [25], policy=policy, progress=False)[0]
    after = evaluate(pushcube, "ours", [24, 25], policy=policy, progress=False)[1]
    assert after.seed == alone.seed == 25
    assert after.distance_mm == alone.distance_mm
